"""Interpolated motions at t_con: feet through the world, the trunk over fixed feet, joints.

Each motion commands one set of set points per control tick and waits for the tick, so it
runs exactly as fast as the control loop and stops cleanly when cancelled. The target is
checked before the first step: an unreachable one raises
:class:`~hexa.errors.KinematicsError` naming the leg, and nothing has moved.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING

from hexa.kinematics import BodyPose, Vec3

if TYPE_CHECKING:
    from hexa.gaits.context import GaitContext

Profile = Callable[[float], float]
"""Maps progress 0..1 in time to progress 0..1 along the path."""


def linear(u: float) -> float:
    return u


def smooth(u: float) -> float:
    """Smoothstep: zero velocity at both ends (no jerk into the trunk at start and stop)."""
    return u * u * (3.0 - 2.0 * u)


def lerp(a: Vec3, b: Vec3, u: float) -> Vec3:
    return (a[0] + (b[0] - a[0]) * u, a[1] + (b[1] - a[1]) * u, a[2] + (b[2] - a[2]) * u)


def lerp_pose(a: BodyPose, b: BodyPose, u: float) -> BodyPose:
    """Pose between ``a`` and ``b``; angles take the short way round."""

    def ang(x: float, y: float) -> float:
        return x + math.remainder(y - x, math.tau) * u

    return BodyPose(
        a.x + (b.x - a.x) * u, a.y + (b.y - a.y) * u, a.z + (b.z - a.z) * u,
        ang(a.roll, b.roll), ang(a.pitch, b.pitch), ang(a.yaw, b.yaw),
    )


async def move_feet(
    ctx: GaitContext,
    owner: str,
    targets: Mapping[str, Vec3],
    duration_s: float,
    *,
    profile: Profile = smooth,
) -> None:
    """Move the feet of ``targets``' legs in straight lines (odometry frame) to their targets,
    the trunk held still. ``owner`` must hold those legs' joints."""
    body = ctx.odometry.body
    ctx.kinematics.set_points(targets, body)  # reachable, or raise before moving
    starts = {leg: ctx.odometry.foot(leg) for leg in targets}
    n = ctx.steps(duration_s)
    for k in range(1, n + 1):
        u = profile(k / n)
        feet = {leg: lerp(starts[leg], p, u) for leg, p in targets.items()}
        ctx.joints.command(owner, ctx.kinematics.set_points(feet, body))
        for leg, p in feet.items():
            ctx.odometry.set_foot(leg, p)
        await ctx.tick()


async def move_body(
    ctx: GaitContext,
    owner: str,
    target: BodyPose,
    duration_s: float,
    *,
    profile: Profile = smooth,
) -> None:
    """Move the trunk to ``target`` (odometry frame) with every foot held where it is.
    ``owner`` must hold every joint."""
    feet = dict(ctx.odometry.feet)
    ctx.kinematics.set_points(feet, target)  # reachable, or raise before moving
    start = ctx.odometry.body
    n = ctx.steps(duration_s)
    for k in range(1, n + 1):
        pose = lerp_pose(start, target, profile(k / n))
        ctx.joints.command(owner, ctx.kinematics.set_points(feet, pose))
        ctx.odometry.body = pose
        await ctx.tick()


async def move_joints(
    ctx: GaitContext,
    owner: str,
    start: Mapping[int, float],
    targets: Mapping[int, int],
    duration_s: float,
    *,
    profile: Profile = smooth,
) -> None:
    """Interpolate servos from ``start`` to ``targets`` in joint space (ticks)."""
    n = ctx.steps(duration_s)
    for k in range(1, n + 1):
        u = profile(k / n)
        ctx.joints.command(
            owner, {sid: round(start[sid] + (t - start[sid]) * u) for sid, t in targets.items()}
        )
        await ctx.tick()
