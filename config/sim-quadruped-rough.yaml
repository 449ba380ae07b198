# The quadruped (config/quadruped.yaml) crossing the paper's 2.1 m mock-up with the adaptive
# crawl: `hexa run config/sim-quadruped-rough.yaml --json`. Gaits: docs/robots.md.
robot: quadruped.yaml

backend:
  kind: sim
  sim:
    terrain: {name: mockup}
    seed: 0

gait:
  name: adaptive             # the paper's method, one leg at a time
  t_con_ms: 4.0
  t_des_s: 0.5
  stride_m: 0.04
  body_height_m: 0.12        # room to lift a foot over the blocks
  swing_height_m: 0.055      # over the blocks (up to 6 cm high)
  swing_up_s: 0.3
  stability_margin_m: 0.01
  # The heading hold's per-step corrections, on this robot's short reach over the blocks,
  # cost it most of its stride (0.09 m against 0.22 m in 40 s): held open loop here.
  heading_hold: {enabled: false}
  params:
    order: crawl             # left-hind, left-fore, right-hind, right-fore; the trunk swayed
    reads: [femur]
    press_ticks: 4
    search_depth_m: 0.02
    reach_depth_m: 0.08

plugins:
  contact_detector: predictive
  leveler: support-plane

calibration:
  file: sim-quadruped-rough.calibration.yaml   # `hexa calibrate config/sim-quadruped-rough.yaml --margin 4.5`

run:
  distance_m: 2.1
  duration_s: 300.0
