# The open-loop tripod on the flat twin: `hexa run config/sim-flat.yaml`.
# Every field and its default: docs/configuration.md.
robot: robot.yaml            # shared robot description, relative to this file

backend:
  kind: sim
  sim:
    terrain: {name: flat}
    seed: 0

gait:
  name: tripod
  t_con_ms: 10.0             # open loop: one sync write per 10 ms is plenty
  stride_m: 0.04
  swing_height_m: 0.03
  direction_deg: 0.0         # straight ahead
  turn_deg_per_cycle: 0.0

run:
  duration_s: 30.0

telemetry:
  file: null                 # or a path, e.g. runs/flat.mcap (same as --telemetry)
