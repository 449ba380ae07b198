# The adaptive tripod crossing the paper's 2.1 m mockup on the twin (issue 5):
# `hexa run config/sim-rough.yaml --json`. Every field: docs/configuration.md.
robot: robot.yaml

backend:
  kind: sim
  sim:
    terrain: {name: mockup}
    seed: 0                  # the terrain seed; vary it for a benchmark

gait:
  name: adaptive             # the paper's method: swing-down until a foot strike, then level
  t_con_ms: 4.0              # control period during the swing-down
  t_des_s: 0.5               # swing-down duration: t_des / t_con = 125 steps
  stride_m: 0.04
  swing_height_m: 0.05       # the blocks are up to a few cm high
  params:
    order: tripod

run:
  distance_m: 2.1            # the end of the mockup ...
  duration_s: 180.0          # ... or give up after three minutes
