"""The run configuration: pydantic models of every section of a hexa YAML file.

Every model forbids unknown keys and is frozen. Units are in the field names (``_ms``, ``_s``,
``_m``, ``_deg``, ``_hz``). :func:`hexa.config.loader.load_config` reads a file into
:class:`HexaConfig`; ``docs/configuration.md`` is generated from these models
(``python -m hexa.config.docs``).
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, NonNegativeInt, model_validator

from hexa.config.imu import ImuConfig
from hexa.config.robot import RobotDescription
from hexa.config.sim import SimConfig
from hexa.faults import FaultSpec, TimedFault
from hexa.servo.registry import servo_model


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SerialConfig(_Section):
    """A real robot (or ``hexa emulate``) on a serial port."""

    port: str = Field("/dev/ttyUSB0", min_length=1, description="device path or pyserial URL")
    transport: str = Field(
        "serial", min_length=1,
        description="transport plugin: serial (the lean POSIX path where it exists, else "
        "pyserial-asyncio), serial-posix or pyserial-asyncio",
    )
    baudrate: int | None = Field(
        None, gt=0, le=3_000_000, description="port rate [bit/s]; default: bus.baudrate"
    )
    echo: bool = Field(
        False, description="the adapter echoes what it sends (half-duplex without TX gating)"
    )


class BackendConfig(_Section):
    """What the bus talks to: the simulated twin (default) or a serial port."""

    kind: Literal["sim", "serial"] = Field("sim", description="sim = MuJoCo twin; serial = port")
    sim: SimConfig = Field(default_factory=SimConfig, description="the twin (kind: sim)")
    serial: SerialConfig = Field(default_factory=SerialConfig, description="kind: serial")


class BusConfig(_Section):
    """The Dynamixel line: rate, servo reply settings, retries and reply timeouts."""

    baudrate: int = Field(1_000_000, gt=0, le=4_500_000, description="servo line rate [bit/s]")
    protocol: Literal[1, 2] | None = Field(
        None, description="Dynamixel protocol of the line (1 or 2; hexa plugins: protocol); "
        "default: the one the robot's servo model speaks"
    )
    group_read: Literal["auto", "fast", "sync", "single"] = Field(
        "auto", description="how a tick reads several servos: one FAST SYNC READ, one SYNC "
        "READ, or one READ each; auto: fast where the protocol and the model's firmware have "
        "it (Protocol 2.0), else single"
    )
    return_delay_us: int = Field(
        500, ge=0, le=508, multiple_of=2,
        description="servos' Return Delay Time [µs] (register value × 2; datasheet default 500)",
    )
    status_return_level: Literal[0, 1, 2] = Field(
        2, description="0: replies to PING only, 1: also READ, 2: every instruction"
    )
    retries: int = Field(2, ge=0, le=10, description="extra attempts after a timeout or corruption")
    timeout_margin_ms: float = Field(
        2.0, ge=0, le=100, description="added to the computed wire time of a reply [ms]"
    )
    timeout_margin_factor: float = Field(
        0.5, ge=0, le=10, description="wire time × (1 + factor) + margin is the reply timeout"
    )
    wait: Literal["sleep", "spin", "hybrid"] = Field(
        "sleep",
        description="how a reply is awaited: sleep in the event loop; spin on the port for the "
        "reply's expected window (a busy core); hybrid: spin for its last 0.25 ms only",
    )


class RealtimeConfig(_Section):
    """The host process of a run on a serial port: its scheduling, memory, garbage collection
    and the control tick's wait (docs/performance.md, "t_con on a serial port"). The defaults
    change nothing (safe on a shared machine); the twin ignores the section."""

    priority: int = Field(
        0, ge=0, le=99,
        description="SCHED_FIFO priority of the run (1-99; 0: normal scheduling); where it is "
        "not permitted the run says so and goes on normally scheduled",
    )
    cpus: list[NonNegativeInt] | None = Field(
        None, min_length=1,
        description="processors the run may use (sched_setaffinity); default: all",
    )
    lock_memory: bool = Field(
        False, description="lock the process's memory (mlockall): no page faults in a tick"
    )
    gc: Literal["auto", "slack"] = Field(
        "auto",
        description="auto: Python's own collections, whenever they fall due; slack: the "
        "start-up's objects frozen (gc.freeze) and young collections run only in a tick's "
        "spare time before its deadline",
    )
    tick_spin_us: int = Field(
        0, ge=0, le=1000,
        description="the tick sleeps until this long before its deadline, then spins (no "
        "late wake-up; that much of a core busy each tick: on a two-core machine under "
        "SCHED_FIFO it measured worse, docs/performance.md) [µs]",
    )
    spare_reserve_us: int = Field(
        0, ge=0, le=100_000,
        description="the watchdog's spare liveness READs leave this much of each tick free, "
        "room for a reply held up (0: they fill a tick to its predicted end; each servo is "
        "still read at least once a second) [µs]",
    )
    cpu_latency_us: int | None = Field(
        None, ge=0, le=1_000_000,
        description="hold the processors' wake-up latency to this for the run (the kernel's "
        "PM QoS, /dev/cpu_dma_latency; 0: idle processors poll instead of halting, which on a "
        "virtual machine spares the hypervisor's wake-ups, docs/performance.md); default: no "
        "request [µs]",
    )


class HeadingHoldConfig(_Section):
    """The heading and track hold: the trunk IMU corrects each step's turn and direction
    (hexa/gaits/heading.py; open loop without an IMU)."""

    enabled: bool = Field(True, description="hold the commanded heading and track with the IMU")
    yaw_gain: float = Field(
        0.8, ge=0, le=2, description="share of the heading error turned back at each step"
    )
    max_turn_deg: float = Field(
        4.0, ge=0, le=20, description="largest heading correction of one step [deg]"
    )
    track_gain: float = Field(
        0.5, ge=0, le=5, description="share of the lateral offset walked back at each step"
    )
    max_side_deg: float = Field(
        25.0, ge=0, le=60, description="largest walking-direction correction of one step [deg]"
    )


class GaitConfig(_Section):
    """Which gait plugin walks, and its parameters."""

    name: str = Field("tripod", min_length=1, description="gait plugin name (hexa plugins)")
    t_con_ms: float = Field(4.0, gt=0, le=1000, description="control period, one bus cycle [ms]")
    t_des_s: float = Field(0.5, gt=0, le=10, description="duration of a swing-down [s]")
    swing_up_s: float = Field(0.15, gt=0, le=10, description="duration of a swing-up [s]")
    swing_forward_s: float = Field(0.25, gt=0, le=10, description="duration of a swing-forward [s]")
    leveling_s: float = Field(0.3, gt=0, le=10, description="duration of a body move [s]")
    stride_m: float = Field(0.04, ge=0, le=0.2, description="foot travel per step [m]")
    swing_height_m: float = Field(0.03, gt=0, le=0.15, description="foot lift above stance [m]")
    direction_deg: float = Field(
        0.0, ge=-180, le=180, description="walking direction, trunk frame: 0 forward, 90 left"
    )
    turn_deg_per_cycle: float = Field(
        0.0, ge=-45, le=45, description="trunk yaw per gait cycle, positive = left (CCW)"
    )
    body_height_m: float | None = Field(
        None, gt=0, le=0.5, description="trunk height above ground; default: robot.stance.height"
    )
    stability_margin_m: float = Field(
        0.01, ge=0, le=0.2,
        description="least distance of the centre of mass inside the support polygon while a "
        "leg swings (static gaits; docs/robots.md) [m]",
    )
    zero_velocity: Literal["mark_time", "stop"] = Field(
        "mark_time",
        description="on a zero velocity command: step in place, or stop stepping after the step",
    )
    params: dict[str, Any] = Field(
        default_factory=dict, description="plugin-specific options, passed to the gait factory"
    )
    heading_hold: HeadingHoldConfig = Field(
        default_factory=HeadingHoldConfig, description="heading and track held with the IMU"
    )


class PluginsConfig(_Section):
    """The plugin chosen for each role other than the gait, and plugins to leave out."""

    contact_detector: str | None = Field(
        None, description="foot-strike detector; default: the gait's own choice (none if open loop)"
    )
    leveler: str | None = Field(
        None, description="leveling coordinator; default: the gait's own choice"
    )
    contact_detector_params: dict[str, Any] = Field(
        default_factory=dict,
        description="options of the contact detector (merged over gait.params.detector)",
    )
    leveler_params: dict[str, Any] = Field(
        default_factory=dict, description="options of the leveling coordinator"
    )
    sinks: list[str] = Field(
        default_factory=lambda: ["mcap"], description="telemetry sinks used when recording"
    )
    block: list[str] = Field(
        default_factory=list,
        description="entry-point names (whole plugin) or role:name (one offering) to ignore",
    )


class RunConfig(_Section):
    """How long to walk: the run ends at the first limit reached (set at least one)."""

    duration_s: float | None = Field(30.0, gt=0, description="sim or wall time to walk [s]")
    distance_m: float | None = Field(
        None, gt=0, description="trunk displacement along the walking direction [m]"
    )
    gait_cycles: int | None = Field(None, gt=0, description="complete gait cycles")

    @model_validator(mode="after")
    def _one_limit(self) -> RunConfig:
        if self.duration_s is None and self.distance_m is None and self.gait_cycles is None:
            raise ValueError("set at least one of duration_s, distance_m, gait_cycles")
        return self


class TelemetryConfig(_Section):
    """The recording of a run (off unless ``file`` is set or ``--telemetry`` given)."""

    file: str | None = Field(None, description="MCAP file to write (relative to the working dir)")
    servo_rate_hz: float | None = Field(
        None, gt=0, description="set points and readings per servo; default: every control tick"
    )
    pose_rate_hz: float = Field(100.0, gt=0, le=10_000, description="trunk pose (twin) [Hz]")
    imu_rate_hz: float | None = Field(
        None, gt=0, description="IMU samples; default: every sample the backend gives"
    )
    bus_stats_rate_hz: float = Field(1.0, gt=0, le=1000, description="bus counters [Hz]")
    frame_rate_hz: float = Field(
        30.0, gt=0, le=10_000,
        description="Foxglove link frames and joint states (/tf, /joint_states) [Hz]",
    )
    chunk_size_kib: int = Field(
        64, ge=1, le=65536, description="MCAP chunk size; a crash loses at most one chunk [KiB]"
    )


class CalibrationConfig(_Section):
    """Contact thresholds ε per leg: from a calibration file, then explicit values. In the
    detector's unit: ticks for the position detectors, mA for present-current."""

    file: str | None = Field(
        None, description="thresholds file written by hexa calibrate (relative to this config)"
    )
    default_epsilon_ticks: float = Field(
        8.0, gt=0, le=1023, description="ε for legs without a calibrated value [ticks]"
    )
    epsilon_ticks: dict[str, float] = Field(
        default_factory=dict, description="per-leg ε, overriding the file [ticks]"
    )

    def epsilon(self, leg: str) -> float:
        """ε of ``leg`` in ticks."""
        return self.epsilon_ticks.get(leg, self.default_epsilon_ticks)


class TimedFaultConfig(_Section):
    id: int = Field(ge=0, le=253, description="servo id")
    at_s: float = Field(0.0, ge=0, description="from this time into the run [s]")
    for_s: float | None = Field(
        None, gt=0, description="for this long [s] (none: to the end of the run); an "
        "overload or overheat of a Protocol 2.0 servo latches at at_s, again if rebooted "
        "within for_s",
    )


class FaultsConfig(_Section):
    """Injected faults (the emulator and the twin only)."""

    corrupt_rate: float = Field(0.0, ge=0, le=1, description="share of replies with bits flipped")
    drop_rate: float = Field(0.0, ge=0, le=1, description="share of replies lost")
    delay_ms: float = Field(0.0, ge=0, le=1000, description="extra delay of every reply [ms]")
    silence: list[TimedFaultConfig] = Field(
        default_factory=list, description="servos that stop answering: [{id, at_s, for_s}]"
    )
    overload: list[TimedFaultConfig] = Field(
        default_factory=list, description="servos reporting overload: [{id, at_s, for_s}]"
    )
    overheat: list[TimedFaultConfig] = Field(
        default_factory=list, description="servos reporting overheating: [{id, at_s, for_s}]"
    )

    def to_spec(self) -> FaultSpec:
        """The :class:`hexa.faults.FaultSpec` the emulator and twin apply."""

        def timed(items: list[TimedFaultConfig]) -> tuple[TimedFault, ...]:
            return tuple(TimedFault(f.id, f.at_s, f.for_s) for f in items)

        return FaultSpec(
            corrupt_rate=self.corrupt_rate, drop_rate=self.drop_rate, delay_ms=self.delay_ms,
            silence=timed(self.silence), overload=timed(self.overload),
            overheat=timed(self.overheat),
        )


class SafetyConfig(_Section):
    """What a run does when a servo latches a hardware error (Overload, Overheating)."""

    reboot_on_error: bool = Field(
        False, description="recover instead of a safe stop: the servo's load waited out, "
        "REBOOT (Protocol 2.0) or Torque Limit restored (AX), its joint back, walk on",
    )
    max_recoveries: int = Field(3, ge=0, le=100, description="recoveries per run, then stop")
    unloaded_fraction: float = Field(
        0.15, gt=0, le=1, description="load below this share of stall torque: leg unloaded"
    )
    unload_timeout_s: float = Field(
        3.0, gt=0, le=60, description="longest wait for the load to go before stopping [s]"
    )


class RosConfig(_Section):
    """The ROS 2 node of ``hexa run --ros``: its name, topics, frames and publishing rate."""

    node_name: str = Field("hexa", min_length=1, description="the node's name")
    namespace: str = Field("", description="the node's namespace (empty: none)")
    rate_hz: float = Field(
        50.0, gt=0, le=1000, description="joint states, odometry, tf and IMU per second"
    )
    cmd_vel: str = Field("/cmd_vel", min_length=1, description="geometry_msgs/Twist subscribed")
    joint_states: str = Field(
        "/joint_states", min_length=1, description="sensor_msgs/JointState published"
    )
    odom: str = Field("/odom", min_length=1, description="nav_msgs/Odometry published")
    tf: str = Field("/tf", min_length=1, description="tf2_msgs/TFMessage published")
    imu: str = Field("/imu/data", min_length=1, description="sensor_msgs/Imu published")
    foot_strikes: str = Field(
        "/foot_strikes", min_length=1, description="std_msgs/String (JSON), one per strike"
    )
    cmd_vel_timeout_s: float | None = Field(
        None, gt=0, description="stop (zero velocity) when no Twist came for this long; none: hold"
    )
    odom_frame: str = Field("odom", min_length=1, description="frame of the odometry")
    base_frame: str = Field("base_link", min_length=1, description="frame of the trunk")


class HexaConfig(_Section):
    """A whole run configuration (what ``hexa run CONFIG`` reads)."""

    robot: RobotDescription = Field(
        default_factory=RobotDescription,
        description="the robot description, inline or a YAML file path relative to this config",
    )
    backend: BackendConfig = Field(default_factory=BackendConfig)
    bus: BusConfig = Field(default_factory=BusConfig)
    gait: GaitConfig = Field(default_factory=GaitConfig)
    plugins: PluginsConfig = Field(default_factory=PluginsConfig)
    run: RunConfig = Field(default_factory=RunConfig)
    telemetry: TelemetryConfig = Field(default_factory=TelemetryConfig)
    calibration: CalibrationConfig = Field(default_factory=CalibrationConfig)
    faults: FaultsConfig = Field(default_factory=FaultsConfig)
    safety: SafetyConfig = Field(default_factory=SafetyConfig)
    imu: ImuConfig = Field(default_factory=ImuConfig)
    ros: RosConfig = Field(default_factory=RosConfig)
    realtime: RealtimeConfig = Field(default_factory=RealtimeConfig)
    seed: int = Field(0, ge=0, description="seeds fault injection and any randomness of a run")

    @model_validator(mode="after")
    def _cross_check(self) -> HexaConfig:
        ids = set(self.robot.servo_ids)
        for kind in ("silence", "overload", "overheat"):
            for i, fault in enumerate(getattr(self.faults, kind)):
                if fault.id not in ids:
                    raise _FieldError(
                        f"faults.{kind}[{i}].id", f"servo {fault.id} is not in the robot"
                    )
        if self.bus.group_read in ("fast", "sync") and self.bus_protocol != 2:
            raise _FieldError(
                "bus.group_read", f"{self.bus.group_read!r} needs Protocol 2.0 (SYNC READ); "
                f"the bus speaks Protocol {self.bus_protocol}.0"
            )
        legs = {leg.name for leg in self.robot.legs}
        for leg in self.calibration.epsilon_ticks:
            if leg not in legs:
                raise _FieldError(
                    "calibration.epsilon_ticks", f"unknown leg {leg!r} (legs: {', '.join(legs)})"
                )
        return self

    @property
    def body_height_m(self) -> float:
        """The trunk height to walk at: the gait's override, else the robot's stance."""
        return self.gait.body_height_m or self.robot.stance.height

    @property
    def serial_baudrate(self) -> int:
        return self.backend.serial.baudrate or self.bus.baudrate

    @property
    def bus_protocol(self) -> int:
        """The line's protocol: ``bus.protocol``, else the first the robot's model speaks."""
        if self.bus.protocol is not None:
            return self.bus.protocol
        return servo_model(self.robot.servo).protocols[0]

    @property
    def group_read(self) -> Literal["fast", "sync", "single"]:
        """How a tick reads several servos (``bus.group_read`` with ``auto`` resolved)."""
        if self.bus.group_read != "auto":
            return self.bus.group_read
        if self.bus_protocol == 2 and servo_model(self.robot.servo).fast_sync_read_firmware:
            return "fast"
        return "sync" if self.bus_protocol == 2 else "single"


class _FieldError(ValueError):
    """A cross-section check failing at a field path (the loader reports ``path``)."""

    def __init__(self, path: str, message: str) -> None:
        self.path = path
        super().__init__(f"{path}: {message}")
