"""Closed-form kinematics of the two-joint legs: yaw–pitch and pitch–pitch.

Frames and angles as :mod:`hexa.kinematics.leg` (mount frame: x along ``mount_yaw_deg``, z up;
every angle 0 with its link straight out horizontally, pitch positive up).

- **pitch–pitch** (femur, tibia; no coxa): a planar leg. ``coxa_length`` is the fixed bracket
  from the mount to the femur axis along the leg; femur and tibia as in a three-joint leg
  (knee-down inverse kinematics). The foot moves in the leg's vertical plane only: a target off
  it by more than :data:`PLANE_TOLERANCE_M` raises :class:`KinematicsError` saying so.
- **yaw–pitch** (coxa, femur; no tibia): the femur link ends at the foot
  (``femur_length``, the tibia's length unused). Two joints set the foot's direction (coxa)
  and height (femur) exactly; its distance from the mount follows from them,
  ``coxa_length + femur_length · cos(femur)``, so a target is met in direction and height and
  lands on that circle (the foot's true place is what forward kinematics gives). A height
  beyond ``femur_length``, or a target more than :data:`RADIAL_TOLERANCE_M` from that circle,
  raises :class:`KinematicsError`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from hexa.errors import KinematicsError
from hexa.kinematics.frame import LegFrame, Vec3, format_point
from hexa.kinematics.leg import knee_down

PLANE_TOLERANCE_M = 1e-4
"""How far off its plane a pitch–pitch leg's target may be (0.1 mm: rounding, not geometry)."""
RADIAL_TOLERANCE_M = 0.05
"""How far from its circle a yaw–pitch leg's target may lie: in stance a stride's chord is
millimetres off it, a lift arcs the foot out by centimetres."""
_EPS = 1e-12


class TwoJointLeg(LegFrame):
    """What both two-joint kinds share: frames, ticks, limits (subclasses give the angles)."""

    __slots__ = ()
    joints: tuple[str, ...] = ("", "")

    def to_ticks(self, angles: Sequence[float]) -> tuple[float, ...]:
        return tuple(s.tick(a) for s, a in zip(self._servos, angles, strict=True))

    def from_ticks(self, ticks: Sequence[float]) -> tuple[float, ...]:
        return tuple(s.angle(k) for s, k in zip(self._servos, ticks, strict=True))

    def set_points(self, p: Vec3) -> tuple[int, ...]:
        """Rounded, limit-checked set points for a trunk-frame foot (KinematicsError naming
        the leg, the target and the limit)."""
        ticks = self.to_ticks(self.ik(p))
        rounded = tuple(round(t) for t in ticks)
        self.check_limits(rounded, p)
        return rounded

    def foot_from_ticks(self, ticks: Sequence[float]) -> Vec3:
        return self.fk(self.from_ticks(ticks))


class PitchPitchLeg(TwoJointLeg):
    """A planar femur–tibia leg (module docstring)."""

    joints = ("femur", "tibia")
    kind = "pitch-pitch"

    @property
    def reach(self) -> tuple[float, float]:
        l2, l3 = self.links.femur_length, self.links.tibia_length
        return abs(l2 - l3), l2 + l3

    def fk_local(self, angles: Sequence[float]) -> Vec3:
        f, t = angles
        lk = self.links
        r = lk.coxa_length + lk.femur_length * math.cos(f) + lk.tibia_length * math.cos(f + t)
        z = lk.femur_length * math.sin(f) + lk.tibia_length * math.sin(f + t)
        return (r, 0.0, z)

    def ik_local(self, q: Vec3, *, frame: str = "mount", shown: Vec3 | None = None
                 ) -> tuple[float, float]:
        x, y, z = q
        if abs(y) > PLANE_TOLERANCE_M:
            raise KinematicsError(
                f"leg {self.name}: target {format_point(shown or q)} ({frame} frame) is "
                f"{abs(y):.4f} m off the leg's plane: a pitch–pitch leg moves in its own "
                "vertical plane only", leg=self.name, joint="reach",
            )
        return knee_down(self.name, self.links, x - self.links.coxa_length, z, shown or q, frame)


class YawPitchLeg(TwoJointLeg):
    """A coxa–femur leg whose femur link ends at the foot (module docstring)."""

    joints = ("coxa", "femur")
    kind = "yaw-pitch"

    @property
    def reach(self) -> tuple[float, float]:
        return self.links.femur_length, self.links.femur_length

    def fk_local(self, angles: Sequence[float]) -> Vec3:
        c, f = angles
        lk = self.links
        r = lk.coxa_length + lk.femur_length * math.cos(f)
        return (r * math.cos(c), r * math.sin(c), lk.femur_length * math.sin(f))

    def ik_local(self, q: Vec3, *, frame: str = "mount", shown: Vec3 | None = None
                 ) -> tuple[float, float]:
        x, y, z = q
        l2 = self.links.femur_length
        if abs(z) > l2 * (1 + 1e-12):
            raise KinematicsError(
                f"leg {self.name}: target {format_point(shown or q)} ({frame} frame) out of reach: "
                f"{abs(z):.4f} m above or below the femur axis, the femur is {l2:.4f} m",
                leg=self.name, joint="reach",
            )
        r = math.hypot(x, y)
        coxa = math.atan2(y, x) if r > _EPS else 0.0
        femur = math.asin(max(-1.0, min(1.0, z / l2)))
        circle = self.links.coxa_length + l2 * math.cos(femur)
        if abs(r - circle) > RADIAL_TOLERANCE_M:
            raise KinematicsError(
                f"leg {self.name}: target {format_point(shown or q)} ({frame} frame) is "
                f"{r:.4f} m out from the mount; at that height a yaw–pitch leg's foot is "
                f"{circle:.4f} m out", leg=self.name, joint="reach",
            )
        return (coxa, femur)
