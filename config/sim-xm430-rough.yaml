# The adaptive tripod of config/sim-xl430-rough.yaml on the XM430-W350 hexapod (Protocol 2.0),
# with contact from the femur's motor current instead of its position:
# `hexa run config/sim-xm430-rough.yaml --json`. Thresholds (in mA) by
# `hexa calibrate config/sim-xm430-rough.yaml --margin 150`; the detectors compared on this
# robot: docs/adaptive.md, "Contact from the motor current". Every field: docs/configuration.md.
robot: robot-xm430.yaml

backend:
  kind: sim
  sim:
    terrain: {name: mockup}
    seed: 0

bus:
  baudrate: 1000000          # the XM430's Baud Rate code 3
  return_delay_us: 0         # written once at start (EEPROM, torque off)
  group_read: fast           # the swinging femurs in one FAST SYNC READ, Present Current with
                             # each position (10 bytes a servo from address 126)

gait:
  name: adaptive
  t_con_ms: 4.0
  t_des_s: 0.5
  stride_m: 0.06
  body_height_m: 0.12
  swing_height_m: 0.065
  swing_up_s: 0.3
  params:
    order: tripod
    reads: [femur]
    press_ticks: 12          # 1.05 deg past the struck position
    search_depth_m: 0.02
    reach_depth_m: 0.08

plugins:
  contact_detector: present-current   # the femur's current in the swing-down's direction, over eps
  leveler: support-plane

calibration:
  file: sim-xm430-rough.calibration.yaml   # `hexa calibrate config/sim-xm430-rough.yaml --margin 150`
  default_epsilon_ticks: 250.0             # until calibrated: 250 mA (this detector's unit)

run:
  distance_m: 2.1
  duration_s: 300.0
