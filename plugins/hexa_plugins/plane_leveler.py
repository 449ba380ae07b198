"""Leveling coordinator ``support-plane``: the equilibrium pose over *measured* footholds,
with the trunk's attitude taken from them.

:class:`~hexa_plugins.levelers.EquilibriumLeveler` puts the trunk level in the odometry frame.
With open-loop footholds that frame stays true; with footholds measured by forward kinematics
(the adaptive gait) it does not: a foothold is measured relative to the trunk as it really is,
so any real tilt of the trunk (the AX-12As' compliance sag, a slip) enters the footholds, the
support plane tilts the other way, and leveling "level" over it tilts the trunk further, step
after step — with position feedback only there is no gravity reference to stop the drift.

This leveler removes the feedback: the trunk is put *parallel to the support plane* fit through
every foothold (on ground level on average, like the paper's mock-up, that is level), centred
over the feet's centroid (weight spread evenly), at the body height above the plane, turned by
the gait's yaw step. ``params``: ``duration_s`` (default ``gait.leveling_s``), ``follow``
(0..1, how much of the plane's tilt to follow, default 1; 0 levels like the equilibrium
leveler), ``max_tilt_deg`` (the largest trunk tilt it commands, default 15). An unreachable
target is approached halfway, then a quarter of the way, before giving up with the
:class:`~hexa.errors.KinematicsError` naming the leg.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from hexa.config.robot import RobotDescription
from hexa.errors import ConfigError, KinematicsError
from hexa.events import LevelingDone
from hexa.gaits import GaitContext, SwingOutcome, lerp_pose, move_body
from hexa.hookspecs import Factory, hookimpl
from hexa.kinematics import BodyPose
from hexa.runtime.odometry import centroid, fit_plane, yaw_rotate

OWNER = "leveler"
FALLBACKS = (0.5, 0.25)


class SupportPlaneLeveler:
    """Trunk parallel to the footholds' plane, centred over them (module docstring)."""

    name = "support-plane"
    allowed = frozenset({"duration_s", "follow", "max_tilt_deg"})

    def __init__(
        self, *, robot: RobotDescription | None = None, params: Mapping[str, Any] | None = None
    ) -> None:
        self.robot = robot
        params = dict(params or {})
        for key in params:
            if key not in self.allowed:
                raise ConfigError(
                    f"unknown parameter of leveler {self.name!r} "
                    f"(allowed: {', '.join(sorted(self.allowed))})", field=f"leveler.params.{key}",
                )
        self.duration_s = _number(params, "duration_s", None, 0.0, 10.0)
        self.follow = _number(params, "follow", 1.0, 0.0, 1.0) or 0.0
        self.max_tilt = math.radians(_number(params, "max_tilt_deg", 15.0, 0.0, 45.0) or 0.0)

    def target_pose(self, ctx: GaitContext, yaw_step: float) -> BodyPose:
        """The pose over the footholds where the odometry has them now."""
        feet = list(ctx.odometry.feet.values())
        plane = fit_plane(feet)
        yaw = ctx.odometry.body.yaw + yaw_step
        cx, cy, _ = centroid(feet)
        ox, oy, _ = ctx.odometry.stance_centroid_offset()
        dx, dy = yaw_rotate((ox, oy), yaw)
        x, y = cx - dx, cy - dy
        c, s = math.cos(yaw), math.sin(yaw)
        slope_fwd = plane.a * c + plane.b * s  # dz/d(forward)
        slope_left = -plane.a * s + plane.b * c  # dz/d(left)
        pitch = _clamp(-math.atan(slope_fwd) * self.follow, self.max_tilt)
        roll = _clamp(math.atan(slope_left) * self.follow, self.max_tilt)
        return BodyPose(x, y, plane.z(x, y) + ctx.body_height, roll, pitch, yaw)

    async def level(
        self, ctx: GaitContext, outcomes: Sequence[SwingOutcome], *, yaw_step: float
    ) -> BodyPose:
        """Shift the trunk into :meth:`target_pose` (or part of the way when it is out of
        reach); publishes :class:`LevelingDone`."""
        start = ctx.odometry.body
        target = self.target_pose(ctx, yaw_step)
        for u in (1.0, *FALLBACKS):
            pose = lerp_pose(start, target, u)
            try:
                ctx.kinematics.set_points(dict(ctx.odometry.feet), pose)
            except KinematicsError:
                if u == FALLBACKS[-1]:
                    raise
                continue
            target = pose
            break
        duration = self.duration_s or ctx.config.gait.leveling_s
        with ctx.joints.owned(OWNER, ctx.joints.ids):
            await move_body(ctx, OWNER, target, duration)
        ctx.publish(LevelingDone(time=ctx.now(), pose=target.as_tuple()))
        return target


def _clamp(angle: float, limit: float) -> float:
    return max(-limit, min(limit, angle))


def _number(
    params: Mapping[str, Any], key: str, default: float | None, low: float, high: float
) -> float | None:
    value = params.get(key, default)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not low <= value <= high:
        raise ConfigError(f"must be a number in {low:g}..{high:g}", field=f"leveler.params.{key}")
    return float(value)


def support_plane(**kwargs: Any) -> SupportPlaneLeveler:
    """Trunk parallel to the measured footholds' plane, over their centroid."""
    return SupportPlaneLeveler(**kwargs)


@hookimpl
def hexa_add_levelers() -> Mapping[str, Factory]:
    return {"support-plane": support_plane}
