"""Interpolated motions at t_con: feet through the world, the trunk over fixed feet, joints.

Each motion commands one set of set points per control tick and waits for the tick, so it
runs exactly as fast as the control loop and stops cleanly when cancelled. The target is
checked before the first step: an unreachable one raises
:class:`~hexa.errors.KinematicsError` naming the leg, and nothing has moved.

A motion lasts its duration in whole ticks (:func:`motion_ticks`), and a :func:`smooth` one at
least :data:`SMOOTH_MIN_TICKS`: sampled at one or two ticks the smoothstep is a jump of the
whole or half the way, and the servos arrive at full speed (at t_con 48 ms a 0.1 s body shift
would move the trunk 2 cm a tick and end in a jump the stance feet slip under).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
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


SMOOTH_MIN_TICKS = 3
"""Fewest ticks a :func:`smooth` motion takes: its first and last steps are then at most 26 %
of the way (at two ticks, half)."""


def motion_ticks(duration_s: float, t_con_s: float, profile: Profile = smooth) -> int:
    """Ticks a motion of ``duration_s`` with ``profile`` takes at t_con: its duration rounded to
    whole ticks (at least one), and at least :data:`SMOOTH_MIN_TICKS` when smooth."""
    n = max(1, round(duration_s / t_con_s))
    return max(n, SMOOTH_MIN_TICKS) if profile is smooth else n


def path_fractions(
    duration_s: float, t_con_s: float, profile: Profile = smooth
) -> tuple[float, ...]:
    """The fractions of the way a motion of ``duration_s`` with ``profile`` commands at its
    ticks, in order (what :func:`move_feet` and :func:`move_body` interpolate with): the
    points to check when a whole path must stay within reach."""
    n = motion_ticks(duration_s, t_con_s, profile)
    return tuple(profile(k / n) for k in range(1, n + 1))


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
    checked: bool = True,
    read: Sequence[int] = (),
    read_ticks: int = 0,
) -> list[Mapping[int, int]]:
    """Move the feet of ``targets``' legs in straight lines (odometry frame) to their targets.
    ``owner`` must hold those legs' joints. Each step's set points are taken with the trunk
    pose of that moment, so a trunk carried on meanwhile (by another owner's joints) leaves the
    feet on their paths; with ``checked`` the targets must be in reach of the trunk as it
    stands (else KinematicsError before moving) — a caller that checked the path along a
    moving trunk passes False. The servos ``read`` are read in the motion's last
    ``read_ticks`` ticks; returns those ticks' positions, oldest first."""
    body = ctx.odometry.body
    if checked:
        ctx.kinematics.set_points(targets, body)  # reachable, or raise before moving
    starts = {leg: ctx.odometry.foot(leg) for leg in targets}
    n = motion_ticks(duration_s, ctx.t_con, profile)
    read = tuple(read)
    first_read = n - read_ticks + 1 if read else n + 1
    positions: list[Mapping[int, int]] = []
    if len(targets) != 1:
        for k in range(1, n + 1):
            u = profile(k / n)
            feet = {leg: lerp(starts[leg], p, u) for leg, p in targets.items()}
            ctx.joints.command(owner, ctx.kinematics.set_points(feet, ctx.odometry.body))
            for leg, p in feet.items():
                ctx.odometry.set_foot(leg, p)
            if k >= first_read:
                positions.append((await ctx.tick(read)).positions)
            else:
                await ctx.tick()
        return positions
    # A swing: one foot. The same arithmetic (lerp, the trunk-frame foot of
    # BodyKinematics.set_points, the leg's set points) without the per-tick dicts.
    ((leg, target),) = targets.items()
    kin = ctx.kinematics.leg(leg)
    joints, odometry = ctx.joints, ctx.odometry
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = body.rotation()
    bx, by, bz = body.x, body.y, body.z
    ax, ay, az = starts[leg]
    dx, dy, dz = target[0] - ax, target[1] - ay, target[2] - az
    for k in range(1, n + 1):
        u = profile(k / n)
        foot = (ax + dx * u, ay + dy * u, az + dz * u)
        if odometry.body is not body:  # the trunk carried meanwhile: the foot keeps its path
            body = odometry.body
            (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = body.rotation()
            bx, by, bz = body.x, body.y, body.z
        d0, d1, d2 = foot[0] - bx, foot[1] - by, foot[2] - bz
        joints.command_leg(owner, leg, kin.set_points(
            (r00 * d0 + r10 * d1 + r20 * d2,
             r01 * d0 + r11 * d1 + r21 * d2,
             r02 * d0 + r12 * d1 + r22 * d2)
        ))
        odometry.set_foot(leg, foot)
        if k >= first_read:
            positions.append((await ctx.tick(read)).positions)
        else:
            await ctx.tick()
    return positions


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
    a = ctx.odometry.body
    n = motion_ticks(duration_s, ctx.t_con, profile)
    kinematics, joints, odometry = ctx.kinematics, ctx.joints, ctx.odometry
    # lerp_pose's differences, taken once (the same values at every step)
    dx, dy, dz = target.x - a.x, target.y - a.y, target.z - a.z
    droll = math.remainder(target.roll - a.roll, math.tau)
    dpitch = math.remainder(target.pitch - a.pitch, math.tau)
    dyaw = math.remainder(target.yaw - a.yaw, math.tau)
    for k in range(1, n + 1):
        u = profile(k / n)
        pose = BodyPose(
            a.x + dx * u, a.y + dy * u, a.z + dz * u,
            a.roll + droll * u, a.pitch + dpitch * u, a.yaw + dyaw * u,
        )
        joints.command(owner, kinematics.set_points(feet, pose))
        odometry.body = pose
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
    n = motion_ticks(duration_s, ctx.t_con, profile)
    for k in range(1, n + 1):
        u = profile(k / n)
        ctx.joints.command(
            owner, {sid: round(start[sid] + (t - start[sid]) * u) for sid, t in targets.items()}
        )
        await ctx.tick()
