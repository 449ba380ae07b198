"""What every leg's kinematics shares: its mount frame, its servos and their tick limits.

The *mount frame* of a leg has its origin at the leg's mount point, x along ``mount_yaw_deg``,
z up (parallel to the trunk's z). A leg kind (:mod:`hexa.kinematics.leg`,
:mod:`hexa.kinematics.two_joint`) adds its joints' forward and inverse kinematics in that frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from hexa.config.robot import JointServo, LegDescription, LinkDescription
from hexa.errors import KinematicsError

Vec3 = tuple[float, float, float]


def format_point(p: Vec3) -> str:
    """A point as error messages show it: ``(+0.1000, -0.0500, +0.0000) m``."""
    return "(" + ", ".join(f"{v:+.4f}" for v in p) + ") m"


class LegFrame:
    """A leg's mount frame and servos; subclasses give ``fk_local`` and ``ik_local``."""

    __slots__ = ("_cos", "_servos", "_sin", "leg", "links", "mount", "name", "servo_ids")
    joints: tuple[str, ...] = ()
    kind = ""

    def __init__(self, leg: LegDescription, links: LinkDescription) -> None:
        self.leg = leg
        self.links = links
        self.name = leg.name
        self.mount: Vec3 = leg.mount
        yaw = math.radians(leg.mount_yaw_deg)
        self._cos = math.cos(yaw)
        self._sin = math.sin(yaw)
        self._servos: tuple[JointServo, ...] = tuple(leg.joint(j) for j in self.joints)
        self.servo_ids = tuple(s.id for s in self._servos)

    @property
    def servos(self) -> tuple[JointServo, ...]:
        """The leg's servos in the order of :attr:`joints`."""
        return self._servos

    def to_local(self, p: Vec3) -> Vec3:
        """A trunk-frame point in this leg's mount frame."""
        dx, dy, dz = p[0] - self.mount[0], p[1] - self.mount[1], p[2] - self.mount[2]
        return (self._cos * dx + self._sin * dy, -self._sin * dx + self._cos * dy, dz)

    def to_trunk(self, q: Vec3) -> Vec3:
        """A mount-frame point in the trunk frame."""
        x = self._cos * q[0] - self._sin * q[1] + self.mount[0]
        y = self._sin * q[0] + self._cos * q[1] + self.mount[1]
        return (x, y, q[2] + self.mount[2])

    def fk_local(self, angles: Sequence[float]) -> Vec3:
        """Foot position in the mount frame for joint angles in radians."""
        raise NotImplementedError

    def ik_local(self, q: Vec3, *, frame: str = "mount", shown: Vec3 | None = None
                 ) -> tuple[float, ...]:
        """Joint angles putting the foot at ``q`` in the mount frame (KinematicsError naming
        the leg and ``shown`` in ``frame`` when out of reach)."""
        raise NotImplementedError

    def fk(self, angles: Sequence[float]) -> Vec3:
        """Foot position in the trunk frame for joint angles in radians."""
        return self.to_trunk(self.fk_local(angles))

    def ik(self, p: Vec3) -> tuple[float, ...]:
        """Joint angles putting the foot at ``p`` in the trunk frame."""
        return self.ik_local(self.to_local(p), frame="trunk", shown=p)

    def check_limits(self, ticks: Sequence[float], target: Vec3) -> None:
        """Raise KinematicsError if any tick lies outside its servo's [min_tick, max_tick]."""
        for joint, servo, tick in zip(self.joints, self._servos, ticks, strict=True):
            if tick < servo.min_tick - 1e-9 or tick > servo.max_tick + 1e-9:
                bound = "min_tick" if tick < servo.min_tick else "max_tick"
                value = servo.min_tick if bound == "min_tick" else servo.max_tick
                raise KinematicsError(
                    f"leg {self.name}: target {format_point(target)} (trunk frame) needs "
                    f"{joint} (servo {servo.id}) at tick {tick:.1f}, beyond its {bound} {value}",
                    leg=self.name, joint=joint,
                )
