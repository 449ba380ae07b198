"""The assembled robot: the library API for embedding hexa in a program of one's own.

:class:`Robot` puts the parts together — backend (twin, serial port or loopback emulator), bus
actor, joint table, control loop, event bus, odometry and the plugins the config names (gait,
leveler, contact detector, telemetry sinks) — and offers everything as ``async`` calls::

    async with Robot.from_config("config/sim-flat.yaml") as robot:
        await robot.stand_up()
        await robot.walk(duration_s=5)
        await robot.stand_down()
        await robot.torque_off()

The twin runs in virtual time: run such a program with :func:`hexa.run` (which picks the right
event loop) or on a :class:`~hexa.sim.virtual_time.VirtualTimeLoop`. A serial port runs on a
normal asyncio loop. Leaving the ``async with`` stops the gait and the control loop and closes
the bus; it neither stands the robot down nor turns torque off (a robot left standing stays up).
"""

from __future__ import annotations

import asyncio
import contextlib
import math
from collections.abc import Coroutine, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from hexa import clock, log
from hexa.bus import Bus, RetryPolicy, Timing
from hexa.errors import ConfigError, KinematicsError
from hexa.events import CommandLimited, EventBus
from hexa.gaits import command as commands
from hexa.gaits.command import IDENTITY, Commands, CycleMotion, Velocity, ZeroVelocity
from hexa.gaits.context import GaitContext, GaitProgress
from hexa.gaits.stability import check_static_stability
from hexa.kinematics import BodyKinematics, BodyPose
from hexa.runtime import lifecycle
from hexa.runtime.backend import Backend, open_backend
from hexa.runtime.contact_truth import ContactJudge
from hexa.runtime.control_loop import ControlLoop
from hexa.runtime.event_log import log_events
from hexa.runtime.joints import JointReading, JointTable
from hexa.runtime.odometry import Odometry
from hexa.runtime.recording import Recording
from hexa.runtime.tick_slack import TickSlack

if TYPE_CHECKING:
    from hexa.config.models import HexaConfig
    from hexa.gaits.base import Gait
    from hexa.gaits.contracts import ContactDetector, Leveler
    from hexa.imu import Imu
    from hexa.plugins import PluginManager


_log = log.get_logger(__name__)


@dataclass(frozen=True, slots=True)
class BodyState:
    """Where the trunk is: the robot's own estimate, and on the twin the truth."""

    time: float
    odometry: BodyPose
    """Trunk pose estimate in the odometry frame (from the robot's own commands)."""
    trunk: BodyPose | None
    """True trunk pose in the world (twin only)."""
    tilt_rad: float | None
    """Trunk tilt from vertical (twin only)."""
    fell: bool
    feet: Mapping[str, tuple[float, float, float]]
    """Foot positions in the odometry frame."""


@dataclass(frozen=True, slots=True)
class WalkLimits:
    """When a walk ends: the first limit reached (``None`` = no such limit)."""

    duration_s: float | None = None
    distance_m: float | None = None
    gait_cycles: int | None = None


def _load(config: str | Path | HexaConfig, overrides: Mapping[str, Any] | None) -> HexaConfig:
    from hexa.config.loader import apply_overrides, load_config, validate
    from hexa.config.models import HexaConfig

    if isinstance(config, HexaConfig):
        if not overrides:
            return config
        data = apply_overrides(config.model_dump(mode="python"), overrides)
        result: HexaConfig = validate(HexaConfig, data, "<config>")
        return result
    return load_config(config, overrides)


class Robot:
    """A hexapod driven by hexa (see the module docstring). Build with :meth:`from_config`."""

    def __init__(
        self,
        config: HexaConfig,
        backend: Backend,
        plugins: PluginManager,
        *,
        telemetry: str | Path | None = None,
    ) -> None:
        self.config = config
        self.backend = backend
        self.plugins = plugins
        self.kinematics = BodyKinematics(config.robot)
        self.joints = JointTable(config.robot)
        self.events = EventBus()
        self._unlog = log_events(self.events, self.joints)
        self.odometry = Odometry(self.kinematics, BodyPose(z=config.body_height_m))
        gait_cfg = config.gait
        self.gait: Gait = plugins.create(
            "gait", gait_cfg.name, robot=config.robot, gait=gait_cfg, params=gait_cfg.params
        )
        check_static_stability(
            self.gait, config.robot, config.body_height_m, gait_cfg.stability_margin_m
        )
        leveler_name = config.plugins.leveler or self.gait.default_leveler
        self.leveler: Leveler = plugins.create(
            "leveler", leveler_name, robot=config.robot, params=config.plugins.leveler_params
        )
        detector_name = config.plugins.contact_detector or self.gait.default_detector
        self.detector: ContactDetector | None = None
        if detector_name is not None:
            detector_params = {**gait_cfg.params.get("detector", {}),
                               **config.plugins.contact_detector_params}
            self.detector = plugins.create(
                "contact_detector", detector_name, robot=config.robot,
                thresholds=config.calibration,
                params={**gait_cfg.params, "detector": detector_params},
            )
        self.imu: Imu | None = self._build_imu()
        self._fall: str | None = None
        """Why the IMU says the robot fell (hardware; the twin knows it by itself)."""
        self._halt = asyncio.Event()
        self.telemetry_path = telemetry or config.telemetry.file
        self.progress = GaitProgress()
        self.command = Commands(
            CycleMotion.from_config(gait_cfg),
            self.gait.cycle_duration_s(gait_cfg.t_con_ms / 1e3, self._leveling_s()),
            gait_cfg.zero_velocity,
        )
        """The velocity command and body-pose offset the gait walks to (initially the config's
        stride, direction and turn): :meth:`set_velocity`, :meth:`set_body_pose`."""
        self.contact_truth: ContactJudge | None = None
        """On the twin (once started): every strike and swing-down judged against the twin's
        foot contacts (:mod:`hexa.runtime.contact_truth`); ``None`` on hardware."""
        self._bus: Bus | None = None
        self._loop: ControlLoop | None = None
        self._ctx: GaitContext | None = None
        self._recording: Recording | None = None
        self._gait_task: asyncio.Task[None] | None = None
        self._stop_requested = False
        self._interrupted = False
        self._started_at: float | None = None
        self._wall_start = 0.0

    @classmethod
    def from_config(
        cls,
        config: str | Path | HexaConfig,
        *,
        port: str | None = None,
        plugins: PluginManager | None = None,
        overrides: Mapping[str, Any] | None = None,
        telemetry: str | Path | None = None,
    ) -> Robot:
        """Assemble a robot from a YAML file or a :class:`HexaConfig`.

        ``port`` runs the config against a serial port instead of its backend (or
        ``"loopback"``: an in-process emulator without physics); ``overrides`` sets dotted
        fields (``{"gait.stride_m": 0.05}``); ``telemetry`` records the run to that MCAP file.
        Raises :class:`ConfigError` (field named) for a bad config or unknown plugin.
        """
        from hexa.config.loader import check_plugin_names
        from hexa.plugins import PluginManager

        cfg = _load(config, overrides)
        manager = plugins or PluginManager(block=cfg.plugins.block)
        check_plugin_names(cfg, manager, config if not hasattr(config, "robot") else "<config>")
        backend = open_backend(cfg, manager, port=port)
        return cls(cfg, backend, manager, telemetry=telemetry)

    # -- lifecycle ----------------------------------------------------------------------------

    @property
    def virtual(self) -> bool:
        """True on the twin: the robot must run on a virtual-time loop."""
        return self.backend.virtual

    @property
    def loop(self) -> ControlLoop:
        if self._loop is None:
            raise RuntimeError("robot not started: use `async with robot:`")
        return self._loop

    @property
    def context(self) -> GaitContext:
        """The context the gait, leveler and detector run with (after start)."""
        if self._ctx is None:
            raise RuntimeError("robot not started: use `async with robot:`")
        return self._ctx

    def present_registers(self) -> tuple[str, ...]:
        """The present registers the run's contact detector judges besides the position
        (its ``registers``, e.g. ``("PRESENT_CURRENT",)``): the control loop reads them with
        every position. A register a joint's servo model lacks is a ConfigError naming
        ``plugins.contact_detector``."""
        names = tuple(getattr(self.detector, "registers", ()) or ())
        for sid, model in self.config.robot.servo_models().items():
            for name in names:
                if name not in model.table:
                    raise ConfigError(
                        f"detector {getattr(self.detector, 'name', '?')!r} reads {name}, "
                        f"which servo {sid} ({model.title}) does not have",
                        field="plugins.contact_detector")
        return names

    @property
    def bus(self) -> Bus:
        if self._bus is None:
            raise RuntimeError("robot not started: use `async with robot:`")
        return self._bus

    def _tick_slack(self) -> TickSlack | None:
        """The control tick's use of its spare time on a wall clock (``realtime`` section),
        ``None`` on the twin or where the section asks for nothing."""
        rt = self.config.realtime
        if self.backend.virtual or (not rt.tick_spin_us and rt.gc == "auto"
                                    and not rt.spare_reserve_us):
            return None
        return TickSlack(rt.tick_spin_us * 1e-6, collect=rt.gc == "slack",
                         reserve_s=rt.spare_reserve_us * 1e-6)

    async def start(self) -> None:
        """Open the backend and bus, configure the servos, start the control loop."""
        if self.backend.virtual and not clock.is_virtual():
            raise ConfigError(
                "the twin runs in virtual time: run the program with hexa.run(...) "
                "or on a hexa.sim.virtual_time.VirtualTimeLoop", field="backend.kind",
            )
        self._wall_start = clock.wall()
        self._started_at = clock.now()
        cfg = self.config.bus
        bus = Bus(
            self.backend.transport,
            codec=self.plugins.create("protocol", str(self.config.bus_protocol)),
            control_table=self.config.robot.control_table,
            retry=RetryPolicy(max_attempts=1 + cfg.retries),
            timing=Timing(cfg.timeout_margin_ms / 1e3, cfg.timeout_margin_factor),
            wait=cfg.wait,
        )
        await bus.start()
        self._bus = bus
        _log.info("bus_opened", port=bus.port, baud=bus.baudrate, t=round(clock.now(), 6))
        try:
            await lifecycle.configure_servos(bus, self.joints, self.config)
            _log.info("servos_configured", servos=len(self.joints.ids), t=round(clock.now(), 6))
            if self.backend.virtual:
                # The twin's world clock starts at 0 once the servos are configured: a walk
                # does not depend on how long the start-up checks took on the wire.
                loop = asyncio.get_running_loop()
                self.backend.t0 = loop.time()
                loop.set_advance(self.backend.advance)  # type: ignore[attr-defined]
            self._loop = ControlLoop(bus, self.joints, self.config.gait.t_con_ms / 1e3,
                                     events=self.events, group_read=self.config.group_read,
                                     present_registers=self.present_registers(),
                                     slack=self._tick_slack())
            self._ctx = GaitContext(
                self.config, self.kinematics, self.joints, self._loop, self.odometry,
                self.events, self.leveler, self.detector, self.progress, self.command,
                imu=self.imu,
            )
            if self.backend.twin is not None:  # the twin's truth, beside the control path
                self.contact_truth = ContactJudge(self.backend,
                                                  detecting=self.detector is not None)
                self._ctx.observe = self.contact_truth.observe
                self._loop.add_listener(self.contact_truth.on_tick)
            if self.telemetry_path is not None:
                self._recording = Recording.open(self, self.telemetry_path)
            if self.imu is not None:
                await self.imu.open()
                if self._watches_tilt:
                    self._loop.add_listener(self._watch_tilt)
            self._loop.start()
            _log.info("control_loop_started", t_con_ms=self.config.gait.t_con_ms,
                      t=round(clock.now(), 6))
        except BaseException:
            await self.aclose()
            raise

    def _say_if_uncalibrated(self) -> None:
        """Warn (``contact_uncalibrated``) as a walk starts when the contact detector judges
        some legs against the default ε: a threshold holds for one setup only, and a default
        too small for it strikes in mid-air (the position-error detector's free-swing error
        at t_con 4 ms is 14–25 ticks)."""
        if self.detector is None:
            return
        calibration = self.config.calibration
        legs = [leg.name for leg in self.config.robot.legs
                if leg.name not in calibration.epsilon_ticks]
        if legs:
            _log.warning(
                "contact_uncalibrated", legs=legs, epsilon=calibration.default_epsilon_ticks,
                hint="`hexa calibrate CONFIG` measures ε per leg for this setup "
                     "(calibration.file)",
            )

    async def aclose(self) -> None:
        """Stop the gait (cancelling it mid-phase if need be), the control loop and the bus."""
        with contextlib.suppress(Exception):
            await self.stop_gait(now=True)
        try:
            if self._loop is not None:
                with contextlib.suppress(Exception):
                    await self._loop.stop()
            if self._bus is not None:
                await self._bus.aclose()
                _log.info("bus_closed", port=self._bus.port)
        finally:
            if self.imu is not None:
                with contextlib.suppress(Exception):
                    await self.imu.close()
            if self._recording is not None:
                self._recording.close()
            self.events.close()
            if self.backend.virtual and clock.is_virtual():
                asyncio.get_running_loop().set_advance(None)  # type: ignore[attr-defined]

    async def __aenter__(self) -> Robot:
        await self.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.aclose()

    # -- posture and torque -------------------------------------------------------------------

    async def torque_on(self) -> None:
        """Goals to the present positions, then torque on every servo."""
        await lifecycle.torque_on(self.context)

    async def torque_off(self) -> None:
        """Torque off every servo (stand down first, or the robot drops)."""
        await self.stop_gait(now=True)
        await lifecycle.torque_off(self.context)
        _log.info("torque_off", t=round(clock.now(), 6))

    async def stand_up(self) -> None:
        """Torque on, then stand in the nominal stance at the body height (offset by the
        body pose when one was set)."""
        await lifecycle.torque_on(self.context)
        await lifecycle.stand_up(self.context)
        self.command.applied_offset = IDENTITY
        await self._repose()
        _log.info("stood_up", body_height_m=self.config.body_height_m, t=round(clock.now(), 6))

    async def stand_down(self) -> None:
        """Stop any gait, lower lifted feet, lower the trunk to sitting height."""
        await self.stop_gait(now=True)
        offset = self.command.body_offset
        self.command.body_offset = IDENTITY
        try:
            await self._repose()
        finally:
            self.command.body_offset = offset
        await lifecycle.stand_down(self.context, self.gait.order)
        self.command.applied_offset = IDENTITY
        _log.info("stood_down", t=round(clock.now(), 6))

    # -- commands -----------------------------------------------------------------------------

    @property
    def velocity(self) -> Velocity:
        """The applied velocity command (what was asked, as limited to the legs' reach)."""
        return self.command.velocity

    @property
    def body_pose(self) -> BodyPose:
        """The body-pose offset held (as limited to the legs' reach)."""
        return self.command.body_offset

    @property
    def zero_velocity(self) -> ZeroVelocity:
        """What a zero velocity command does: "mark_time" (step in place) or "stop" (stop
        stepping after the step until a non-zero command); default ``gait.zero_velocity``."""
        return self.command.zero_velocity

    @zero_velocity.setter
    def zero_velocity(self, mode: ZeroVelocity) -> None:
        if mode not in commands.ZERO_VELOCITIES:
            raise ValueError(f"zero_velocity must be one of {commands.ZERO_VELOCITIES}")
        self.command.zero_velocity = mode

    def set_velocity(
        self, vx_m_s: float = 0.0, vy_m_s: float = 0.0, yaw_rate_deg_s: float = 0.0
    ) -> Velocity:
        """Walk at this velocity (trunk frame: forward, left [m/s], yaw rate, positive left
        [deg/s]) from the next step on; returns the applied command.

        The stride, direction and turn of each step follow from the command and the gait
        cycle's nominal duration. A command beyond the legs' reach is scaled down (direction
        kept) to the largest that fits and a :class:`~hexa.events.CommandLimited` event is
        published. Works before :meth:`start_gait` too. Raises ValueError for a non-finite
        number."""
        requested = Velocity(float(vx_m_s), float(vy_m_s), float(yaw_rate_deg_s))
        offset, cycle_s = self.command.body_offset, self.command.cycle_s

        def fits(v: Velocity) -> bool:
            return self._reach_error(CycleMotion.from_velocity(v, cycle_s), offset) is None

        applied = commands.limit_velocity(requested, fits)
        self.command.apply(requested, applied)
        if applied != requested:
            reason = self._reach_error(CycleMotion.from_velocity(requested, cycle_s), offset)
            self._publish_limited("velocity", tuple(requested.as_dict().values()),
                                  tuple(applied.as_dict().values()), reason or "out of reach")
        return applied

    async def set_body_pose(
        self, x: float = 0.0, y: float = 0.0, z: float = 0.0,
        roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0,
    ) -> BodyPose:
        """Offset the trunk over its feet: x forward, y left, z up [m], roll, pitch, yaw
        [rad], in the trunk's walking frame. Standing, the trunk moves there now (over
        ``gait.leveling_s``); walking, at the next body shift. An offset beyond the legs' reach
        (standing on these feet, or walking at the applied velocity) is scaled down to the
        largest that fits and :class:`~hexa.events.CommandLimited` is published. Returns the
        applied offset. Raises ValueError for a non-finite number."""
        values = (x, y, z, roll, pitch, yaw)
        if not all(math.isfinite(float(v)) for v in values):
            raise ValueError(f"body pose must be finite numbers, got {values}")
        requested = BodyPose(*(float(v) for v in values))
        applied = commands.limit_pose(requested, self._pose_fits)
        self.command.body_offset = applied
        if applied != requested:
            self._publish_limited("body_pose", requested.as_tuple(), applied.as_tuple(),
                                  "out of reach")
        if self._ctx is not None and not self.walking:
            await self._repose()
        return applied

    def _leveling_s(self) -> float:
        duration = getattr(self.leveler, "duration_s", None)
        return float(duration) if duration else self.config.gait.leveling_s

    def _reach_error(self, motion: CycleMotion, offset: BodyPose) -> str | None:
        return self.gait.reach_error(self.kinematics, self.odometry.stance_trunk,
                                     self.config.body_height_m, motion, offset)

    def _pose_fits(self, offset: BodyPose) -> bool:
        if self._reach_error(self.command.motion, offset) is not None:
            return False
        if self._ctx is None:
            return True
        frame = self.command.frame(self.odometry.body)
        try:
            self.kinematics.set_points(dict(self.odometry.feet), commands.compose(frame, offset))
        except KinematicsError:
            return False
        return True

    async def _repose(self) -> None:
        """Move the trunk over fixed feet to the held body-pose offset (when it differs)."""
        cmd = self.command
        if cmd.body_offset == cmd.applied_offset:
            return
        await commands.repose(self.context, self.config.gait.leveling_s)

    def _publish_limited(
        self, what: Literal["velocity", "body_pose"], requested: tuple[float, ...],
        applied: tuple[float, ...], reason: str,
    ) -> None:
        if self.events.closed:
            return
        try:
            now = clock.now()
        except RuntimeError:  # before the loop runs
            now = 0.0
        self.events.publish(CommandLimited(time=now, command=what, requested=requested,
                                           applied=applied, reason=reason))

    # -- walking ------------------------------------------------------------------------------

    @property
    def walking(self) -> bool:
        return self._gait_task is not None and not self._gait_task.done()

    def _until(self, limits: WalkLimits) -> Any:
        t0, c0 = clock.now(), self.progress.cycles
        origin = self._origin()
        slack = self.config.gait.t_con_ms / 2e3  # a duration counts in whole ticks

        def done() -> bool:
            if self._stop_requested or self._interrupted or self.fell():
                return True
            if limits.duration_s is not None and clock.now() - t0 >= limits.duration_s - slack:
                return True
            if limits.gait_cycles is not None and self.progress.cycles - c0 >= limits.gait_cycles:
                return True
            return limits.distance_m is not None and self._along(origin) >= limits.distance_m

        return done

    async def walk(
        self,
        *,
        duration_s: float | None = None,
        distance_m: float | None = None,
        gait_cycles: int | None = None,
    ) -> GaitProgress:
        """Walk with the configured gait until the first limit is reached (the config's
        ``run`` section when none is given), a fall (twin) or :meth:`stop_gait`. Stops between
        steps, so the last step completes. Cancelling it stops the gait mid-phase."""
        if duration_s is None and distance_m is None and gait_cycles is None:
            run = self.config.run
            duration_s, distance_m, gait_cycles = run.duration_s, run.distance_m, run.gait_cycles
        self.start_gait(WalkLimits(duration_s, distance_m, gait_cycles))
        task = self._gait_task
        assert task is not None
        try:
            await asyncio.shield(task)
        except asyncio.CancelledError:
            await self.stop_gait(now=True)
            raise
        finally:
            if task.done() and self._gait_task is task:
                self._gait_task = None
        return self.progress

    def request_stop(self) -> None:
        """Ask the gait to stop after its current step, now or when it starts (safe from a
        signal handler); :attr:`stop_requested` stays true."""
        self._interrupted = True

    @property
    def stop_requested(self) -> bool:
        return self._interrupted

    def start_gait(self, limits: WalkLimits | None = None) -> None:
        """Start walking in the background until :meth:`stop_gait` (or ``limits``)."""
        if self.walking:
            raise RuntimeError("a gait is already running")
        self._stop_requested = False
        self._say_if_uncalibrated()
        until = self._until(limits or WalkLimits())
        walking = self.gait.run(self.context, until)
        if self._watches_tilt:
            walking = self._until_fall(walking)
        self._gait_task = asyncio.get_running_loop().create_task(
            walking, name=f"gait:{self.gait.name}"
        )

    async def stop_gait(self, *, now: bool = False) -> None:
        """Stop walking: after the current step, or at once (mid-phase) with ``now``.

        Re-raises the gait's error if it failed (e.g. SafeStop, KinematicsError)."""
        task = self._gait_task
        if task is None:
            return
        self._stop_requested = True
        if now and not task.done():
            task.cancel()
        try:
            await asyncio.wait({task})
        finally:
            self._gait_task = None
        if not task.cancelled() and task.exception() is not None:
            raise task.exception()  # type: ignore[misc]

    # -- state --------------------------------------------------------------------------------

    async def joint_state(self) -> list[JointReading]:
        """Every joint's set point and present position, read in one control tick."""
        await self.context.tick(read=self.joints.ids)
        return self.joints.snapshot()

    async def body_state(self) -> BodyState:
        """The trunk's estimated (and on the twin, true) pose, tilt (the twin's, else the
        IMU's) and whether it fell."""
        tilt = self.backend.tilt()
        if tilt is None and self.imu is not None:
            tilt = self.imu.tilt()
        return BodyState(
            clock.now(), self.odometry.body, self.backend.trunk_pose(), tilt, self.fell(),
            dict(self.odometry.feet),
        )

    # -- the IMU and falls ---------------------------------------------------------------------

    def _build_imu(self) -> Imu | None:
        """The configured IMU (``imu.name``), the twin's on the twin by default, else none."""
        cfg = self.config.imu
        name = cfg.name or ("twin" if self.backend.twin is not None else None)
        if name is None:
            return None
        imu: Imu = self.plugins.create(
            "imu", name, backend=self.backend, plugins=self.plugins, params=cfg.params
        )
        return imu

    @property
    def _watches_tilt(self) -> bool:
        """A robot (not the twin, which knows its falls) with an IMU watches its tilt."""
        return self.imu is not None and self.backend.twin is None

    def fell(self) -> bool:
        """The twin says the robot fell, or (hardware) the IMU's tilt passed
        ``imu.fall_tilt_deg``."""
        return self._fall is not None or self.backend.fell()

    @property
    def fall_message(self) -> str:
        """Why the IMU said the robot fell ("" when it did not)."""
        return self._fall or ""

    def _watch_tilt(self, tick: Any) -> None:
        """Every control tick: a tilt beyond the limit (or a dead IMU) halts the gait."""
        imu = self.imu
        if imu is None or self._fall is not None:
            return
        limit = self.config.imu.fall_tilt_deg
        failure = imu.failure()
        if failure is not None:
            self._fall = f"imu {imu.name} stopped: {failure}; safe stop (no fall watch)"
        else:
            tilt = imu.tilt()
            if tilt is None or math.degrees(tilt) <= limit:
                return
            self._fall = (f"fell: trunk tilt {math.degrees(tilt):.1f}° from the imu "
                          f"{imu.name}, beyond imu.fall_tilt_deg {limit:g}°")
        self._halt.set()

    async def _until_fall(self, walking: Coroutine[Any, Any, None]) -> None:
        """Run the gait until it ends or the fall watch halts it (cancelled mid-phase)."""
        gait = asyncio.ensure_future(walking)
        halt = asyncio.ensure_future(self._halt.wait())
        try:
            await asyncio.wait({gait, halt}, return_when=asyncio.FIRST_COMPLETED)
        finally:
            halt.cancel()
            if not gait.done():
                gait.cancel()
                await asyncio.wait({gait})
        if not gait.cancelled() and gait.exception() is not None:
            raise gait.exception()  # type: ignore[misc]

    def heading(self) -> float:
        """Walking direction in the world [rad]: trunk yaw plus ``gait.direction_deg``."""
        pose = self.backend.trunk_pose() or self.odometry.body
        return pose.yaw + math.radians(self.config.gait.direction_deg)

    def _origin(self) -> tuple[float, float, float]:
        pose = self.backend.trunk_pose() or self.odometry.body
        return (pose.x, pose.y, self.heading())

    def _along(self, origin: tuple[float, float, float]) -> float:
        pose = self.backend.trunk_pose() or self.odometry.body
        x0, y0, heading = origin
        return (pose.x - x0) * math.cos(heading) + (pose.y - y0) * math.sin(heading)
