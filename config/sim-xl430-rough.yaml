# The adaptive tripod of config/sim-rough.yaml on the XL430-W250 hexapod (Protocol 2.0),
# crossing the 2.1 m mock-up on the twin: `hexa run config/sim-xl430-rough.yaml --json`.
# Contact from position error: the read femur against a model of the XL430's own position
# loop (the predictive detector); thresholds by
# `hexa calibrate config/sim-xl430-rough.yaml --margin 16` (docs/adaptive.md, "The XL430-W250
# hexapod"). Every field: docs/configuration.md.
robot: robot-xl430.yaml

backend:
  kind: sim
  sim:
    terrain: {name: mockup}
    seed: 0

bus:
  baudrate: 1000000          # the XL430's Baud Rate code 3
  return_delay_us: 0         # written once at start (EEPROM, torque off)
  group_read: fast           # the swinging femurs in one FAST SYNC READ

gait:
  name: adaptive
  t_con_ms: 4.0
  t_des_s: 0.5
  stride_m: 0.06             # 3 cm of trunk travel a step
  body_height_m: 0.12
  swing_height_m: 0.065
  swing_up_s: 0.3
  params:
    order: tripod
    reads: [femur]
    press_ticks: 12          # 4 AX ticks: the same 1.05 deg in XL430 ticks
    search_depth_m: 0.02
    reach_depth_m: 0.08
    detector:
      dt_s: 0.0025           # the model steps the X-series law as the twin does (physics_dt)
      ignore_s: 0.02         # the first 5 steps unjudged: the femur breaking into its lag

plugins:
  contact_detector: predictive   # the X-series law's PID and profile, predicted per read
  leveler: support-plane

calibration:
  file: sim-xl430-rough.calibration.yaml   # `hexa calibrate config/sim-xl430-rough.yaml --margin 16`
  default_epsilon_ticks: 24.0              # until calibrated: about 2 deg

run:
  distance_m: 2.1
  duration_s: 300.0
