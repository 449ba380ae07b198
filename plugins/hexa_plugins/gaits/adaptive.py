"""The adaptive gait (the paper's method, Section 3): swing down until the foot strikes, then level.

Each swing is split into **up**, **forward** and **down** (the framework's phases,
:mod:`hexa.gaits.base`). The swing-down aims below the expected ground — at the lowest point the
leg can safely reach under its foothold — and is cut into t_des / t_con steps (eq. 1). Each step
is one SYNC WRITE of the swinging legs' set points and one READ of each swinging leg's read
joints (``reads``, default the femur); the run's contact detector judges every reading, and a
leg whose detector fires stops there: its set points are held at the struck position, pressed
``press_ticks`` further down on each read joint so the foot takes some load before the trunk
moves over it. A leg that reaches the bottom of its reach without striking (a hole) searches
once more over the foothold it lifted from (``search_again``), else stops there
(:class:`~hexa.events.NoGround`), so no leg waits forever. Once every leg of the group has
ended its swing, the leveler moves the trunk into the equilibrium pose over the footholds
*measured* from the read joints (forward kinematics), which carries the robot forward.

Parameters (``gait.params``):

- ``order``: ``tripod`` (default), ``pentapod``, the name of any installed gait plugin (its leg
  order is used), or a list of lists of leg names;
- ``reads``: joints read at every swing-down step (default ``[femur]``);
- ``press_ticks``: how far past the struck position the read joints are held (default 4);
- ``search_depth_m``: the swing-down takes t_des down to this far below the expected ground
  (default 0.02), and goes on at the same rate down to ``reach_depth_m`` (default 0.08) or the
  lowest point the leg reaches, whichever is higher;
- ``probe_m``: the swing-down's last steps go this much further, into the 1 cm of reach kept
  below that lowest point (default 0): a foot meeting the ground only at the bottom would
  reach it with its femur at the set point and nothing lagging; pressed a few mm further it
  lags and strikes;
- ``search_again``: a swing-down that reaches the bottom of its reach without a strike goes
  back up and over the foothold the leg lifted from and searches down onto it (default false;
  :meth:`AdaptiveGait.search_back`), so a foot over a hole deeper than it reaches, or held off
  the ground by a block's side, still ends on ground it struck;
- ``carry``: share of the step's nominal trunk travel made over the stance legs while the
  group swings forward (default 0; :mod:`.adaptive_carry`): the feet come down closer under
  their mounts, the front legs' shins more upright;
- ``relift_m``: the next swing of a leg whose swing-down reached the bottom of its reach lifts
  this much higher (default 0): what held it up was most often the side of a block higher
  than the lift;
- ``stall_cycles`` / ``stall_fraction``: a :class:`~hexa.events.Fault` ``stall`` and a safe
  stop when the trunk advanced less than ``stall_fraction`` of the nominal stride over
  ``stall_cycles`` gait cycles (defaults 4 and 0.25);
- ``settle_s`` / ``settle_ticks``: before a swing-down, wait up to ``settle_s`` (default 0.15)
  until the read joints are within ``settle_ticks`` (default 6) of their set points, so the
  swing-down starts from rest (a servo still travelling to the top would read as a strike);
- ``settle_rest_s``: the rest a servo needs at a set point (default 0.008); at a t_con at least
  this long the wait also ends on a read joint that will be within ``settle_ticks`` by the next
  tick (:meth:`AdaptiveGait.settle`), and a struck leg's unread joints are held at the step the
  strike's reading answered (:meth:`AdaptiveGait.read_under`);
- ``lift_s``: after the swing-up, wait up to this long (default 0) until the read joints are
  within ``settle_ticks`` of their set points before the swing-forward: a foot lifted next
  to a block's face clears it before it moves towards it (:meth:`AdaptiveGait.lifted`); a
  carried group starts its swing-forward, and the trunk its carry, once every leg is lifted;
- ``monitor_reads``: stance servos read per tick while no leg swings down, for the overload
  watch (default 3; 0 turns the watch off);
- ``detector``: options of the contact detector (:mod:`hexa_plugins.detectors`).

Before walking, :meth:`AdaptiveGait.check_feasible` checks that a step fits in t_con on the
configured bus (:mod:`hexa.gaits.feasibility`).
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any

from hexa.config.robot import RobotDescription
from hexa.errors import ConfigError, KinematicsError, PluginError
from hexa.events import FootStrike, NoGround, PhaseChange
from hexa.gaits import Gait, LegOrder, SwingDown, SwingDownStep, SwingOutcome
from hexa.gaits.contracts import SwingEnd
from hexa.gaits.feasibility import check_t_con
from hexa.gaits.motion import lerp, lerp_pose, move_feet, path_fractions
from hexa.gaits.phases import tripods
from hexa.kinematics import BodyPose, Vec3
from hexa.log import get_logger
from hexa.protocol.codec import BUILTIN, PROTOCOL1
from hexa_plugins.gaits.adaptive_carry import carried_poses, carry, stance_reachable
from hexa_plugins.gaits.adaptive_odometry import Transform, sag_correction
from hexa_plugins.gaits.adaptive_safety import OverloadWatch, StallWatch
from hexa_plugins.gaits.definitions import DEFINITIONS, SWAYS

if TYPE_CHECKING:
    from hexa.gaits import GaitContext

JOINTS = ("coxa", "femur", "tibia")
DEPTH_STEP_M = 0.005
SWING_PATH_CHECKS = (0.0, 1.0, 0.25, 0.5, 0.75)
"""Points of the swing-forward (fractions of the way) checked first to be within reach (then
every point its ticks command: :meth:`AdaptiveGait.swing_path`)."""
LIMIT_MARGIN_M = 0.01
"""The lowest safe point keeps this much of the leg's reach (and joint range) below it."""


log = get_logger(__name__)


class AdaptiveGait(Gait):
    """Swing-down until a foot strike, leveling over the measured footholds (module docstring)."""

    name = "adaptive"
    default_detector = "position-error"
    default_leveler = "support-plane"
    accepted_params = frozenset({
        "order", "reads", "press_ticks", "search_depth_m", "reach_depth_m", "stall_cycles",
        "stall_fraction", "monitor_reads", "detector", "settle_s", "settle_ticks", "dynamic",
        "body_sway", "probe_m", "search_again", "relift_m", "settle_rest_s", "carry", "lift_s",
    })

    def __init__(self, *, robot: RobotDescription, gait: Any, params: Any = None) -> None:
        super().__init__(robot=robot, gait=gait, params=params)
        p = self.params
        self.search_again = False
        for flag in ("dynamic", "body_sway", "search_again"):
            if flag in p:
                if not isinstance(p[flag], bool):
                    raise ConfigError("must be true or false", field=f"gait.params.{flag}")
                setattr(self, flag, p[flag])
        self.reads: tuple[str, ...] | None = (
            _joints(p["reads"]) if p.get("reads") is not None else None
        )
        self.press_ticks = _number(p, "press_ticks", 4.0, low=0.0, high=50.0)
        self.search_depth_m = _number(p, "search_depth_m", 0.02, low=0.0, high=0.2)
        self.reach_depth_m = max(
            self.search_depth_m, _number(p, "reach_depth_m", 0.08, low=0.0, high=0.3)
        )
        self.stall = StallWatch(
            int(_number(p, "stall_cycles", 4, low=1, high=1000)),
            _number(p, "stall_fraction", 0.25, low=0.0, high=1.0),
        )
        self.settle_s = _number(p, "settle_s", 0.15, low=0.0, high=5.0)
        self.settle_ticks = _number(p, "settle_ticks", 6.0, low=0.0, high=100.0)
        self.settle_rest_s = _number(p, "settle_rest_s", 0.008, low=0.0, high=1.0)
        self.monitor_reads = int(_number(p, "monitor_reads", 3, low=0, high=18))
        self.probe_m = _number(p, "probe_m", 0.0, low=0.0, high=LIMIT_MARGIN_M)
        self.relift_m = _number(p, "relift_m", 0.0, low=0.0, high=0.1)
        self.carry = _number(p, "carry", 0.0, low=0.0, high=1.0)
        self.lift_s = _number(p, "lift_s", 0.0, low=0.0, high=5.0)
        self._gate: tuple[asyncio.Event, asyncio.Event, set[str]] | None = None
        """The carried group's swing-forward gate: the first event set once every leg in the
        set is lifted, the second once the carry has taken its first step."""
        self._carried: dict[str, Transform | None] = {}
        self._carried_lift: dict[str, tuple[float, KinematicsError | None]] = {}
        """The lift of each leg of the group being carried over, planned against the carried
        trunk (:meth:`carried_pose`)."""
        """Legs of the group being carried over: the stance sag measured before the carry."""
        self._last: dict[str, SwingDownStep] = {}
        self._down: set[str] = set()
        self._relift: set[str] = set()
        """Legs whose last swing-down reached the bottom of its reach at its first search."""
        self._path: tuple[tuple[float, float], tuple[float, ...]] | None = None
        """:meth:`swing_path` for (swing_forward_s, t_con)."""
        self._sag: dict[str, Transform | None] = {}
        self._lowered: dict[str, KinematicsError] = {}
        """Legs whose last planned swing top was lowered, and the limit the nominal lift met."""
        self._shortened: dict[str, tuple[float, KinematicsError]] = {}
        """Legs whose last planned step was shortened: the share of the step kept, and the
        limit the planned foothold met (:meth:`reach_limited`)."""

    # -- the order ----------------------------------------------------------------------------

    def leg_order(self, robot: RobotDescription) -> LegOrder:
        return tripods(robot)

    def _configured_order(self) -> LegOrder | None:
        raw = self.params.get("order")
        if not isinstance(raw, str):
            return super()._configured_order()
        if raw in DEFINITIONS:
            definition = DEFINITIONS[raw](self.robot)
            self.dynamic = definition.dynamic
            self.body_sway = raw in SWAYS
            return definition.groups()
        if raw == self.name:
            raise ConfigError(
                "the adaptive gait cannot take its own order", field="gait.params.order"
            )
        return _plugin_order(raw, self.robot, self.gait)

    # -- walking ------------------------------------------------------------------------------

    def check_feasible(self, ctx: GaitContext) -> None:
        """Raise ConfigError (``gait.t_con_ms``) when a swing-down step or a monitored body
        shift does not fit in t_con on the configured bus."""
        config = ctx.config
        bus = config.bus
        if bus.status_return_level == 0:
            raise ConfigError(
                "the adaptive gait reads positions; status return level 0 answers no READ",
                field="bus.status_return_level",
            )
        baud = config.serial_baudrate if config.backend.kind == "serial" else bus.baudrate
        widest = max(len(group) for group in self.order)
        written = max(sum(len(ctx.joints.leg_ids(leg)) for leg in group) for group in self.order)
        reads = len(self.reads) if self.reads is not None else 1
        if ctx.detector is not None and self.reads is None:
            leg = self.order[0][0]
            reads = len(ctx.detector.reads(leg, ctx.joints.leg_ids(leg)))
        delay = bus.return_delay_us * 1e-6
        codec = BUILTIN.get(str(config.bus_protocol), PROTOCOL1)
        others = getattr(ctx.loop, "standing_reads", 0)  # the watchdog's READs in every tick
        check_t_con(
            ctx.t_con, n_written=written, n_reads=reads * widest, baudrate=baud,
            return_delay_s=delay, what=f"a swing-down step of {widest} leg(s)",
            codec=codec, group_read=config.group_read, other_reads=others,
        )
        if self.monitor_reads:
            check_t_con(
                ctx.t_con, n_written=len(ctx.joints.ids), n_reads=self.monitor_reads,
                baudrate=baud, return_delay_s=delay, codec=codec,
                what="a body shift with the overload watch (gait.params.monitor_reads)",
                other_reads=others,
            )

    async def run(self, ctx: GaitContext, until: Callable[[], bool]) -> None:
        """Walk group after group until ``until()``; raises SafeStop on a stall."""
        self.check_feasible(ctx)
        attach = getattr(ctx.detector, "attach", None)
        if callable(attach):
            attach(ctx)
        self.check_reach(ctx)
        self.stall.start(ctx, self)
        watch = OverloadWatch(ctx, self.monitor_reads, lambda: bool(self._down))
        task = asyncio.get_running_loop().create_task(
            watch.run(), name="adaptive:overload-watch"
        )
        self.overload_watch = watch
        try:
            await self.walk_cycles(ctx, until)
        finally:
            task.cancel()
            await asyncio.wait({task})

    def after_cycle(self, ctx: GaitContext) -> None:
        """A stalled walk (no progress over the last cycles) raises SafeStop."""
        self.stall.check(ctx, self)

    async def swing_group(self, ctx: GaitContext, group: Sequence[str]) -> list[SwingOutcome]:
        """The framework's group swing, the trunk carried on over the stance legs meanwhile
        when ``carry`` is set and the legs' reach allows it (:mod:`.adaptive_carry`)."""
        stance = [leg for leg in ctx.odometry.legs if leg not in group]
        target = self.carried_pose(ctx, group, stance) if self.carry else None
        if target is None:
            return await super().swing_group(ctx, group)
        since = ctx.now()

        def measure_sag() -> None:  # read during the swing-up, with the trunk still
            sag = sag_correction(ctx, stance, since)
            self._carried.update(dict.fromkeys(group, sag))

        gate, moving = asyncio.Event(), asyncio.Event()
        self._gate = (gate, moving, set(group))
        task = asyncio.get_running_loop().create_task(
            carry(ctx, stance, target, gate, moving, self.gait.swing_forward_s, measure_sag),
            name="adaptive:carry",
        )
        try:
            return await super().swing_group(ctx, group)
        finally:
            self._gate = None
            task.cancel()
            await asyncio.wait({task})
            for leg in group:
                self._carried.pop(leg, None)
                self._carried_lift.pop(leg, None)

    def carried_pose(
        self, ctx: GaitContext, group: Sequence[str], stance: Sequence[str]
    ) -> BodyPose | None:
        """Where ``carry`` takes the trunk during this step's swing-forward (the walking frame's
        travel over ``carry`` of a step, along the step's motion), or None when no share of it
        keeps every foot in reach (:mod:`.adaptive_carry`). The swinging legs' lifts are
        planned against the carried trunk (:meth:`swing_top`) and kept for their swings."""
        body = ctx.odometry.body
        frame = ctx.command.frame(body)
        ahead = self.advanced_pose(frame, self.carry / len(self.order), ctx.command.step_motion)
        for pose in carried_poses(body, (ahead.x - frame.x, ahead.y - frame.y)):
            if not stance_reachable(ctx, stance, body, pose, path_fractions(
                    self.gait.swing_forward_s, ctx.t_con)):
                continue
            lifts = {}
            try:
                for leg in group:
                    start = self.commanded_foot(ctx, leg)
                    foothold, _ = self.reachable_foothold(ctx, leg, start, stance)
                    top = self.swing_top(ctx, leg, start, foothold, pose)
                    lifts[leg] = (top, self._lowered.get(leg))
            except KinematicsError:
                continue
            self._carried_lift = lifts
            return pose
        return None

    # -- the swing ----------------------------------------------------------------------------

    async def swing(
        self, ctx: GaitContext, leg: str, stance_legs: Sequence[str] | None = None
    ) -> SwingOutcome:
        """Up, forward, down, as the framework's swing, with the top of the swing lowered
        until it is within reach over both the old and the new foothold (on rough ground the
        nominal lift can ask a folded leg for more than it has)."""
        owner = f"swing:{leg}"
        if stance_legs is None:
            stance_legs = [name for name in ctx.odometry.legs if name != leg]
        start = self.commanded_foot(ctx, leg)
        foothold, lift = self.reachable_foothold(ctx, leg, start, stance_legs)
        carried = leg in self._carried_lift
        if carried:  # the lift planned against the carried trunk instead
            lift, lowered = self._carried_lift.pop(leg)
            self._lowered.pop(leg, None)
            if lowered is not None:
                self._lowered[leg] = lowered
        self.reach_limited(ctx, leg, start, foothold, lift)
        gait = self.gait
        with ctx.joints.owned(owner, ctx.joints.leg_ids(leg)):
            ctx.publish(PhaseChange(time=ctx.now(), leg=leg, phase="swing_up"))
            await move_feet(ctx, owner, {leg: (start[0], start[1], lift)}, gait.swing_up_s)
            await self.lifted(ctx, leg)
            ctx.publish(PhaseChange(time=ctx.now(), leg=leg, phase="swing_forward"))
            since = ctx.now()
            top = (foothold[0], foothold[1], lift)
            ahead = self.settle_ahead(ctx)
            arriving = await move_feet(ctx, owner, {leg: top}, gait.swing_forward_s,
                                       checked=not carried,
                                       read=self.settle_reads(ctx, leg) if ahead else (),
                                       read_ticks=2)
            self._down.add(leg)
            try:
                await self.settle(ctx, leg, arriving)
                if leg in self._carried:  # the sag read before the trunk moved on
                    sag = self._sag[leg] = self._carried[leg]
                else:
                    sag = self._sag[leg] = sag_correction(ctx, stance_legs, since)
                ctx.publish(PhaseChange(time=ctx.now(), leg=leg, phase="swing_down"))
                outcome = await self.swing_down(ctx, leg, owner, top, foothold)
                if outcome.end == "bottom":
                    self._relift.add(leg)
                    if self.search_again:
                        again = await self.search_back(ctx, leg, owner, start, top, foothold,
                                                       sag)
                        outcome = outcome if again is None else again
                else:
                    self._relift.discard(leg)
            finally:
                self._down.discard(leg)
        if outcome.end == "bottom":
            ctx.progress.no_ground += 1
            ctx.publish(NoGround(time=ctx.now(), leg=leg))
        ctx.publish(PhaseChange(time=ctx.now(), leg=leg, phase="stance"))
        return outcome

    async def search_back(
        self, ctx: GaitContext, leg: str, owner: str, start: Vec3, top: Vec3,
        foothold: Vec3, sag: Transform | None,
    ) -> SwingOutcome | None:
        """The swing-down's second search, after its first reached the bottom of its reach
        without a strike (the foothold over a hole deeper than the leg reaches, or the foot
        held off the ground by a block's side): back up to ``top``, back over the foothold the
        leg lifted from (``start``: ground the foot stood on, under the same trunk pose) and
        down onto it, with the stance sag measured before the first search (``sag``). Still
        the same swing-down (no phase change): it ends on a strike, or at the bottom again; None
        when no second search is within reach (:meth:`search_point`)."""
        found = self.search_point(ctx, leg, start, top, foothold)
        if found is None:
            return None
        ground, back = found
        await move_feet(ctx, owner, {leg: top}, self.gait.swing_up_s)
        await move_feet(ctx, owner, {leg: back}, self.gait.swing_forward_s)
        await self.settle(ctx, leg)
        self._sag[leg] = sag
        return await self.swing_down(ctx, leg, owner, back, ground)

    def search_point(
        self, ctx: GaitContext, leg: str, start: Vec3, top: Vec3, foothold: Vec3
    ) -> tuple[Vec3, Vec3] | None:
        """Where the second search goes down, and the top it starts from: over ``start`` at
        the height of ``top``, lower in 5 mm steps where that is out of reach, or half-way
        back towards ``foothold`` (a trunk carried on since the leg lifted has left the old
        foothold further behind); None when none of them is within reach."""
        for u in (0.0, 0.5):
            x = start[0] + (top[0] - start[0]) * u
            y = start[1] + (top[1] - start[1]) * u
            ground = (x, y, start[2] + (foothold[2] - start[2]) * u)
            z = top[2]
            while z > ground[2] + DEPTH_STEP_M / 2:
                back = (x, y, z)
                try:
                    for v in self.swing_path(ctx):
                        self._ticks(ctx, leg, lerp(top, back, v))
                    self.lowest_reach(ctx, leg, ground)
                except KinematicsError:
                    z -= DEPTH_STEP_M
                    continue
                return ground, back
        return None

    async def lifted(self, ctx: GaitContext, leg: str) -> None:
        """After the swing-up: wait (:meth:`settle`, at most ``lift_s``) until the leg's read
        joints are at their set points, the foot at the top of its swing, before it moves
        forward — the servos lag their set points, and a foot moving on while still rising
        meets the face of a block it would clear. In a carried group the leg then waits for
        the group's other legs and for the carry's first step (the carry starts when the last
        is lifted)."""
        if self.lift_s > 0:
            await self.settle(ctx, leg, most_s=self.lift_s)
        gate = self._gate
        if gate is not None and leg in gate[2]:
            lifted, moving, waiting = gate
            waiting.discard(leg)
            if not waiting:
                lifted.set()
            await moving.wait()

    def settle_reads(self, ctx: GaitContext, leg: str) -> list[int]:
        """The servo ids :meth:`settle` waits on: the leg's read joints (default the femur)."""
        ids = ctx.joints.leg_ids(leg)
        names = ctx.kinematics.leg(leg).joints
        return [ids[names.index(j)] for j in self.reads or ("femur",) if j in names]

    def settle_ahead(self, ctx: GaitContext) -> bool:
        """Whether :meth:`settle` may end on a read joint's arrival *by the next tick*: when
        one tick gives it ``settle_rest_s`` of rest before the swing-down's first judged read
        (at t_con 48 ms, not at 4 ms)."""
        return ctx.t_con >= self.settle_rest_s

    async def settle(
        self, ctx: GaitContext, leg: str, arriving: Sequence[Mapping[int, int]] = (),
        most_s: float | None = None,
    ) -> int:
        """Wait, reading the leg's read joints, until each is within ``settle_ticks`` of its
        set point (at most ``settle_s``, or ``most_s``): a swing-down must start from rest at
        its θ_init, or the servo's remaining travel reads as a strike. The swing-down's first
        step is never judged, so its first judged read comes two ticks after the read that
        ended the wait. When one tick is rest enough (:meth:`settle_ahead`), the wait also ends
        on a joint that will be there by the next tick: its last two reads (``arriving``, the
        swing-forward's last two ticks; then the wait's own) close the rest of the gap within
        one more tick at the rate they close it — the swing-down's unjudged first step then
        goes out in the
        tick that would only have confirmed the arrival. Returns the ticks waited."""
        read = self.settle_reads(ctx, leg)
        ahead = self.settle_ahead(ctx)
        seen = list(arriving)[-2:]
        if seen and self._arrives(ctx, read, seen, ahead=ahead):
            return 0
        most = self.settle_s if most_s is None else most_s
        for n in range(max(0, ctx.steps(most)) if most > 0 else 0):
            tick = await ctx.tick(read=read)
            seen = [*seen[-1:], tick.positions]
            if self._arrives(ctx, read, seen, ahead=ahead):
                return n + 1
        return 0

    def _arrives(self, ctx: GaitContext, read: Sequence[int],
                 seen: Sequence[Mapping[int, int]], *, ahead: bool) -> bool:
        """Whether every joint of ``read`` is within ``settle_ticks`` of its set point by the
        last read of ``seen`` — or, with ``ahead``, will be by the next tick at the rate its
        last two reads closed the gap."""
        last = seen[-1]
        before = seen[-2] if ahead and len(seen) > 1 else {}
        for sid in read:
            if sid not in last:
                continue
            goal = ctx.joints.set_point(sid) or 0
            gap = abs(goal - last[sid])
            if gap <= self.settle_ticks:
                continue
            closing = abs(goal - before[sid]) - gap if sid in before else 0.0
            if closing <= 0 or gap - closing > self.settle_ticks:
                return False
        return True

    @staticmethod
    def commanded_foot(ctx: GaitContext, leg: str) -> Vec3:
        """Where the leg's commanded set points put its foot (odometry frame), which is within
        reach by construction; the odometry's foot is moved there. (A measured foothold can sit
        just outside the reach of the commanded trunk pose.)"""
        ticks = ctx.joints.leg_set_points(leg)
        if ticks is None:
            return ctx.odometry.foot(leg)
        return ctx.odometry.set_foot_from_ticks(leg, tuple(float(t) for t in ticks))

    def reachable_foothold(
        self, ctx: GaitContext, leg: str, start: Vec3, stance_legs: Sequence[str]
    ) -> tuple[Vec3, float]:
        """The planned foothold, or — when it is out of reach (rough ground, a trunk pose the
        terrain forced) — the point half, a quarter of the way, or at the leg's own start, on
        the support plane: a shorter step instead of a stop; with the top of the swing to it
        (:meth:`swing_top`). KinematicsError if none is."""
        planned = self.foothold(ctx, leg, stance_legs)
        plane = ctx.odometry.support_plane(stance_legs)
        self._shortened.pop(leg, None)
        limit: KinematicsError | None = None
        for u in (1.0, 0.5, 0.25, 0.0):
            x = start[0] + (planned[0] - start[0]) * u
            y = start[1] + (planned[1] - start[1]) * u
            p = (x, y, plane.z(x, y)) if u else start
            try:
                self._ticks(ctx, leg, p)
                top = self.swing_top(ctx, leg, start, p)
            except KinematicsError as exc:
                limit = limit or exc
                if u == 0.0:
                    raise _no_safe_swing(leg, exc) from None
                continue
            if limit is not None:
                self._shortened[leg] = (u, limit)
            return p, top
        raise AssertionError("unreachable: the last fallback returns or raises")

    def swing_top(
        self, ctx: GaitContext, leg: str, start: Vec3, foothold: Vec3,
        carried: BodyPose | None = None,
    ) -> float:
        """Height of the swing's top: ``swing_height_m`` above the higher of the two
        footholds (``relift_m`` more after a swing-down of the leg that reached the bottom of
        its reach: a foot held up by a block's side lifts higher over it), lowered in 5 mm
        steps until reachable over both and along the straight swing-forward between them (a
        long stride can take a lifted foot past a joint limit half-way) — relative to the
        trunk as it moves meanwhile when it is ``carried`` there (:mod:`.adaptive_carry`)."""
        base = max(start[2], foothold[2])
        lift = self.gait.swing_height_m + (self.relift_m if leg in self._relift else 0.0)
        body = ctx.odometry.body
        path = self.swing_path(ctx)
        self._lowered.pop(leg, None)
        limit: KinematicsError | None = None
        while True:
            z = base + lift
            try:
                for u in path:
                    x = start[0] + (foothold[0] - start[0]) * u
                    y = start[1] + (foothold[1] - start[1]) * u
                    if carried is None:
                        self._ticks(ctx, leg, (x, y, z))
                    else:
                        ctx.kinematics.set_points({leg: (x, y, z)},
                                                  lerp_pose(body, carried, u))
            except KinematicsError as exc:
                limit = limit or exc
                if lift <= DEPTH_STEP_M:
                    raise
                lift -= DEPTH_STEP_M
                continue
            if limit is not None:
                self._lowered[leg] = limit
            return z

    def swing_path(self, ctx: GaitContext) -> tuple[float, ...]:
        """The fractions of the way along the swing-forward where :meth:`swing_top` checks
        the lifted foot's reach: :data:`SWING_PATH_CHECKS`, then every point the motion's
        ticks command (:func:`~hexa.gaits.motion.path_fractions`) — a foot passing close by
        its mount folds the leg most between two of the first checks."""
        key = (self.gait.swing_forward_s, ctx.t_con)
        if self._path is None or self._path[0] != key:
            self._path = (key, (*SWING_PATH_CHECKS,
                                *path_fractions(self.gait.swing_forward_s, ctx.t_con)))
        return self._path[1]

    def reach_limited(
        self, ctx: GaitContext, leg: str, start: Vec3, foothold: Vec3, top: float
    ) -> None:
        """Log (``swing_reach_limited``, once a swing) and count (``progress.reach_limited``)
        a planned swing kept within the leg's reach: its step shortened, its top lowered; the
        leg and the joint whose limit the nominal plan met."""
        shortened = self._shortened.pop(leg, None)
        lowered = self._lowered.pop(leg, None)
        if shortened is None and lowered is None:
            return
        ctx.progress.reach_limited += 1
        limit = shortened[1] if shortened is not None else lowered
        assert limit is not None
        log.debug(
            "swing_reach_limited", leg=leg, joint=limit.joint or "reach",
            step_share=shortened[0] if shortened is not None else 1.0,
            lift_m=round(top - max(start[2], foothold[2]), 4), t=round(ctx.now(), 4),
        )

    # -- the swing-down -----------------------------------------------------------------------

    def swing_down_target(
        self, ctx: GaitContext, leg: str, foothold: Vec3
    ) -> tuple[Vec3, SwingEnd]:
        """The lowest safe point under ``foothold``, at most ``reach_depth_m`` below it, and
        ``probe_m`` further into the margin kept below it (:meth:`lowest_reach`): a foot
        meeting the ground only at the bottom of its reach is pressed onto it there, so its
        femur lags and it strikes."""
        x, y, z = self.lowest_reach(ctx, leg, foothold)
        if z < foothold[2]:
            z -= self.probe_m
        return (x, y, z), "bottom"

    def swing_down_steps(self, ctx: GaitContext, top: Vec3, foothold: Vec3, target: Vec3) -> int:
        """t_des / t_con steps down to ``search_depth_m`` below the expected ground, and on at
        the same rate to ``target`` (eq. 1's Δθ holds whatever the depth searched)."""
        n = ctx.steps(self.gait.t_des_s)
        nominal = top[2] - (foothold[2] - self.search_depth_m)
        span = top[2] - target[2]
        if nominal <= 0 or span <= nominal:
            return n
        return max(n, round(n * span / nominal))

    def lowest_reach(self, ctx: GaitContext, leg: str, foothold: Vec3) -> Vec3:
        """The deepest point within ``reach_depth_m`` under ``foothold`` that the leg reaches
        inside its joint limits with ``LIMIT_MARGIN_M`` to spare, or ``foothold`` itself;
        raises KinematicsError (naming the leg) when not even that is reachable."""
        self._ticks(ctx, leg, foothold)
        depth = self.reach_depth_m
        while depth > 0:
            p = (foothold[0], foothold[1], foothold[2] - depth)
            margin = (foothold[0], foothold[1], foothold[2] - depth - LIMIT_MARGIN_M)
            try:
                self._ticks(ctx, leg, p)
                self._ticks(ctx, leg, margin)  # not right at a limit: the leg must lift again
            except KinematicsError:
                depth -= DEPTH_STEP_M
                continue
            return p
        return foothold

    def swing_down_reads(self, ctx: GaitContext, swing: SwingDown) -> Sequence[int]:
        if self.reads is not None:
            return [swing.servo_ids[swing.joints.index(j)] for j in self.reads
                    if j in swing.joints]
        return super().swing_down_reads(ctx, swing)

    def on_swing_down_step(self, ctx: GaitContext, step: SwingDownStep) -> FootStrike | None:
        self._last[step.leg] = step
        return super().on_swing_down_step(ctx, step)

    async def swing_down(
        self, ctx: GaitContext, leg: str, owner: str, top: Vec3, foothold: Vec3
    ) -> SwingOutcome:
        """The framework's swing-down, then hold a struck leg pressed onto its foothold (placed
        in the odometry with the stance sag corrected, :mod:`.adaptive_odometry`); a leg that
        found no ground is left at the bottom (:meth:`swing` reports it, :class:`NoGround`)."""
        outcome = await super().swing_down(ctx, leg, owner, top, foothold)
        step = self._last.pop(leg, None)
        sag = self._sag.pop(leg, None)
        if outcome.end == "strike" and step is not None:
            hold = self.hold_set_points(step)
            ctx.joints.command_leg(owner, leg, hold)
            foot = outcome.foot
            if sag is not None:
                struck = sag(ctx.kinematics.leg(leg).foot_from_ticks(self._struck_ticks(step)))
                try:
                    ctx.kinematics.leg(leg).set_points(struck)
                except KinematicsError:
                    pass  # corrected out of reach: keep the foothold as read
                else:
                    foot = ctx.odometry.body.to_world(struck)
                    ctx.odometry.set_foot(leg, foot)
            return replace(outcome, set_points=hold, foot=foot)
        return outcome

    def read_under(self, step: SwingDownStep) -> tuple[int, ...]:
        """The set points a strike's reading shows the leg under. A tick reads right after
        its write, so the reading is the servos' answer to the step before: when a tick gives
        a servo ``settle_rest_s`` to come to rest there (t_con 48 ms), that step's set points
        — the leg's unread joints are held there, not one step deeper (at t_des 1 s, 4.5 mm
        of descent pressing the trunk back until the body shift); at a finer t_con the servos
        trail several steps and this step's set points stand."""
        if step.k > 1 and step.swing.t_con >= self.settle_rest_s:
            return step.swing.set_point(step.k - 1)
        return step.set_points

    def hold_set_points(self, step: SwingDownStep) -> tuple[int, ...]:
        """Set points holding a struck leg: each read joint at its read position plus
        ``press_ticks`` in the swing-down's direction, the others at the set points the read
        shows the leg under (:meth:`read_under`)."""
        out = []
        under = self.read_under(step)
        for index, sid in enumerate(step.swing.servo_ids):
            read = step.positions.get(sid)
            if read is None:
                out.append(under[index])
                continue
            delta = step.swing.fin[index] - step.swing.init[index]
            push = math.copysign(self.press_ticks, delta) if delta else 0.0
            out.append(round(read + push))
        return tuple(out)


def _no_safe_swing(leg: str, limit: KinematicsError) -> KinematicsError:
    """The one-line fault of a leg with no swing within its reach: not even lifting in place."""
    joint = limit.joint or "reach"
    detail = str(limit).removeprefix(f"leg {leg}: ")
    return KinematicsError(
        f"leg {leg}: no swing within reach ({joint}), not even a {DEPTH_STEP_M * 100:g} cm "
        f"lift in place: {detail}", leg=leg, joint=joint,
    )


def _joints(raw: Any) -> tuple[str, ...]:
    if isinstance(raw, str):
        raw = [raw]
    if not isinstance(raw, list | tuple) or not raw or any(j not in JOINTS for j in raw):
        raise ConfigError(
            f"must be a list of joints among {', '.join(JOINTS)}", field="gait.params.reads"
        )
    return tuple(dict.fromkeys(str(j) for j in raw))


def _number(
    params: Mapping[str, Any], key: str, default: float, *, low: float, high: float
) -> float:
    value = params.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float) or not low <= value <= high:
        raise ConfigError(f"must be a number in {low:g}..{high:g}", field=f"gait.params.{key}")
    return float(value)


def _plugin_order(name: str, robot: RobotDescription, gait: Any) -> LegOrder:
    """The leg order of the installed gait plugin ``name``."""
    from hexa.plugins import PluginManager

    try:
        other = PluginManager().create(
            "gait", name, robot=robot, gait=gait.model_copy(update={"name": name, "params": {}}),
            params={},
        )
    except PluginError as exc:
        raise ConfigError(
            f"{exc} (or tripod, pentapod, a list of lists of legs)", field="gait.params.order"
        ) from None
    order = getattr(other, "order", None)
    if not isinstance(order, list):
        raise ConfigError(f"gait {name!r} defines no leg order", field="gait.params.order")
    return [tuple(group) for group in order]
