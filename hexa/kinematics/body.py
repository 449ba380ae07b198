"""Body pose ↔ foot targets for the whole robot, and the stance pose.

The *world* (ground) frame has z up with the ground at z = 0 on flat terrain. A trunk pose
``BodyPose(x, y, z, roll, pitch, yaw)`` places the trunk frame in the world: a trunk-frame point
``p`` sits at ``R p + (x, y, z)`` with ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (angles in radians).
Given where the feet are in the world and where the trunk should be, :class:`BodyKinematics`
gives every leg's joint angles or set points; it also gives the stance pose of the robot.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from hexa.config.robot import LegDescription, LinkDescription, RobotDescription
from hexa.errors import KinematicsError
from hexa.kinematics.frame import Vec3
from hexa.kinematics.leg import LegKinematics
from hexa.kinematics.two_joint import PitchPitchLeg, YawPitchLeg

AnyLeg = LegKinematics | PitchPitchLeg | YawPitchLeg
"""The kinematics of a leg of any supported kind (one interface)."""


def leg_kinematics(leg: LegDescription, links: LinkDescription) -> AnyLeg:
    """The kinematics of ``leg`` for its kind (yaw–pitch–pitch, yaw–pitch, pitch–pitch)."""
    if leg.kind == "pitch-pitch":
        return PitchPitchLeg(leg, links)
    if leg.kind == "yaw-pitch":
        return YawPitchLeg(leg, links)
    return LegKinematics(leg, links)

Matrix3 = tuple[Vec3, Vec3, Vec3]


@dataclass(frozen=True, slots=True)
class BodyPose:
    """The trunk's pose in the world frame: position [m] and roll/pitch/yaw [rad]."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0

    def rotation(self) -> Matrix3:
        """The rotation matrix Rz(yaw) Ry(pitch) Rx(roll), rows first.

        The last pose's matrix is kept (the pose is frozen, and the cache holds it, so its
        identity cannot be reused): a control tick asks the same pose for it several times.
        """
        global _last_rotation
        last = _last_rotation
        if last is not None and last[0] is self:
            return last[1]
        cr, sr = math.cos(self.roll), math.sin(self.roll)
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        r = (
            (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
            (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
            (-sp, cp * sr, cp * cr),
        )
        _last_rotation = (self, r)
        return r

    def to_world(self, p: Vec3) -> Vec3:
        """A trunk-frame point in the world frame."""
        r = self.rotation()
        return (
            r[0][0] * p[0] + r[0][1] * p[1] + r[0][2] * p[2] + self.x,
            r[1][0] * p[0] + r[1][1] * p[1] + r[1][2] * p[2] + self.y,
            r[2][0] * p[0] + r[2][1] * p[1] + r[2][2] * p[2] + self.z,
        )

    def to_trunk(self, w: Vec3) -> Vec3:
        """A world-frame point in the trunk frame."""
        r = self.rotation()
        d = (w[0] - self.x, w[1] - self.y, w[2] - self.z)
        return (
            r[0][0] * d[0] + r[1][0] * d[1] + r[2][0] * d[2],
            r[0][1] * d[0] + r[1][1] * d[1] + r[2][1] * d[2],
            r[0][2] * d[0] + r[1][2] * d[1] + r[2][2] * d[2],
        )

    def as_tuple(self) -> tuple[float, float, float, float, float, float]:
        return (self.x, self.y, self.z, self.roll, self.pitch, self.yaw)


_last_rotation: tuple[BodyPose, Matrix3] | None = None
"""The pose :meth:`BodyPose.rotation` was last asked, and its matrix."""


class BodyKinematics:
    """Kinematics of every leg of a robot, keyed by leg name in the description's order."""

    def __init__(self, robot: RobotDescription) -> None:
        self.robot = robot
        self.legs: dict[str, AnyLeg] = {
            leg.name: leg_kinematics(leg, robot.leg_links(leg.name)) for leg in robot.legs
        }

    def leg(self, name: str) -> AnyLeg:
        try:
            return self.legs[name]
        except KeyError:
            raise KinematicsError(
                f"unknown leg {name!r}; legs are {', '.join(self.legs)}"
            ) from None

    # -- stance -----------------------------------------------------------------------------

    def stance_feet(self) -> dict[str, Vec3]:
        """Stance foot positions in the trunk frame: ``stance.radius`` out from each mount
        along its yaw, ``stance.height`` below the mount."""
        st = self.robot.stance
        feet: dict[str, Vec3] = {}
        for leg in self.robot.legs:
            yaw = math.radians(leg.mount_yaw_deg)
            mx, my, mz = leg.mount
            feet[leg.name] = (
                mx + st.radius * math.cos(yaw),
                my + st.radius * math.sin(yaw),
                mz - st.height,
            )
        return feet

    def stance_pose(self) -> BodyPose:
        """The trunk pose standing on flat ground at the origin: level, ``stance.height`` up."""
        return BodyPose(z=self.robot.stance.height)

    def stance_angles(self) -> dict[str, tuple[float, ...]]:
        """Joint angles of every leg in the stance pose."""
        return {name: self.legs[name].ik(p) for name, p in self.stance_feet().items()}

    def stance_ticks(self) -> dict[int, int]:
        """Set points (ticks per servo id) of the stance pose; raises KinematicsError if the
        stance is out of reach or outside a joint's tick range."""
        return self.set_points_trunk(self.stance_feet())

    # -- pose ↔ feet ------------------------------------------------------------------------

    def feet_in_trunk(self, feet_world: Mapping[str, Vec3], pose: BodyPose) -> dict[str, Vec3]:
        """World-frame foot positions seen from a trunk at ``pose``."""
        r = pose.rotation()  # once for all feet: the arithmetic of BodyPose.to_trunk
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = r
        x, y, z = pose.x, pose.y, pose.z
        out: dict[str, Vec3] = {}
        for name, w in feet_world.items():
            d0, d1, d2 = w[0] - x, w[1] - y, w[2] - z
            out[name] = (r00 * d0 + r10 * d1 + r20 * d2,
                         r01 * d0 + r11 * d1 + r21 * d2,
                         r02 * d0 + r12 * d1 + r22 * d2)
        return out

    def feet_in_world(self, feet_trunk: Mapping[str, Vec3], pose: BodyPose) -> dict[str, Vec3]:
        """Trunk-frame foot positions placed in the world by ``pose``."""
        return {name: pose.to_world(p) for name, p in feet_trunk.items()}

    def joint_angles(
        self, feet_world: Mapping[str, Vec3], pose: BodyPose
    ) -> dict[str, tuple[float, ...]]:
        """Joint angles of each named leg holding its foot at a world point with the trunk at
        ``pose``. Raises KinematicsError if a target is out of reach."""
        return {
            name: self.leg(name).ik(p) for name, p in self.feet_in_trunk(feet_world, pose).items()
        }

    def set_points(self, feet_world: Mapping[str, Vec3], pose: BodyPose) -> dict[int, int]:
        """Rounded, limit-checked set points (servo id → tick) of each named leg for world-frame
        feet and a trunk pose. Raises KinematicsError naming the leg, target and limit.

        ``set_points_trunk(feet_in_trunk(feet_world, pose))`` in one pass (the same arithmetic,
        the same errors first): it runs at every control tick of a motion."""
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = pose.rotation()
        x, y, z = pose.x, pose.y, pose.z
        out: dict[int, int] = {}
        legs = self.legs
        for name, w in feet_world.items():
            d0, d1, d2 = w[0] - x, w[1] - y, w[2] - z
            leg = legs.get(name) or self.leg(name)
            ids, ticks = leg.servo_ids, leg.set_points(
                (r00 * d0 + r10 * d1 + r20 * d2,
                 r01 * d0 + r11 * d1 + r21 * d2,
                 r02 * d0 + r12 * d1 + r22 * d2)
            )
            if len(ids) == 3:
                (a, b, c), (ta, tb, tc) = ids, ticks
                out[a], out[b], out[c] = ta, tb, tc
            else:
                out.update(zip(ids, ticks, strict=True))
        return out

    def set_points_trunk(self, feet_trunk: Mapping[str, Vec3]) -> dict[int, int]:
        """Rounded, limit-checked set points (servo id → tick) for trunk-frame feet."""
        out: dict[int, int] = {}
        legs = self.legs
        for name, p in feet_trunk.items():
            leg = legs.get(name) or self.leg(name)
            out.update(zip(leg.servo_ids, leg.set_points(p), strict=True))
        return out

    def feet_from_ticks(self, ticks: Mapping[int, float]) -> dict[str, Vec3]:
        """Trunk-frame foot positions of every leg whose servo positions are all given."""
        feet: dict[str, Vec3] = {}
        for name, leg in self.legs.items():
            ids = leg.servo_ids
            if all(i in ticks for i in ids):
                feet[name] = leg.foot_from_ticks(tuple(ticks[i] for i in ids))
        return feet
