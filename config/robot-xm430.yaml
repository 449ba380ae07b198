# The paper's hexapod rebuilt with 18 ROBOTIS XM430-W350 (Protocol 2.0), the X series' servo
# that reports its motor current: same geometry, ids and ticks as config/robot-xl430.yaml.
# XM430-W350 (e-Manual): 82 g, 353.5:1, stall 4.1 N·m at 12 V / 2.3 A, no-load 46 rpm at
# 12 V, Present Current in 2.69 mA; 4096 ticks per turn, tick 2048 = centre. A servo maps
# ticks to its joint angle as
#   angle = direction * (tick - 2048 - offset) * 360/4096 deg
# (docs/servos.md). On the twin its joints follow the X-series law (hexa/servo/xseries.py).

name: xm430-hexapod
servo: xm430-w350
servo_mass: 0.082           # kg, one XM430-W350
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
# (direction -1 on femur and tibia); tibia horns are offset 1024 ticks (90 deg) so that the
# stance fold (about -119 deg) sits inside the tick range. Limits: the AX robot's angles.
legs:
  - name: lf
    mount: [0.12, 0.065, 0.0]     # trunk frame [m]
    mount_yaw_deg: 40.0
    coxa:  {id: 1, offset: 0, direction: 1, min_tick: 1007, max_tick: 3089}
    femur: {id: 2, offset: 0, direction: 1, min_tick: 673, max_tick: 3419}
    tibia: {id: 3, offset: 1024, direction: 1, min_tick: 673, max_tick: 3419}
  - name: lm
    mount: [0.0, 0.075, 0.0]     # trunk frame [m]
    mount_yaw_deg: 90.0
    coxa:  {id: 4, offset: 0, direction: 1, min_tick: 1007, max_tick: 3089}
    femur: {id: 5, offset: 0, direction: 1, min_tick: 673, max_tick: 3419}
    tibia: {id: 6, offset: 1024, direction: 1, min_tick: 673, max_tick: 3419}
  - name: lr
    mount: [-0.12, 0.065, 0.0]     # trunk frame [m]
    mount_yaw_deg: 140.0
    coxa:  {id: 7, offset: 0, direction: 1, min_tick: 1007, max_tick: 3089}
    femur: {id: 8, offset: 0, direction: 1, min_tick: 673, max_tick: 3419}
    tibia: {id: 9, offset: 1024, direction: 1, min_tick: 673, max_tick: 3419}
  - name: rf
    mount: [0.12, -0.065, 0.0]     # trunk frame [m]
    mount_yaw_deg: -40.0
    coxa:  {id: 10, offset: 0, direction: 1, min_tick: 1007, max_tick: 3089}
    femur: {id: 11, offset: 0, direction: -1, min_tick: 673, max_tick: 3419}
    tibia: {id: 12, offset: -1024, direction: -1, min_tick: 673, max_tick: 3419}
  - name: rm
    mount: [0.0, -0.075, 0.0]     # trunk frame [m]
    mount_yaw_deg: -90.0
    coxa:  {id: 13, offset: 0, direction: 1, min_tick: 1007, max_tick: 3089}
    femur: {id: 14, offset: 0, direction: -1, min_tick: 673, max_tick: 3419}
    tibia: {id: 15, offset: -1024, direction: -1, min_tick: 673, max_tick: 3419}
  - name: rr
    mount: [-0.12, -0.065, 0.0]     # trunk frame [m]
    mount_yaw_deg: -140.0
    coxa:  {id: 16, offset: 0, direction: 1, min_tick: 1007, max_tick: 3089}
    femur: {id: 17, offset: 0, direction: -1, min_tick: 673, max_tick: 3419}
    tibia: {id: 18, offset: -1024, direction: -1, min_tick: 673, max_tick: 3419}

stance:
  height: 0.09               # trunk mount plane above the foot tips [m]
  radius: 0.125              # foot distance from its mount along the leg [m]
