"""Closed-form leg kinematics and body pose ↔ foot targets."""

from __future__ import annotations

from hexa.kinematics.body import BodyKinematics, BodyPose
from hexa.kinematics.leg import JOINTS, JointAngles, JointTicks, LegKinematics, Vec3

__all__ = [
    "JOINTS",
    "BodyKinematics",
    "BodyPose",
    "JointAngles",
    "JointTicks",
    "LegKinematics",
    "Vec3",
]
