"""What a gait, a contact detector and a leveler get to work with: :class:`GaitContext`.

The context bundles the robot's description and kinematics, the joint table (the only way to
command a servo), the control loop (the only way to wait for a tick or have a joint read), the
odometry, the event bus, the run configuration, and the detector and leveler chosen for the run.
It has no bus: phase coroutines never talk to servos directly. What a gait's safety needs of
the servos is a call here: :meth:`GaitContext.servo_error` (the error bits of a joint's latest
status packet) and :meth:`GaitContext.set_torque_limit` (run inside the control loop's next
tick).
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from hexa import clock
from hexa.events import Event
from hexa.gaits.command import Commands, CycleMotion
from hexa.protocol.control_table import AX12A

if TYPE_CHECKING:
    from hexa.config.models import HexaConfig
    from hexa.config.robot import RobotDescription
    from hexa.events import EventBus
    from hexa.gaits.contracts import ContactDetector, Leveler
    from hexa.imu import Imu
    from hexa.kinematics import BodyKinematics
    from hexa.runtime.control_loop import ControlLoop, Tick
    from hexa.runtime.joints import JointTable
    from hexa.runtime.odometry import Odometry


TORQUE_LIMIT = AX12A.TORQUE_LIMIT


@dataclass(slots=True)
class GaitProgress:
    """Counters a gait keeps while it walks (read by the run's stop condition and summary)."""

    steps: int = 0
    """Swing groups completed (each followed by a body shift)."""
    cycles: int = 0
    """Complete gait cycles: every group of the leg order swung once."""
    foot_strikes: int = 0
    no_ground: int = 0
    reach_limited: int = 0
    """Swings planned shorter or lower than nominal to stay within the legs' reach (joint
    tick ranges and link lengths)."""


@dataclass(slots=True)
class GaitContext:
    """Everything a running gait may use (see the module docstring)."""

    config: HexaConfig
    kinematics: BodyKinematics
    joints: JointTable
    loop: ControlLoop
    odometry: Odometry
    events: EventBus
    leveler: Leveler
    detector: ContactDetector | None = None
    progress: GaitProgress = field(default_factory=GaitProgress)
    command: Commands = field(default_factory=lambda: Commands(CycleMotion(), 1.0))
    """The velocity command and body-pose offset to walk with (``Robot.set_velocity``,
    ``Robot.set_body_pose``): plan footholds from ``command.step_motion`` and
    ``command.frame(...)``, build body moves' targets with ``command.posed(...)``."""
    imu: Imu | None = None
    """The trunk IMU (role ``imu``: the twin's, or a configured sensor; None without one):
    ``imu.yaw()``, ``imu.tilt()``, ``imu.latest()`` (orientation, gyro, acceleration) for a
    leveler or a heading hold."""
    observe: Callable[[Event], Event] | None = None
    """Sees every event as it is published and returns the one to publish: on the twin the
    contact truth (:class:`~hexa.runtime.contact_truth.ContactJudge`) attaches what the twin
    knew to each foot strike; ``None`` on hardware."""

    @property
    def robot(self) -> RobotDescription:
        return self.kinematics.robot

    @property
    def t_con(self) -> float:
        """The control period [s]."""
        return self.loop.period_s

    @property
    def body_height(self) -> float:
        """Trunk height to keep above the support plane [m]."""
        return self.config.body_height_m

    def steps(self, duration_s: float) -> int:
        """How many control ticks ``duration_s`` lasts (at least one)."""
        return max(1, round(duration_s / self.t_con))

    def tick(self, read: tuple[int, ...] | list[int] = ()) -> Awaitable[Tick]:
        """Wait for the next control tick (reading ``read``): ``await ctx.tick()``.

        The control loop's :meth:`~hexa.runtime.control_loop.ControlLoop.tick_future`: the
        awaited future itself, no coroutine around it (one frame less to resume at every
        tick); cancelling the awaiting task disturbs no other waiter."""
        return self.loop.tick_future(read)

    def publish(self, event: Event) -> None:
        """Publish ``event`` unless the event bus has closed (a run being torn down)."""
        if not self.events.closed:
            if self.observe is not None:
                event = self.observe(event)
            self.events.publish(event)

    def now(self) -> float:
        return clock.now()

    def servo_error(self, servo_id: int) -> int:
        """The error byte of ``servo_id``'s latest status packet (0 before any): after a
        tick that read the joint, e.g. its Overload bit."""
        return self.loop.servo_error(servo_id)

    async def set_torque_limit(self, target: int | str, fraction: float = 1.0) -> None:
        """Set the Torque Limit of servo ``target`` (an id) or of every joint of leg
        ``target`` (a name) to ``fraction`` of full torque, inside the control loop's next
        tick; returns once written. ``1.0`` restores a servo whose Overload alarm zeroed it.
        Raises ``ValueError`` for a fraction outside 0..1 or an unknown leg or servo."""
        if not 0.0 <= fraction <= 1.0:
            raise ValueError(f"torque limit fraction {fraction} outside 0..1")
        if isinstance(target, str):
            ids = [servo.id for servo in self.robot.leg(target).servos]
        elif target in self.joints.ids:
            ids = [target]
        else:
            raise ValueError(f"servo {target} is not a joint of this robot")
        value = round(fraction * TORQUE_LIMIT.maximum)
        if len(ids) == 1:
            await self.loop.on_bus(lambda bus: bus.write(ids[0], TORQUE_LIMIT, value))
        else:
            await self.loop.on_bus(
                lambda bus: bus.sync_write(TORQUE_LIMIT, dict.fromkeys(ids, value))
            )
