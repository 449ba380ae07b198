"""The run summary: what ``hexa run --json`` prints last, and what a benchmark compares.

Everything but ``wall_time_s`` is a function of the configuration alone on the twin (virtual
time, seeded faults), so two runs of one config give equal summaries apart from wall time.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

from hexa import clock
from hexa.runtime.period import period_held

if TYPE_CHECKING:
    from hexa.runtime.robot import Robot


@dataclass(frozen=True, slots=True)
class WalkMark:
    """Where and when a walk started (see :func:`mark`)."""

    time: float
    x: float
    y: float
    yaw: float
    heading: float
    cycles: int
    steps: int
    strikes: int
    overruns: int
    odometry_yaw: float
    """The odometry's yaw, never wrapped: it unwraps the true yaw's change."""
    ticks: int = 0
    """Control ticks so far."""
    reach_limited: int = 0
    """Swings the gait kept within the legs' reach so far (``GaitProgress.reach_limited``)."""


def mark(robot: Robot) -> WalkMark:
    """The trunk's pose, walking direction and the gait's counters now."""
    pose = robot.backend.trunk_pose() or robot.odometry.body
    p = robot.progress
    return WalkMark(clock.now(), pose.x, pose.y, pose.yaw, robot.heading(), p.cycles, p.steps,
                    p.foot_strikes, robot.loop.overruns, robot.odometry.body.yaw,
                    robot.loop.ticks, p.reach_limited)


@dataclass(frozen=True, slots=True)
class RunSummary:
    """One run, in numbers (keys of :meth:`as_dict` are the JSON keys)."""

    gait: str
    backend: str
    reason: str
    """``done``, ``interrupted``, ``fault`` or ``fell``."""
    sim_time_s: float
    """Loop-clock time from start to end of the run (virtual on the twin) [s]."""
    wall_time_s: float
    walk_time_s: float
    distance_m: float
    """Trunk displacement along the walking direction while walking [m]."""
    speed_cm_s: float
    lateral_m: float
    """Trunk displacement across the walking direction (left positive) [m]."""
    yaw_deg: float
    """Trunk yaw change while walking, turns counted (720 = two turns left) [deg]."""
    gait_cycles: int
    steps: int
    foot_strikes: int
    fell: bool
    t_con_ms: float | None
    """Median achieved control period [ms]."""
    overruns: int
    """Control ticks that overran t_con while walking."""
    ticks: int
    """Control ticks while walking (``overruns`` is a share of these)."""
    t_con_held: bool | None
    """The median period within 2 % of t_con and at most 1 % of the ticks overrun
    (:func:`hexa.runtime.period.period_held`); ``None`` before two ticks."""
    bus: dict[str, int] = field(default_factory=dict)
    message: str = ""
    contact: dict[str, Any] | None = None
    """On the twin: the strikes against the twin's truth (``strikes``, ``true``, ``false``,
    ``missed``, ``delay_ms_median``, ``delay_ms_p95``, ``swing_downs``;
    :class:`~hexa.runtime.contact_truth.ContactSummary`). Absent on hardware."""
    reach_limited: int = 0
    """Swings planned shorter or lower than nominal to stay within the legs' reach (the
    adaptive gait; ``GaitProgress.reach_limited``)."""

    def as_dict(self) -> dict[str, Any]:
        out = asdict(self)
        if out["contact"] is None:  # hardware: no truth to report, not a zero
            del out["contact"]
        return out


def summarize(
    robot: Robot, start: WalkMark, end: WalkMark, *, reason: str, message: str = "",
    started_at: float = 0.0, wall_start: float = 0.0, fell: bool | None = None,
) -> RunSummary:
    """The summary of a walk from ``start`` to ``end`` of a run begun at loop time
    ``started_at`` and wall time ``wall_start``; ``fell`` as judged when the walk ended (by
    default: now)."""
    dx, dy = end.x - start.x, end.y - start.y
    c, s = math.cos(start.heading), math.sin(start.heading)
    along = dx * c + dy * s
    across = -dx * s + dy * c
    walk_time = end.time - start.time
    turned = end.odometry_yaw - start.odometry_yaw
    yaw = turned + math.remainder(end.yaw - start.yaw - turned, math.tau)
    stats = robot.bus.stats
    period = robot.loop.median_period_s()
    fell = robot.backend.fell() if fell is None else fell
    return RunSummary(
        gait=robot.gait.name or robot.config.gait.name,
        backend=robot.backend.kind,
        reason="fell" if fell and reason == "done" else reason,
        sim_time_s=round(clock.now() - started_at, 6),
        wall_time_s=round(clock.wall() - wall_start, 3),
        walk_time_s=round(walk_time, 6),
        distance_m=round(along, 6),
        speed_cm_s=round(100 * along / walk_time, 4) if walk_time > 0 else 0.0,
        lateral_m=round(across, 6),
        yaw_deg=round(math.degrees(yaw), 4),
        gait_cycles=end.cycles - start.cycles,
        steps=end.steps - start.steps,
        foot_strikes=end.strikes - start.strikes,
        fell=fell,
        t_con_ms=None if period is None else round(period * 1e3, 6),
        overruns=end.overruns - start.overruns,
        ticks=end.ticks - start.ticks,
        t_con_held=period_held(robot.loop.period_s, period, end.ticks - start.ticks,
                               end.overruns - start.overruns),
        bus={"transactions": stats.transactions, "timeouts": stats.timeouts,
             "corrupt": stats.corrupt, "retries": stats.retries, "failures": stats.failures},
        message=message,
        contact=None if robot.contact_truth is None else robot.contact_truth.summary().as_dict(),
        reach_limited=end.reach_limited - start.reach_limited,
    )
