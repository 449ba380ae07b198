# The paper's hexapod: 18 Dynamixel AX-12A, six yaw–pitch–pitch legs, about 2 kg.
# Shared by config/sim-flat.yaml, config/sim-rough.yaml and config/hardware.yaml.
# Frames: trunk x forward, y left, z up, origin at the trunk centre (hexa/config/robot.py).
# Joint angle 0 = link straight out horizontally; femur/tibia positive = foot up; tibia is
# relative to the femur. A servo maps ticks to its joint angle as
#   angle = direction * (tick - 512 - offset) * 300/1023 deg

name: ax12-hexapod
servo_mass: 0.0546          # kg, one AX-12A

trunk:
  size: [0.26, 0.15, 0.04]   # box x, y, z [m]
  mass: 0.6                  # frame, board, battery; servos excluded [kg]

links:
  coxa_length: 0.052          # coxa axis to femur axis [m]
  femur_length: 0.066         # femur axis to tibia axis [m]
  tibia_length: 0.133         # tibia axis to the foot tip [m]
  coxa_mass: 0.015            # brackets without servos [kg]
  femur_mass: 0.02
  tibia_mass: 0.03            # tibia link and foot [kg]
  foot_radius: 0.008          # rubber foot tip sphere [m]
  foot_friction: 0.9          # sliding friction, rubber on wood

# Left legs ids 1-9, right legs 10-18, front to rear. The right side is mounted mirrored
# (direction -1 on femur and tibia); tibia horns are offset 307 ticks (90 deg) so that the
# stance fold (about -119 deg) sits inside the tick range.
legs:
  - name: lf
    mount: [0.12, 0.065, 0.0]     # trunk frame [m]
    mount_yaw_deg: 40.0
    coxa:  {id: 1, offset: 0, direction: 1, min_tick: 200, max_tick: 824}
    femur: {id: 2, offset: 0, direction: 1, min_tick: 100, max_tick: 923}
    tibia: {id: 3, offset: 307, direction: 1, min_tick: 100, max_tick: 923}
  - name: lm
    mount: [0.0, 0.075, 0.0]     # trunk frame [m]
    mount_yaw_deg: 90.0
    coxa:  {id: 4, offset: 0, direction: 1, min_tick: 200, max_tick: 824}
    femur: {id: 5, offset: 0, direction: 1, min_tick: 100, max_tick: 923}
    tibia: {id: 6, offset: 307, direction: 1, min_tick: 100, max_tick: 923}
  - name: lr
    mount: [-0.12, 0.065, 0.0]     # trunk frame [m]
    mount_yaw_deg: 140.0
    coxa:  {id: 7, offset: 0, direction: 1, min_tick: 200, max_tick: 824}
    femur: {id: 8, offset: 0, direction: 1, min_tick: 100, max_tick: 923}
    tibia: {id: 9, offset: 307, direction: 1, min_tick: 100, max_tick: 923}
  - name: rf
    mount: [0.12, -0.065, 0.0]     # trunk frame [m]
    mount_yaw_deg: -40.0
    coxa:  {id: 10, offset: 0, direction: 1, min_tick: 200, max_tick: 824}
    femur: {id: 11, offset: 0, direction: -1, min_tick: 100, max_tick: 923}
    tibia: {id: 12, offset: -307, direction: -1, min_tick: 100, max_tick: 923}
  - name: rm
    mount: [0.0, -0.075, 0.0]     # trunk frame [m]
    mount_yaw_deg: -90.0
    coxa:  {id: 13, offset: 0, direction: 1, min_tick: 200, max_tick: 824}
    femur: {id: 14, offset: 0, direction: -1, min_tick: 100, max_tick: 923}
    tibia: {id: 15, offset: -307, direction: -1, min_tick: 100, max_tick: 923}
  - name: rr
    mount: [-0.12, -0.065, 0.0]     # trunk frame [m]
    mount_yaw_deg: -140.0
    coxa:  {id: 16, offset: 0, direction: 1, min_tick: 200, max_tick: 824}
    femur: {id: 17, offset: 0, direction: -1, min_tick: 100, max_tick: 923}
    tibia: {id: 18, offset: -307, direction: -1, min_tick: 100, max_tick: 923}

stance:
  height: 0.09               # trunk mount plane above the foot tips [m]
  radius: 0.125              # foot distance from its mount along the leg [m]
