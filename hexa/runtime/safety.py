"""Safety: notice a servo that stopped answering within a few ticks, and stop safely after.

An open-loop gait only SYNC WRITEs, which no servo answers, so a servo gone silent would go
unnoticed. The :class:`Watchdog` adds a rotating batch of liveness READs to every control tick
(sized to a share of the period) as *spare* reads — made only where the tick has room for them,
so they never stretch t_con (:mod:`hexa.runtime.control_loop`) — reads the servo left unread
longest on the next tick whatever it costs once it is :data:`OVERDUE_S` overdue, and reads a
servo that missed once on every tick after, so the control loop's consecutive-miss rule raises
:class:`~hexa.errors.SafeStop` a few ticks after the servo falls silent (in the twin: 40–95 ms at
t_con 10 ms, see docs/reliability.md).

When the control loop has died of such a fault, the posture code that goes through the loop can
no longer run. :func:`safe_stop` then works on the bus directly: the legs hold their last set
points, lifted feet go down and the trunk is lowered to sitting height as far as the kinematics
allow (SYNC WRITEs need no reply, so a silent servo does not block them), then torque goes off
on every servo. It returns one line naming the servo, its leg and joint, and the cause.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from hexa import clock, log
from hexa.bus import transaction_wire_time
from hexa.errors import HexaError, KinematicsError, SafeStop
from hexa.events import Fault
from hexa.gaits.motion import lerp, lerp_pose, smooth
from hexa.kinematics import BodyPose, Vec3
from hexa.protocol.errors import ALERT, ErrorFlag, decode_error
from hexa.runtime.control_loop import ControlLoop
from hexa.runtime.joints import JointTable
from hexa.servo.model import ServoModel

if TYPE_CHECKING:
    from hexa.gaits.context import GaitProgress
    from hexa.runtime.robot import Robot

_log = log.get_logger(__name__)

LIVENESS_SHARE = 0.4
"""Share of the control period the watchdog's READs may take."""
LOWER_S = 1.0
"""Duration of the trunk lowering after a fault [s]."""
SIT_CLEARANCE_M = 0.01
"""Trunk underside above the ground when lowered."""
SHUTDOWN_BITS = int(ErrorFlag.OVERLOAD | ErrorFlag.OVERHEATING)
"""Error bits that end a run: the AX-12A's default Shutdown mask (36)."""
OVERDUE_S = 1.0
"""Time after which a servo no READ reached is read on the next tick even when the tick has no
room (one such servo a tick, the longest unread first): a port too slow for spare reads during
a swing-down still gets its liveness, at the cost of an overrun now and then."""
REACH_STEPS = 40
"""Resolution of the search for the lowest reachable pose."""


class Watchdog:
    """Liveness READs of ``ids`` through ``loop``: ``batch`` servos per tick in rotation, plus
    every servo whose last READ failed. Use as ``async with Watchdog(...)`` or start/stop."""

    def __init__(
        self,
        loop: ControlLoop,
        ids: Sequence[int],
        batch: int,
        *,
        joints: JointTable | None = None,
        shutdown_bits: int = SHUTDOWN_BITS,
        models: Mapping[int, ServoModel] | None = None,
    ) -> None:
        if batch < 1:
            raise ValueError(f"batch must be >= 1, got {batch}")
        self.loop = loop
        self.ids = list(ids)
        self.batch = min(batch, len(self.ids)) if self.ids else 0
        self.joints = joints
        self.shutdown_bits = shutdown_bits
        self.models = dict(models or {})
        """Servo models by id: a Protocol 2.0 model's Alert bit is judged by its Hardware
        Error Status, read and named (the 1.0 error bits mean something else there)."""
        self._task: asyncio.Task[None] | None = None
        self._withdraw: Callable[[], None] | None = None
        self._alarm: asyncio.Future[SafeStop] | None = None
        self.suspects: set[int] = set()
        """Servos whose last liveness READ failed."""

    @classmethod
    def for_robot(cls, robot: Robot, share: float = LIVENESS_SHARE) -> Watchdog:
        """A watchdog over every joint, its batch filling ``share`` of the control period."""
        bus = robot.bus
        ids = robot.joints.ids
        read_s = max(
            transaction_wire_time(8, 8, bus.baudrate, bus.return_delay(sid)) for sid in ids
        )
        batch = max(1, int(share * robot.loop.period_s / read_s))
        return cls(robot.loop, ids, batch, joints=robot.joints,
                   models=robot.config.robot.servo_models())

    @property
    def cycle_ticks(self) -> int:
        """Ticks between two liveness READs of one healthy servo."""
        return -(-len(self.ids) // self.batch) if self.batch else 0

    def start(self) -> None:
        if self._task is not None:
            raise RuntimeError("a Watchdog can be started once")
        loop = asyncio.get_running_loop()
        self._alarm = loop.create_future()
        # what a tick must carry for liveness: one READ (a suspect, an overdue servo); the rest
        # of the batch is read only where the tick has room
        self._withdraw = self.loop.reserve_reads(self, min(1, self.batch))
        self._task = loop.create_task(self._run(), name="hexa-watchdog")

    async def alarm(self) -> SafeStop:
        """Wait until a servo reports a shutdown bit (Overload, Overheating by default: the
        AX-12A's Shutdown mask 36, which zeroes its Torque Limit) and return the SafeStop."""
        if self._alarm is None:
            raise RuntimeError("watchdog not started")
        return await asyncio.shield(self._alarm)

    async def stop(self) -> None:
        """Stop asking for READs (idempotent)."""
        if self._withdraw is not None:
            self._withdraw()
            self._withdraw = None
        task = self._task
        if task is not None and not task.done():
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task

    async def __aenter__(self) -> Watchdog:
        self.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.stop()

    async def _run(self) -> None:
        if not self.ids:
            return
        ids, n = self.ids, len(self.ids)
        start = 0
        overdue_ticks = max(OVERDUE_S / self.loop.period_s, 2 * self.cycle_ticks)
        last_read: dict[int, int] = {}
        index = -1
        while True:
            batch = [ids[(start + k) % n] for k in range(self.batch)]
            wanted = set(self.suspects)
            if last_read:
                oldest = min(ids, key=last_read.__getitem__)
                if index - last_read[oldest] > overdue_ticks:
                    wanted.add(oldest)
            try:
                tick = await self.loop.next_tick(read=wanted, spare=batch)
            except (HexaError, RuntimeError):
                return  # the loop died (the gait gets its SafeStop) or was stopped
            index = tick.index
            positions = tick.positions
            for sid in positions:
                last_read[sid] = index
            for sid in ids:
                last_read.setdefault(sid, index)
            # the rotation moves past the batch's servos the tick read or tried (all, where it
            # had room); one that missed is a suspect, read every tick until it answers
            missed = self.loop.missed_in_a_row
            start = (start + sum(1 for sid in batch if sid in positions or missed(sid))) % n
            self.suspects = {sid for sid in wanted.union(batch) if missed(sid)}
            alerted = self._check_alarms(positions)
            if alerted is not None:
                try:
                    await self._name_hardware_error(alerted)
                except (HexaError, RuntimeError):
                    return

    def _where(self, sid: int) -> tuple[str, str | None]:
        if self.joints is not None and sid in self.joints.ids:
            row = self.joints.row(sid)
            return f"servo {sid} ({row.leg}.{row.joint})", row.leg
        return f"servo {sid}", None

    def _check_alarms(self, read: Iterable[int]) -> int | None:
        """Raise the alarm for a Protocol 1.0 shutdown bit; return the first Protocol 2.0
        servo whose status carries the Alert bit (its Hardware Error Status is read next)."""
        if self._alarm is None or self._alarm.done():
            return None
        servo_error = self.loop.servo_error
        models = self.models
        for sid in read:
            model = models.get(sid)
            if model is not None and model.hardware_errors:
                if servo_error(sid) & ALERT:
                    return sid
                continue
            bits = servo_error(sid) & self.shutdown_bits
            if bits:
                where, leg = self._where(sid)
                flags = ", ".join(decode_error(bits))
                self._alarm.set_result(SafeStop(
                    f"{where}: {flags} reported (a shutdown bit: its torque is off)",
                    servo_id=sid, leg=leg, hardware_error=True,
                ))
                return None
        return None

    async def _name_hardware_error(self, sid: int) -> None:
        """READ the Hardware Error Status of ``sid`` (inside a tick) and raise the alarm
        naming its bits."""
        model = self.models[sid]
        register = model.table.HARDWARE_ERROR_STATUS
        bits = await self.loop.on_bus(lambda bus: bus.read(sid, register))
        if self._alarm is None or self._alarm.done() or not bits:
            return
        where, leg = self._where(sid)
        names = ", ".join(model.describe_hardware_error(bits)) or f"bits 0x{bits:02x}"
        self._alarm.set_result(SafeStop(
            f"{where}: Hardware Error Status {names} (its torque is off until a REBOOT)",
            servo_id=sid, leg=leg, hardware_error=True,
        ))


async def walk_safely(
    robot: Robot,
    *,
    duration_s: float | None = None,
    distance_m: float | None = None,
    gait_cycles: int | None = None,
) -> GaitProgress:
    """:meth:`Robot.walk` under a :class:`Watchdog`: a silent servo ends it with the control
    loop's SafeStop, a shutdown bit (Overload, Overheating) with the watchdog's, the gait
    stopped at once. With ``safety.reboot_on_error`` a servo that latched a hardware error is
    recovered instead (:func:`hexa.runtime.recovery.recover_servo`, a Fault ``recovered``
    published) and the walk goes on for what is left of its limits, up to
    ``safety.max_recoveries`` times. Otherwise the same as ``robot.walk``."""
    safety = robot.config.safety
    started, cycles0 = clock.now(), robot.progress.cycles
    recoveries = 0
    while True:
        try:
            return await _walk_watched(robot, duration_s, distance_m, gait_cycles)
        except SafeStop as stop:
            if not (safety.reboot_on_error and stop.hardware_error
                    and stop.servo_id is not None and recoveries < safety.max_recoveries):
                raise
            from hexa.runtime.recovery import recover_servo

            recoveries += 1
            line = await recover_servo(robot, stop.servo_id)
            robot.context.publish(Fault(time=clock.now(), kind="recovered",
                                        message=f"{stop}; {line}", servo_id=stop.servo_id,
                                        leg=stop.leg))
        if duration_s is not None:
            duration_s = max(duration_s - (clock.now() - started), 1e-3)
            started = clock.now()
        if gait_cycles is not None:
            gait_cycles = max(gait_cycles - (robot.progress.cycles - cycles0), 1)
            cycles0 = robot.progress.cycles


async def _walk_watched(
    robot: Robot, duration_s: float | None, distance_m: float | None, gait_cycles: int | None
) -> GaitProgress:
    async with Watchdog.for_robot(robot) as watchdog:
        walk = asyncio.ensure_future(robot.walk(
            duration_s=duration_s, distance_m=distance_m, gait_cycles=gait_cycles))
        alarm = asyncio.ensure_future(watchdog.alarm())
        try:
            await asyncio.wait({walk, alarm}, return_when=asyncio.FIRST_COMPLETED)
        finally:
            pending = [t for t in (walk, alarm) if not t.done()]
            for task in pending:
                task.cancel()
            if pending:
                await asyncio.wait(pending)
        if not walk.cancelled() and walk.exception() is None:
            return walk.result()
        if not alarm.cancelled() and alarm.exception() is None:
            raise alarm.result()
        return walk.result()  # re-raises the walk's error


@dataclass(frozen=True, slots=True)
class SafeStopReport:
    """What :func:`safe_stop` did."""

    message: str
    """One line: servo, leg and joint, cause."""
    lowered_m: float
    """How far the trunk was lowered (odometry) [m]."""
    torque_off: bool
    """Whether the torque-off SYNC WRITE went out."""


def describe(robot: Robot, cause: BaseException) -> str:
    """One line naming the servo, its leg and joint (when known), and the cause."""
    sid = getattr(cause, "servo_id", None)
    text = str(cause)
    if sid is None or sid not in robot.joints.ids:
        return f"safe stop: {text}"
    row = robot.joints.row(sid)
    where = f"servo {sid} ({row.leg}.{row.joint})"
    if text.startswith(where):
        return f"safe stop: {text}"
    return f"safe stop: {where}: {text}"


async def safe_stop(robot: Robot, cause: BaseException) -> SafeStopReport:
    """Bring a robot whose run failed with ``cause`` to rest (see the module docstring).

    Call after the gait has stopped. With the control loop still running, prefer the normal
    stand-down; this function is for a loop that died (or a bus that refuses more traffic).
    Never raises a :class:`HexaError`: what could not be done is reported.
    """
    message = describe(robot, cause)
    _log.warning("safe_stop", cause=message, t=round(clock.now(), 6))
    lowered = 0.0
    with contextlib.suppress(HexaError, RuntimeError):
        lowered = await _lower_trunk(robot)
    done = False
    try:
        await robot.bus.sync_write("TORQUE_ENABLE", dict.fromkeys(robot.joints.ids, 0))
        done = True
    except (HexaError, RuntimeError):
        message += " (torque off failed: the bus is gone)"
    return SafeStopReport(message, lowered, done)


async def _lower_trunk(robot: Robot) -> float:
    """Lower lifted feet and the trunk together, by direct SYNC WRITEs at t_con along a smooth
    profile, to the seated pose or the last reachable pose short of it; the height given up."""
    odometry, kinematics, config = robot.odometry, robot.kinematics, robot.config
    body = odometry.body
    ground = body.z - config.body_height_m
    seated_z = ground + min(config.body_height_m,
                            config.robot.trunk.size[2] / 2 + SIT_CLEARANCE_M)
    seated = BodyPose(body.x, body.y, seated_z, 0.0, 0.0, body.yaw)
    start_feet = dict(odometry.feet)
    end_feet = {leg: (p[0], p[1], min(p[2], ground)) for leg, p in start_feet.items()}

    def pose_at(u: float) -> tuple[BodyPose, dict[str, Vec3]]:
        feet = {leg: lerp(start_feet[leg], end_feet[leg], u) for leg in start_feet}
        return lerp_pose(body, seated, u), feet

    reach = 0.0
    for k in range(1, REACH_STEPS + 1):
        pose, feet = pose_at(k / REACH_STEPS)
        try:
            kinematics.set_points(feet, pose)
        except KinematicsError:
            break
        reach = k / REACH_STEPS
    if reach == 0.0:
        return 0.0
    period = config.gait.t_con_ms / 1e3
    steps = max(1, round(LOWER_S * reach / period))
    deadline = clock.now()
    for k in range(1, steps + 1):
        pose, feet = pose_at(reach * smooth(k / steps))
        await robot.bus.sync_write("GOAL_POSITION", kinematics.set_points(feet, pose))
        odometry.body = pose
        for leg, p in feet.items():
            odometry.set_foot(leg, p)
        deadline += period
        await clock.sleep_until(deadline)
    return body.z - odometry.body.z


__all__ = ["SafeStopReport", "Watchdog", "describe", "safe_stop", "walk_safely"]
