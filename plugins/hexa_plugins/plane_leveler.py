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
leveler), ``max_tilt_deg`` (the largest trunk tilt it commands, default 15). When a foot would
leave its reach anywhere along the way, the trunk goes only half or a quarter of the way, or
stays where it is (the next steps re-place the feet).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from hexa.config.robot import RobotDescription
from hexa.errors import ConfigError, KinematicsError
from hexa.events import LevelingDone
from hexa.gaits import GaitContext, SwingOutcome, lerp_pose, move_body
from hexa.gaits.motion import path_fractions
from hexa.hookspecs import Factory, hookimpl
from hexa.kinematics import BodyPose
from hexa.runtime.odometry import centroid, fit_plane

OWNER = "leveler"
FALLBACKS = (0.5, 0.25)
PATH_CHECKS = 8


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
                    f"(allowed: {', '.join(sorted(self.allowed))})",
                    field=f"plugins.leveler_params.{key}",
                )
        self.duration_s = _number(params, "duration_s", None, 0.0, 10.0)
        self.follow = _number(params, "follow", 1.0, 0.0, 1.0) or 0.0
        self.max_tilt = math.radians(_number(params, "max_tilt_deg", 15.0, 0.0, 45.0) or 0.0)

    def target_pose(self, ctx: GaitContext, yaw_step: float) -> BodyPose:
        """The pose over the footholds where the odometry has them now."""
        yaw = ctx.command.frame(ctx.odometry.body).yaw + yaw_step
        plane, x, y = ctx.odometry.trunk_over_feet(yaw)
        c, s = math.cos(yaw), math.sin(yaw)
        slope_fwd = plane.a * c + plane.b * s  # dz/d(forward)
        slope_left = -plane.a * s + plane.b * c  # dz/d(left)
        pitch = _clamp(-math.atan(slope_fwd) * self.follow, self.max_tilt)
        roll = _clamp(math.atan(slope_left) * self.follow, self.max_tilt)
        return ctx.command.posed(
            BodyPose(x, y, plane.z(x, y) + ctx.body_height, roll, pitch, yaw))

    def _reachable_part(
        self, ctx: GaitContext, start: BodyPose, target: BodyPose, duration_s: float
    ) -> BodyPose | None:
        """``target``, or the pose half or a quarter of the way to it, whose whole path keeps
        every foot within reach; None when not even a quarter is (the trunk then stays)."""
        ticks = path_fractions(duration_s, ctx.t_con)
        for u in (1.0, *FALLBACKS):
            pose = lerp_pose(start, target, u)
            if _path_reachable(ctx, start, pose, ticks):
                return pose
        return None

    async def level(
        self, ctx: GaitContext, outcomes: Sequence[SwingOutcome], *, yaw_step: float
    ) -> BodyPose:
        """Shift the trunk into :meth:`target_pose` (or part of the way when a foot would leave
        its reach); publishes :class:`LevelingDone` with the pose reached."""
        if self.follow >= 1.0:
            relevel_odometry(ctx, self.max_tilt)
        start = ctx.odometry.body
        target = self.target_pose(ctx, yaw_step)
        duration = self.duration_s or ctx.config.gait.leveling_s
        reached = self._reachable_part(ctx, start, target, duration)
        if reached is not None:
            target = reached
            with ctx.joints.owned(OWNER, ctx.joints.ids):
                await move_body(ctx, OWNER, target, duration)
        else:
            target = start
        ctx.publish(LevelingDone(time=ctx.now(), pose=target.as_tuple()))
        return target


def relevel_odometry(ctx: GaitContext, max_tilt: float) -> None:
    """Turn the whole odometry frame (trunk and feet, about the feet's centroid) so that the
    support plane is horizontal: nothing moves (every foot keeps its place relative to the
    trunk), but the frame no longer carries the tilt the measured footholds put into it — the
    next leveling "level" is parallel to the footholds, and the planned footholds (nominal
    stance under a level trunk) stay where the legs reach. Tilts above ``max_tilt`` are left."""
    odo = ctx.odometry
    feet = list(odo.feet.values())
    n = np.asarray(fit_plane(feet).normal)
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(n, z)
    s = float(np.linalg.norm(axis))
    angle = math.atan2(s, float(n @ z))
    if s < 1e-9 or angle > max_tilt:
        return
    k = axis / s
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    r = np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx
    pivot = np.asarray(centroid(feet))

    def turn(p: tuple[float, float, float]) -> tuple[float, float, float]:
        x, y, zz = (r @ (np.asarray(p) - pivot) + pivot).tolist()
        return (x, y, zz)

    odo.feet = {leg: turn(p) for leg, p in odo.feet.items()}
    body = odo.body
    m = r @ np.asarray(body.rotation())
    x, y, zz = turn((body.x, body.y, body.z))
    odo.body = BodyPose(
        x, y, zz, math.atan2(m[2, 1], m[2, 2]), math.asin(max(-1.0, min(1.0, -m[2, 0]))),
        math.atan2(m[1, 0], m[0, 0]),
    )


def _path_reachable(
    ctx: GaitContext, start: BodyPose, target: BodyPose, ticks: Sequence[float] = ()
) -> bool:
    """Every foot stays within reach along the trunk's straight path: checked at 1/8 steps,
    then at each of ``ticks`` (the fractions of the way the body shift's ticks command,
    :func:`~hexa.gaits.motion.path_fractions`)."""
    feet = dict(ctx.odometry.feet)
    try:
        for k in range(1, PATH_CHECKS + 1):
            ctx.kinematics.set_points(feet, lerp_pose(start, target, k / PATH_CHECKS))
        for u in ticks:
            ctx.kinematics.set_points(feet, lerp_pose(start, target, u))
    except KinematicsError:
        return False
    return True


def _clamp(angle: float, limit: float) -> float:
    return max(-limit, min(limit, angle))


def _number(
    params: Mapping[str, Any], key: str, default: float | None, low: float, high: float
) -> float | None:
    value = params.get(key, default)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not low <= value <= high:
        raise ConfigError(
            f"must be a number in {low:g}..{high:g}", field=f"plugins.leveler_params.{key}"
        )
    return float(value)


def support_plane(**kwargs: Any) -> SupportPlaneLeveler:
    """Trunk parallel to the measured footholds' plane, over their centroid."""
    return SupportPlaneLeveler(**kwargs)


@hookimpl
def hexa_add_levelers() -> Mapping[str, Factory]:
    return {"support-plane": support_plane}
