"""Closed-form kinematics of one yaw–pitch–pitch leg, and ticks ↔ radians.

Frames (see :mod:`hexa.config.robot`): the *mount frame* of a leg has its origin at the leg's
mount point, x along ``mount_yaw_deg``, z up (parallel to the trunk's z). Joint angles are the
coxa yaw about z, the femur pitch (positive up) and the tibia pitch *relative to the femur*
(positive up); all three are 0 with the leg stretched straight out horizontally. So

    r = L_coxa + L_femur cos(femur) + L_tibia cos(femur + tibia)
    z =          L_femur sin(femur) + L_tibia sin(femur + tibia)
    (x, y) = r (cos(coxa), sin(coxa))

Inverse kinematics picks the knee-down solution: the tibia folds *down* from the femur
(``tibia <= 0``), which puts the femur–tibia joint above the line from femur axis to foot — the
usual standing posture of a hexapod, never the knee-under-the-foot twin solution.

Nothing is ever clamped: an unreachable target or a set point outside a servo's tick range raises
:class:`~hexa.errors.KinematicsError` naming the leg, the target and the limit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

from hexa.config.robot import LegDescription, LinkDescription
from hexa.errors import KinematicsError
from hexa.kinematics.frame import LegFrame, Vec3, format_point

JOINTS = ("coxa", "femur", "tibia")
_EPS = 1e-12
_acos, _atan2, _cos, _sin = math.acos, math.atan2, math.cos, math.sin
_hypot, _remainder, _sqrt, _TAU = math.hypot, math.remainder, math.sqrt, math.tau


class JointAngles(NamedTuple):
    """Joint angles of one leg in radians (coxa yaw, femur pitch, tibia pitch rel. femur)."""

    coxa: float
    femur: float
    tibia: float


class JointTicks(NamedTuple):
    """Servo positions of one leg in ticks (floats unless rounded to set points)."""

    coxa: float
    femur: float
    tibia: float


def knee_down(
    leg: str, links: LinkDescription, u: float, z: float, shown: Vec3, frame: str
) -> tuple[float, float]:
    """(femur, tibia) [rad] of the femur–tibia pair putting the foot ``u`` out from the femur
    axis and ``z`` above it, the tibia folded down (knee above the line to the foot). Raises
    KinematicsError naming ``leg`` and ``shown`` (in ``frame``) when out of reach."""
    l2, l3 = links.femur_length, links.tibia_length
    d2 = u * u + z * z
    d = math.sqrt(d2)
    lo, hi = abs(l2 - l3), l2 + l3
    if d > hi * (1 + 1e-12) or d < lo * (1 - 1e-12):
        raise KinematicsError(
            f"leg {leg}: target {format_point(shown)} ({frame} frame) out of reach: "
            f"{d:.4f} m from the femur axis, reach is {lo:.4f}–{hi:.4f} m",
            leg=leg, joint="reach",
        )
    cos_t = max(-1.0, min(1.0, (d2 - l2 * l2 - l3 * l3) / (2 * l2 * l3)))
    tibia = -math.acos(cos_t)
    femur = math.atan2(z, u) - math.atan2(l3 * math.sin(tibia), l2 + l3 * math.cos(tibia))
    return math.remainder(femur, math.tau), tibia


class LegKinematics(LegFrame):
    """IK/FK of one leg described by ``leg`` with link lengths ``links``.

    Methods ending in ``_local`` work in the leg's mount frame; the others in the trunk frame.
    """

    __slots__ = ("_fk", "_ik")
    joints = JOINTS
    kind = "yaw-pitch-pitch"

    def __init__(self, leg: LegDescription, links: LinkDescription) -> None:
        super().__init__(leg, links)
        coxa, femur, tibia = self._servos
        lo, hi = self.reach
        l2, l3 = links.femur_length, links.tibia_length
        self._ik = (
            self.mount[0], self.mount[1], self.mount[2], self._cos, self._sin, -self._sin,
            links.coxa_length, l2, l3, hi * (1 + 1e-12), lo * (1 - 1e-12),
            l2 * l2, l3 * l3, 2 * l2 * l3,
            *(v for s in self._servos
              for v in (s.servo_model.center_tick + s.offset, s.direction, s.min_tick - 1e-9,
                        s.max_tick + 1e-9, s.servo_model.rad_per_tick)),
        )
        """What :meth:`set_points` computes with: its constants (and the products of
        constants its formulas take), in one flat tuple."""
        self._fk = (
            links.coxa_length, l2, l3, *(s.direction for s in self._servos),
            coxa.offset, femur.offset, tibia.offset,
            self._cos, self._sin, *self.mount,
            *(v for s in self._servos for v in (s.servo_model.center_tick,
                                               s.servo_model.rad_per_tick)),
        )
        """What :meth:`foot_from_ticks` computes with, in one flat tuple."""

    # -- forward / inverse ------------------------------------------------------------------

    @property
    def reach(self) -> tuple[float, float]:
        """(min, max) distance from the femur axis to the foot [m]."""
        l2, l3 = self.links.femur_length, self.links.tibia_length
        return abs(l2 - l3), l2 + l3

    def fk_local(self, angles: Sequence[float]) -> Vec3:
        """Foot position in the mount frame for joint angles in radians."""
        c, f, t = angles
        lk = self.links
        r = lk.coxa_length + lk.femur_length * math.cos(f) + lk.tibia_length * math.cos(f + t)
        z = lk.femur_length * math.sin(f) + lk.tibia_length * math.sin(f + t)
        return (r * math.cos(c), r * math.sin(c), z)

    def ik_local(self, q: Vec3, *, frame: str = "mount", shown: Vec3 | None = None) -> JointAngles:
        """Joint angles (knee-down) putting the foot at ``q`` in the mount frame.

        Raises KinematicsError if ``q`` is out of the leg's reach. Joint limits are not checked
        here (see :meth:`check_limits` and :meth:`set_points`).
        """
        x, y, z = q
        coxa = math.atan2(y, x) if math.hypot(x, y) > _EPS else 0.0
        u = math.hypot(x, y) - self.links.coxa_length
        femur, tibia = knee_down(self.name, self.links, u, z, shown or q, frame)
        return JointAngles(coxa, femur, tibia)

    def ik(self, p: Vec3) -> JointAngles:
        """Joint angles (knee-down) putting the foot at ``p`` in the trunk frame."""
        return self.ik_local(self.to_local(p), frame="trunk", shown=p)

    # -- ticks ------------------------------------------------------------------------------

    def to_ticks(self, angles: Sequence[float]) -> JointTicks:
        """Unrounded tick positions for joint angles (per-servo offset and direction)."""
        c, f, t = (s.tick(a) for s, a in zip(self.servos, angles, strict=True))
        return JointTicks(c, f, t)

    def from_ticks(self, ticks: Sequence[float]) -> JointAngles:
        """Joint angles in radians for tick positions."""
        c, f, t = (s.angle(k) for s, k in zip(self.servos, ticks, strict=True))
        return JointAngles(c, f, t)

    def set_points(self, p: Vec3) -> tuple[int, int, int]:
        """Rounded, limit-checked set points (coxa, femur, tibia ticks) for a trunk-frame foot.

        Raises KinematicsError naming the leg, the target and the reach or joint limit.
        The same arithmetic as ``to_ticks(ik(p))`` then :meth:`check_limits`, written out in
        one function (it runs for every leg at every control tick); a target it cannot meet
        goes through those methods for their error message.
        """
        (mx, my, mz, c, s, ns, l1, l2, l3, far, near, l2l2, l3l3, l2l3x2,
         b0, s0, lo0, hi0, r0, b1, s1, lo1, hi1, r1, b2, s2, lo2, hi2, r2) = self._ik
        dx, dy, z = p[0] - mx, p[1] - my, p[2] - mz
        x, y = c * dx + s * dy, ns * dx + c * dy
        r = _hypot(x, y)
        coxa = _atan2(y, x) if r > _EPS else 0.0
        u = r - l1
        d2 = u * u + z * z
        d = _sqrt(d2)
        if not (d > far or d < near):
            cos_t = (d2 - l2l2 - l3l3) / l2l3x2
            cos_t = cos_t if cos_t < 1.0 else 1.0  # min(1.0, cos_t), NaN included
            cos_t = cos_t if cos_t > -1.0 else -1.0  # max(-1.0, cos_t)
            tibia = -_acos(cos_t)
            femur = _atan2(z, u) - _atan2(l3 * _sin(tibia), l2 + l3 * _cos(tibia))
            femur = _remainder(femur, _TAU)
            t0 = round(b0 + s0 * coxa / r0)
            t1 = round(b1 + s1 * femur / r1)
            t2 = round(b2 + s2 * tibia / r2)
            if lo0 <= t0 <= hi0 and lo1 <= t1 <= hi1 and lo2 <= t2 <= hi2:
                return (t0, t1, t2)
        ticks = self.to_ticks(self.ik(p))
        rounded = (round(ticks[0]), round(ticks[1]), round(ticks[2]))
        self.check_limits(rounded, p)
        return rounded

    def foot_from_ticks(self, ticks: Sequence[float]) -> Vec3:
        """Trunk-frame foot position for servo positions in ticks (e.g. present positions):
        ``fk(from_ticks(ticks))``, written out with the same arithmetic."""
        (l1, l2, l3, s0, s1, s2, o0, o1, o2, cy, sy, mx, my, mz,
         z0, r0, z1, r1, z2, r2) = self._fk
        c = s0 * (ticks[0] - z0 - o0) * r0
        f = s1 * (ticks[1] - z1 - o1) * r1
        t = s2 * (ticks[2] - z2 - o2) * r2
        r = l1 + l2 * _cos(f) + l3 * _cos(f + t)
        z = l2 * _sin(f) + l3 * _sin(f + t)
        q0, q1 = r * _cos(c), r * _sin(c)
        return (cy * q0 - sy * q1 + mx, sy * q0 + cy * q1 + my, z + mz)
