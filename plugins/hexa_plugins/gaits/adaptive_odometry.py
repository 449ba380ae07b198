"""Leg odometry for the adaptive gait: where a struck foot really is, despite the stance sag.

An AX-12A holds a load only by lagging its set point (its compliance law), so while a group
swings the stance legs give a little under the robot's weight and the trunk sits lower and
tilted against where it was commanded. A foothold measured then by forward kinematics of the
struck leg's read joints is right *relative to the trunk*, but placed in the odometry frame with
the *commanded* trunk pose it comes out too high, tilted by the sag — and leveling over such
footholds step after step lets the trunk's tilt drift away.

:func:`sag_correction` measures the sag: the rigid transform that carries the stance feet as
read (forward kinematics of their present positions, read by the gait's stance watch) onto the
stance feet as commanded (odometry), both in the trunk frame. Applied to the struck foot before
the commanded trunk pose, it places the foothold where it is on the ground.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from hexa.kinematics import Vec3

if TYPE_CHECKING:
    from hexa.gaits import GaitContext

Transform = Callable[[Vec3], Vec3]
MIN_LEGS = 3
MAX_SAG_M = 0.03
"""A larger apparent sag means stale or bad readings: no correction then."""


def rigid_fit(src: Sequence[Vec3], dst: Sequence[Vec3]) -> Transform:
    """The rotation and translation (least squares, Kabsch) carrying ``src`` onto ``dst``."""
    a = np.asarray(src, dtype=np.float64)
    b = np.asarray(dst, dtype=np.float64)
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    u, _, vt = np.linalg.svd((a - ca).T @ (b - cb))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    r = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    t = cb - r @ ca

    def apply(p: Vec3) -> Vec3:
        x, y, z = (r @ np.asarray(p, dtype=np.float64) + t).tolist()
        return (x, y, z)

    return apply


def sag_correction(
    ctx: GaitContext, stance_legs: Sequence[str], since: float
) -> Transform | None:
    """Trunk-frame transform from read to commanded stance feet, from the stance legs whose
    three joints were all read at or after loop time ``since``; None with fewer than three such
    legs or an implausible sag."""
    read: list[Vec3] = []
    commanded: list[Vec3] = []
    body = ctx.odometry.body
    for leg in stance_legs:
        rows = [ctx.joints.row(sid) for sid in ctx.joints.leg_ids(leg)]
        if any(r.present is None or r.read_at is None or r.read_at < since for r in rows):
            continue
        c, f, t = (float(r.present or 0) for r in rows)
        read.append(ctx.kinematics.leg(leg).foot_from_ticks((c, f, t)))
        commanded.append(body.to_trunk(ctx.odometry.foot(leg)))
    if len(read) < MIN_LEGS:
        return None
    fit = rigid_fit(read, commanded)
    worst = max(
        float(np.linalg.norm(np.subtract(fit(q), q))) for q in read
    )
    return fit if worst <= MAX_SAG_M else None
