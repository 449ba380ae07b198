"""The trunk carried over the stance legs while a group swings forward (``gait.params.carry``).

Without it the adaptive gait moves the trunk only after every swinging leg has struck: a foot
lands ``lead`` of a cycle ahead of the trunk as it stood at lift-off (0.75 for the tripod: 6.4 cm
at an 8.5 cm stride), the front legs stretched furthest forward. There a front leg's tibia
slants 35–40° from the vertical, its foot out beyond its knee, and the lower shin overhangs the
ground behind and inward of the foot: a block 2–4 cm higher within 1–2 cm of the foothold
meets the shin before the foot meets the ground, and the femur is held back exactly as by a
foothold. Carried by ``carry`` × the step's nominal trunk travel while the legs swing forward,
the trunk is that much further on when they come down: the feet land closer under their mounts,
the tibiae stand more upright, and the body shift after the strikes has that much less to do.

The carry is a straight translation (height, attitude and heading kept; the leveler still turns
and levels over the measured footholds), with the swing-forward's duration and profile, so the
swinging feet keep their paths on the ground's frame (:func:`~hexa.gaits.motion.move_feet`
follows the trunk). It is planned, before the swing starts, only where every stance foot
stays within reach along it and every swinging foot's path does relative to the moving trunk
(the gait checks the swing-forward against the carried trunk, so a front foot stretched ahead
at lift-off may still lift its full height); else half of it; else none.

The carry starts once every leg of the group is lifted (``lift_s``: a foot still rising
when it moves on meets the face of a block it would clear), and the swinging legs wait for its
first step, so each tick's swing set points are taken against that tick's trunk pose.

Measured on ``config/sim-rough.yaml`` (terrain seeds 0–19, docs/adaptive.md *Carrying the
trunk, lifting first*): with ``carry: 1`` and ``lift_s: 0.1`` 18 of 20 traversals cross, in a
median 45.9 s against 53.7 s, with 14 false strikes against 37; seeds 10 and 13 stall in front
of a first-row block face higher than the reach-limited lift of a trunk 12 cm up (at 0.125 m,
19 of 20 cross with 9 false strikes). No shipped config carries the trunk.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

from hexa.errors import KinematicsError
from hexa.gaits.motion import lerp_pose, motion_ticks, smooth
from hexa.kinematics import BodyPose

if TYPE_CHECKING:
    from hexa.gaits import GaitContext

OWNER = "carry"
SHARES = (1.0, 0.5)
"""Shares of the carry tried, largest first."""
PATH_CHECKS = (0.25, 0.5, 0.75, 1.0)
"""Points of the carry (fractions of the way) where every foot must be within reach."""


def carried_poses(body: BodyPose, travel: tuple[float, float]) -> list[BodyPose]:
    """The trunk ``body`` translated by each of :data:`SHARES` of ``travel`` (odometry frame,
    x and y [m]), largest first."""
    return [replace(body, x=body.x + travel[0] * share, y=body.y + travel[1] * share)
            for share in SHARES]


def stance_reachable(
    ctx: GaitContext, stance: Sequence[str], body: BodyPose, target: BodyPose,
    ticks: Sequence[float] = (),
) -> bool:
    """The ``stance`` feet, held, stay within reach along the carry from ``body`` to
    ``target`` (checked at :data:`PATH_CHECKS`, then at each of ``ticks``: the fractions of
    the way the carry's ticks command, :func:`~hexa.gaits.motion.path_fractions`)."""
    feet = {leg: ctx.odometry.foot(leg) for leg in stance}
    try:
        for u in (*PATH_CHECKS, *ticks):
            ctx.kinematics.set_points(feet, lerp_pose(body, target, u))
    except KinematicsError:
        return False
    return True


async def carry(
    ctx: GaitContext, stance: Sequence[str], target: BodyPose, lifted: asyncio.Event,
    moving: asyncio.Event, duration_s: float, before: Callable[[], None] | None = None,
) -> None:
    """Wait until the swinging legs are ``lifted``, call ``before``, then move the trunk to
    ``target`` over ``duration_s`` (the swing-forward) with the ``stance`` feet held where
    they are; the swinging legs' joints stay theirs. ``moving`` is set once the first step's
    trunk pose is in the odometry: the swinging legs wait for it, so that each tick their
    set points are taken against the trunk pose of that same tick (at t_con 48 ms a
    swing-forward is 3 ticks, and one tick behind is a third of the carry)."""
    try:
        await lifted.wait()
        if before is not None:
            before()
        ids = [sid for leg in stance for sid in ctx.joints.leg_ids(leg)]
        feet = {leg: ctx.odometry.foot(leg) for leg in stance}
        start = ctx.odometry.body
        n = motion_ticks(duration_s, ctx.t_con)
        kinematics, joints, odometry = ctx.kinematics, ctx.joints, ctx.odometry
        with joints.owned(OWNER, ids):
            for k in range(1, n + 1):
                pose = lerp_pose(start, target, smooth(k / n))
                joints.command(OWNER, kinematics.set_points(feet, pose))
                odometry.body = pose
                moving.set()
                await ctx.tick()
    finally:
        moving.set()
