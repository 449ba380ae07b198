"""The gait framework: :class:`Gait` schedules phase coroutines per leg, group after group.

A gait cycle walks the gait's *leg order*: a list of groups, each a tuple of legs that swing
together (tripod: ``(lf, rm, lr), (rf, lm, rr)``; pentapod: one leg a group). For each group:

1. one **swing** coroutine per leg of the group runs concurrently (a task group, so stopping
   mid-phase cancels them all): **up** by the swing height, **forward** to the new foothold,
   **down** towards the ground — the swing-down is cut into t_des / t_con steps (paper eq. 1)
   and each step is handed to :meth:`Gait.on_swing_down_step`, **the seam the adaptive gait
   overrides** (by default: the run's contact detector if it has one, else nothing);
2. once every leg of the group has ended its swing, the run's **leveler** moves the trunk over
   the new footholds with every leg in stance — the body shift that carries the robot forward.

Footholds: a leg swinging once a cycle of ``N`` groups lands where the nominal stance foot will
be when the trunk has advanced ``(1/2 + 1/(2N))`` of a cycle (``stride_m`` along
``direction_deg``, ``turn_deg_per_cycle`` of yaw); the shift then advances the trunk by about
``1/N`` of a cycle, leaving the feet spread evenly fore and aft of their nominal stance. Each
joint is commanded by one owner: ``swing:<leg>`` during a swing, the leveler during a shift.
"""

from __future__ import annotations

import abc
import asyncio
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any, ClassVar

from hexa.errors import ConfigError, HexaError, KinematicsError
from hexa.events import FootStrike, GaitCycle, PhaseChange
from hexa.gaits.command import IDENTITY, CycleMotion, compose, repose
from hexa.gaits.contracts import SwingDown, SwingDownStep, SwingEnd, SwingOutcome, Ticks
from hexa.gaits.heading import HeadingHold
from hexa.gaits.motion import linear, motion_ticks, move_feet
from hexa.gaits.sway import sway
from hexa.kinematics import BodyPose, Vec3

if TYPE_CHECKING:
    from hexa.config.models import GaitConfig
    from hexa.config.robot import RobotDescription
    from hexa.gaits.context import GaitContext
    from hexa.kinematics import BodyKinematics

LegOrder = list[tuple[str, ...]]
REACH_SAMPLES = 9
"""Footholds tried along a foot's path by :meth:`Gait.reach_error` for a velocity command."""


def _first_error(group: BaseExceptionGroup[BaseException]) -> BaseException:
    """The first leaf of ``group``, preferring a HexaError (its one-line message names the leg
    or servo)."""
    leaves: list[BaseException] = []

    def walk(g: BaseExceptionGroup[BaseException]) -> None:
        for exc in g.exceptions:
            walk(exc) if isinstance(exc, BaseExceptionGroup) else leaves.append(exc)

    walk(group)
    return next((e for e in leaves if isinstance(e, HexaError)), leaves[0])


class Gait(abc.ABC):
    """Base of every gait plugin: subclasses give :meth:`leg_order`; the rest is overridable.

    Built as the ``hexa_add_gaits`` hook documents: ``Gait(robot=..., gait=..., params=...)``
    with the robot description, the config's ``gait`` section (t_con, t_des, stride, swing
    height, direction, turn) and its ``params``. ``params["order"]`` (a list of lists of leg
    names) replaces the gait's own order. Raises :class:`ConfigError` for an unknown
    parameter or an order that does not swing every leg exactly once.
    """

    name: ClassVar[str] = ""
    default_detector: ClassVar[str | None] = None
    """Contact detector used unless ``plugins.contact_detector`` names one (None: open loop)."""
    default_leveler: ClassVar[str] = "equilibrium"
    """Leveler used unless ``plugins.leveler`` names one."""
    accepted_params: ClassVar[frozenset[str]] = frozenset({"order"})
    """Keys allowed in ``gait.params`` (subclasses add theirs)."""
    dynamic: bool = False
    """True for a gait balanced by motion, not statically (a trot): the static stability check
    (:mod:`hexa.gaits.stability`) leaves it alone."""
    body_sway: bool = False
    """Before a group swings, shift the trunk (every foot down) until the centre of mass is
    inside the support polygon of the legs staying down (:func:`hexa.gaits.sway.sway`)."""

    def __init__(
        self,
        *,
        robot: RobotDescription,
        gait: GaitConfig,
        params: Mapping[str, Any] | None = None,
    ) -> None:
        self.robot = robot
        self.gait = gait
        self.params: Mapping[str, Any] = gait.params if params is None else params
        for key in self.params:
            if key not in self.accepted_params:
                allowed = ", ".join(sorted(self.accepted_params)) or "none"
                raise ConfigError(
                    f"unknown parameter of gait {gait.name!r} (allowed: {allowed})",
                    field=f"gait.params.{key}",
                )
        self.order: LegOrder = self._configured_order() or self.leg_order(robot)
        self._check_order(robot)
        self.heading_hold = HeadingHold(gait.heading_hold)
        """Corrects each step's turn and direction with the IMU (:mod:`hexa.gaits.heading`)."""

    # -- the order ----------------------------------------------------------------------------

    @abc.abstractmethod
    def leg_order(self, robot: RobotDescription) -> LegOrder:
        """The groups of legs that swing together, in the order they swing, for ``robot``."""

    def _configured_order(self) -> LegOrder | None:
        raw = self.params.get("order")
        if raw is None:
            return None
        if not isinstance(raw, list) or not all(isinstance(g, list | tuple) for g in raw):
            raise ConfigError("must be a list of lists of leg names", field="gait.params.order")
        return [tuple(str(leg) for leg in group) for group in raw]

    def _check_order(self, robot: RobotDescription) -> None:
        legs = [leg.name for leg in robot.legs]
        flat = [leg for group in self.order for leg in group]
        field = "gait.params.order"
        for leg in flat:
            if leg not in legs:
                raise ConfigError(f"unknown leg {leg!r} (legs: {', '.join(legs)})", field=field)
        if sorted(flat) != sorted(legs) or any(not g for g in self.order):
            raise ConfigError(
                f"every leg must swing exactly once a cycle, got {self.order}", field=field
            )

    @property
    def yaw_step(self) -> float:
        """Trunk yaw added by each body shift at the config's turn [rad]."""
        return math.radians(self.gait.turn_deg_per_cycle) / len(self.order)

    # -- the command --------------------------------------------------------------------------

    def step_duration_s(self, t_con_s: float, leveling_s: float) -> float:
        """Nominal duration of one step (swing up, forward, down, body shift) [s], in whole
        control ticks: what a velocity command is turned into a stride with."""
        gait = self.gait
        moves = (gait.swing_up_s, gait.swing_forward_s, leveling_s)  # smooth motions
        ticks = sum(motion_ticks(d, t_con_s) for d in moves)
        return (ticks + motion_ticks(gait.t_des_s, t_con_s, linear)) * t_con_s

    def cycle_duration_s(self, t_con_s: float, leveling_s: float) -> float:
        """Nominal duration of a gait cycle (every group of the order steps once) [s]."""
        return len(self.order) * self.step_duration_s(t_con_s, leveling_s)

    def step_motion(self, ctx: GaitContext) -> CycleMotion:
        """The motion the step about to start plans its footholds and turn with: the latest
        applied command (:meth:`Commands.begin_step`). A seam: a heading hold corrects the
        turn here."""
        return self.held_motion(ctx, ctx.command.begin_step())

    def held_motion(self, ctx: GaitContext, motion: CycleMotion) -> CycleMotion:
        """``motion`` with the heading hold's correction of this step: the commanded turn
        less the IMU's heading error, the direction steered back to the commanded track
        (:mod:`hexa.gaits.heading`)."""
        n = len(self.order)
        fix = self.heading_hold.correct(
            ctx, turn_rad=motion.yaw_step(n), direction_rad=math.radians(motion.direction_deg),
            step_m=motion.stride_m / n, cycle_steps=n,
        )
        if fix.turn_rad == 0.0 and fix.side_rad == 0.0:
            return motion
        commanded = motion != CycleMotion.from_config(self.gait)
        for share in (1.0, 0.5):
            held = replace(
                motion, direction_deg=motion.direction_deg + math.degrees(fix.side_rad) * share,
                turn_deg=motion.turn_deg + math.degrees(fix.turn_rad) * n * share,
            )
            # a velocity command was limited to the reach when it was set: so is its correction
            if not commanded or self.reach_error(
                ctx.kinematics, ctx.odometry.stance_trunk, ctx.body_height, held,
                ctx.command.applied_offset,
            ) is None:
                return held
        return motion

    # -- walking ------------------------------------------------------------------------------

    async def run(self, ctx: GaitContext, until: Callable[[], bool]) -> None:
        """Walk group after group until ``until()`` is true before a group starts."""
        self.check_reach(ctx)
        await self.walk_cycles(ctx, until)

    async def walk_cycles(self, ctx: GaitContext, until: Callable[[], bool]) -> None:
        """The walking loop of :meth:`run`: every group of the order in turn, then
        :meth:`after_cycle`, until ``until()`` is true before a group starts."""
        self.heading_hold.begin(ctx)
        while True:
            for group in self.order:
                if until():
                    return
                while ctx.command.halted:  # zero_velocity "stop": hold, all feet down
                    if ctx.command.body_offset != ctx.command.applied_offset:
                        await repose(ctx, self.gait.leveling_s)
                    await ctx.tick()
                    if until():
                        return
                await self.step(ctx, group)
            ctx.progress.cycles += 1
            ctx.publish(GaitCycle(time=ctx.now(), cycle=ctx.progress.cycles))
            self.after_cycle(ctx)

    def after_cycle(self, ctx: GaitContext) -> None:
        """Called after each complete gait cycle (a seam for progress checks; no-op here)."""
        return None

    async def step(self, ctx: GaitContext, group: Sequence[str]) -> list[SwingOutcome]:
        """Swing ``group``, then level the trunk over the new footholds (with
        :attr:`body_sway`, first shift the trunk over the legs staying down)."""
        motion = self.step_motion(ctx)
        ctx.command.step_motion = motion
        if self.body_sway:
            await sway(ctx, group)
        outcomes = await self.swing_group(ctx, group)
        await ctx.leveler.level(ctx, outcomes, yaw_step=motion.yaw_step(len(self.order)))
        ctx.command.mark_posed()
        ctx.progress.steps += 1
        return outcomes

    async def swing_group(self, ctx: GaitContext, group: Sequence[str]) -> list[SwingOutcome]:
        """One swing coroutine per leg, concurrently; returns when every one has ended."""
        stance = [leg for leg in ctx.odometry.legs if leg not in group]
        try:
            async with asyncio.TaskGroup() as tg:
                tasks = [
                    tg.create_task(self.swing(ctx, leg, stance), name=f"swing:{leg}")
                    for leg in group
                ]
        except ExceptionGroup as errors:  # one leg's error surfaces as itself
            raise _first_error(errors) from None
        return [t.result() for t in tasks]

    async def swing(
        self, ctx: GaitContext, leg: str, stance_legs: Sequence[str]
    ) -> SwingOutcome:
        """Up, forward, down (the seam), then stance; holds the leg's joints throughout.
        ``stance_legs`` (the legs not swinging) carry the support plane footholds lie on."""
        owner = f"swing:{leg}"
        foothold = self.foothold(ctx, leg, stance_legs)
        start = ctx.odometry.foot(leg)
        top_z = max(start[2], foothold[2]) + self.gait.swing_height_m
        gait = self.gait
        with ctx.joints.owned(owner, ctx.joints.leg_ids(leg)):
            ctx.publish(PhaseChange(time=ctx.now(), leg=leg, phase="swing_up"))
            await move_feet(ctx, owner, {leg: (start[0], start[1], top_z)}, gait.swing_up_s)
            ctx.publish(PhaseChange(time=ctx.now(), leg=leg, phase="swing_forward"))
            top = (foothold[0], foothold[1], top_z)
            await move_feet(ctx, owner, {leg: top}, gait.swing_forward_s)
            ctx.publish(PhaseChange(time=ctx.now(), leg=leg, phase="swing_down"))
            outcome = await self.swing_down(ctx, leg, owner, top, foothold)
        ctx.publish(PhaseChange(time=ctx.now(), leg=leg, phase="stance"))
        return outcome

    # -- the swing-down seam ------------------------------------------------------------------

    async def swing_down(
        self, ctx: GaitContext, leg: str, owner: str, top: Vec3, foothold: Vec3
    ) -> SwingOutcome:
        """Swing ``leg`` down from ``top`` in t_des / t_con joint-space steps (eq. 1).

        The target is :meth:`swing_down_target`; at each step the set points are written, the
        joints of :meth:`swing_down_reads` read, and :meth:`on_swing_down_step` asked whether
        the foot struck.
        """
        target, end = self.swing_down_target(ctx, leg, foothold)
        ids = ctx.joints.leg_ids(leg)
        swing = SwingDown(
            leg, ids, self._ticks(ctx, leg, top), self._ticks(ctx, leg, target),
            self.swing_down_steps(ctx, top, foothold, target), ctx.t_con, ctx.now(),
            ctx.kinematics.leg(leg).joints,
        )
        if ctx.detector is not None:
            ctx.detector.begin(swing)
        reads = tuple(self.swing_down_reads(ctx, swing))
        set_points = swing.set_point(0)
        joints, odometry = ctx.joints, ctx.odometry
        # the default seam asks the detector: without one no step can strike (nor be seen)
        default_seam = (type(self).on_swing_down_step is Gait.on_swing_down_step
                        and "on_swing_down_step" not in vars(self))
        for k in range(1, swing.n_steps + 1):
            set_points = swing.set_point(k)
            joints.command_leg(owner, leg, set_points)
            tick = await ctx.tick(reads)
            odometry.set_foot_from_ticks(leg, set_points)
            if default_seam and ctx.detector is None:
                continue
            step = SwingDownStep.of_tick(swing, k, set_points, tick, reads)
            strike = self.on_swing_down_step(ctx, step)
            if strike is not None:
                ctx.progress.foot_strikes += 1
                ctx.publish(strike)
                foot = ctx.odometry.set_foot_from_ticks(leg, self._struck_ticks(step))
                return SwingOutcome(leg, "strike", foot, k, strike, set_points)
        if end == "nominal":
            ctx.odometry.set_foot(leg, target)
        return SwingOutcome(leg, end, ctx.odometry.foot(leg), swing.n_steps, None, set_points)

    def swing_down_target(
        self, ctx: GaitContext, leg: str, foothold: Vec3
    ) -> tuple[Vec3, SwingEnd]:
        """Where the swing-down aims, and how reaching it is reported: the open-loop gaits aim
        at the nominal foothold ("nominal"); an adaptive gait aims lower ("bottom")."""
        return foothold, "nominal"

    def swing_down_steps(self, ctx: GaitContext, top: Vec3, foothold: Vec3, target: Vec3) -> int:
        """How many t_con steps the swing-down from ``top`` to ``target`` takes: t_des / t_con
        (eq. 1). An adaptive gait aiming below ``foothold`` may stretch it to keep the speed."""
        return ctx.steps(self.gait.t_des_s)

    def swing_down_reads(self, ctx: GaitContext, swing: SwingDown) -> Sequence[int]:
        """Servo ids read at every swing-down step: the detector's choice, none without one."""
        if ctx.detector is None:
            return ()
        return ctx.detector.reads(swing.leg, swing.servo_ids)

    def on_swing_down_step(self, ctx: GaitContext, step: SwingDownStep) -> FootStrike | None:
        """Called after every swing-down step's tick: a strike ends the leg's swing here."""
        if ctx.detector is None:
            return None
        return ctx.detector.step(step)

    @staticmethod
    def _struck_ticks(step: SwingDownStep) -> Ticks:
        """Joint positions at the strike: read where read, else the set points."""
        return tuple(
            float(step.positions.get(sid, sp))
            for sid, sp in zip(step.swing.servo_ids, step.set_points, strict=True)
        )

    @staticmethod
    def _ticks(ctx: GaitContext, leg: str, p: Vec3) -> Ticks:
        kin = ctx.kinematics.leg(leg)
        local = ctx.odometry.body.to_trunk(p)
        kin.set_points(local)  # limits checked, KinematicsError naming the leg
        return tuple(kin.to_ticks(kin.ik(local)))

    # -- footholds ----------------------------------------------------------------------------

    def lead(self) -> float:
        """Fraction of a gait cycle ahead of the trunk at which a swinging leg lands."""
        n = len(self.order)
        return 0.5 + 0.5 / n

    def advanced_pose(
        self, pose: BodyPose, cycles: float, motion: CycleMotion | None = None
    ) -> BodyPose:
        """``pose`` moved ``cycles`` gait cycles along ``motion`` (default: the config's
        stride, direction and turn), level."""
        return (motion or CycleMotion.from_config(self.gait)).advanced(pose, cycles)

    def foothold(self, ctx: GaitContext, leg: str, stance_legs: Sequence[str]) -> Vec3:
        """Where ``leg`` lands: its nominal stance foot under the walking frame (the trunk
        without its body offset) advanced by :meth:`lead` along the step's motion, on the
        support plane of ``stance_legs``."""
        frame = ctx.command.frame(ctx.odometry.body)
        pose = self.advanced_pose(frame, self.lead(), ctx.command.step_motion)
        x, y, _ = pose.to_world(ctx.odometry.stance_trunk[leg])
        plane = ctx.odometry.support_plane(stance_legs)
        return (x, y, plane.z(x, y))

    def check_reach(self, ctx: GaitContext) -> None:
        """Raise :class:`ConfigError` (field ``gait.stride_m``) when the stride, turn or swing
        height would take a foot out of reach at the configured body height."""
        error = self.reach_error(ctx.kinematics, ctx.odometry.stance_trunk, ctx.body_height,
                                 CycleMotion.from_config(self.gait))
        if error is not None:
            raise ConfigError(
                f"stride {self.gait.stride_m} m, turn {self.gait.turn_deg_per_cycle} deg/cycle, "
                f"swing height {self.gait.swing_height_m} m at body height {ctx.body_height} m: "
                f"{error}",
                field="gait.stride_m",
            )

    def reach_error(
        self,
        kinematics: BodyKinematics,
        stance_trunk: Mapping[str, Vec3],
        body_height: float,
        motion: CycleMotion,
        offset: BodyPose = IDENTITY,
    ) -> str | None:
        """Why walking with ``motion`` (and the trunk held at body-pose ``offset``) would take
        a foot out of reach, or None: the footholds of a steady walk from the rearmost to the
        foremost (for a command other than the config's, also :data:`REACH_SAMPLES` points
        between: the path a foot takes), on the ground and lifted by the swing height, tried at
        ``body_height`` on flat ground."""
        n = len(self.order)
        body = compose(BodyPose(z=body_height), offset)
        lift = self.gait.swing_height_m
        back, front = -(0.5 - 0.5 / n), self.lead()
        samples = REACH_SAMPLES if motion != CycleMotion.from_config(self.gait) else 2
        for i in range(samples):
            cycles = back + (front - back) * i / (samples - 1)
            pose = self.advanced_pose(BodyPose(), cycles, motion)
            for leg, nominal in stance_trunk.items():
                x, y, _ = pose.to_world(nominal)
                for z in (0.0, lift):
                    try:
                        kinematics.set_points({leg: (x, y, z)}, body)
                    except KinematicsError as exc:
                        return str(exc)
        return None
