# A real hexapod on a USB-serial adapter (e.g. a USB2AX or U2D2) at /dev/ttyUSB0.
# `hexa run config/hardware.yaml`; every field and its default: docs/configuration.md.

robot: robot.yaml                 # the same description the twin uses: geometry, ids, offsets

backend:
  kind: serial                    # talk to real servos instead of the twin
  serial:
    port: /dev/ttyUSB0            # the adapter's device; a pyserial URL works too
    baudrate: null                # null: use bus.baudrate below
    echo: false                   # true if the adapter echoes its own transmissions

bus:
  baudrate: 1000000               # the servos' line rate [bit/s] (AX-12A factory default)
  return_delay_us: 500            # the servos' Return Delay Time [µs]; factory default 500,
                                  # lower it (e.g. 0 or 20) to fit more reads in a t_con
  status_return_level: 2          # servos reply to every instruction (factory default)
  retries: 2                      # extra attempts after a lost or corrupted reply
  timeout_margin_ms: 2.0          # slack added to the computed reply time [ms]
  timeout_margin_factor: 0.5      # ... and the wire time stretched by 50 %

gait:
  name: tripod                    # start open loop; switch to adaptive once calibrated
  t_con_ms: 10.0                  # control period [ms]
  t_des_s: 0.5                    # swing-down duration [s]
  stride_m: 0.03                  # a short stride for a first walk [m]
  swing_height_m: 0.03            # foot lift [m]
  direction_deg: 0.0              # 0 forward, 90 left, 180 back, -90 right
  turn_deg_per_cycle: 0.0         # trunk yaw per gait cycle, positive turns left
  body_height_m: null             # null: the robot's stance height

plugins:
  contact_detector: null          # null: the gait's default (open-loop gaits need none)
  leveler: null                   # null: the gait's default
  sinks: [mcap]                   # telemetry sinks used when recording
  block: []                       # plugins to ignore, e.g. [gait:pentapod]

run:
  duration_s: 20.0                # stop after 20 s of walking ...
  distance_m: null                # ... (not measured without the twin)
  gait_cycles: null               # ... or after this many gait cycles

telemetry:
  file: runs/hardware.mcap        # record set points, readings, events and bus statistics
  servo_rate_hz: null             # null: every control tick
  bus_stats_rate_hz: 1.0          # bus counters once a second

calibration:
  file: null                      # thresholds from `hexa calibrate`, e.g. eps.yaml
  default_epsilon_ticks: 8.0      # ε for legs without a calibrated value [ticks]
  epsilon_ticks: {}               # per-leg ε overrides, e.g. {lf: 9.0}

faults: {}                        # fault injection is for the emulator and the twin only

seed: 0                           # seeds any randomness of the run
