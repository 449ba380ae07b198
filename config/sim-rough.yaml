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
  t_con_ms: 4.0              # control period: one SYNC WRITE + 3 femur READs fit in 2.3 ms
  t_des_s: 0.5               # swing-down to 4.5 cm below the expected ground: 125 steps (eq. 1)
  stride_m: 0.085            # 4.25 cm of trunk travel a step (longer strides stall on the blocks)
  body_height_m: 0.12        # above the robot's 0.09 stance: room to lift a foot 5 cm
  swing_height_m: 0.05       # over the next block (neighbours differ by up to 6 cm; the top is
                             # lowered when out of reach)
  swing_up_s: 0.15           # the femur's ~200 ticks at about the AX-12A's loaded speed
  swing_forward_s: 0.15
  leveling_s: 0.1            # the body shift: faster or slower both cost time (docs/adaptive.md)
  params:
    order: tripod
    reads: [femur]           # joints read at every swing-down step (the paper: the femur)
    press_ticks: 4           # a struck leg is held 4 ticks past its read position
    settle_s: 0.3            # the femur at rest before the swing-down (the fast swing-forward
                             # leaves it lagging; the predictive model starts from rest)
    search_depth_m: 0.045    # t_des covers down to 4.5 cm below the expected ground (the
                             # foot strikes about half-way through t_des) ...
    reach_depth_m: 0.08      # ... then on at the same rate to 8 cm below (NoGround there)
    probe_m: 0.005           # and 5 mm further where the reach ends first: a foot meeting the
                             # ground only at the bottom is pressed onto it and strikes
    search_again: true       # no strike down to the bottom: back over the old foothold and
                             # down onto it (a hole too deep, a foot held up by a block's side)
    relift_m: 0.03           # that leg's next swing lifts 3 cm higher (over the block's side)

plugins:
  contact_detector: predictive   # servo model + bus delay (hexa_plugins.detectors)
  leveler: support-plane         # trunk parallel to the measured footholds' plane

calibration:
  file: sim-rough.calibration.yaml   # `hexa calibrate config/sim-rough.yaml` writes it

run:
  distance_m: 2.1            # the end of the mockup ...
  duration_s: 300.0          # ... or give up after five minutes
