"""Closed-form leg kinematics and body pose ↔ foot targets."""

from __future__ import annotations

from hexa.kinematics.body import BodyKinematics, BodyPose
from hexa.kinematics.frame import Vec3
from hexa.kinematics.leg import JOINTS, JointAngles, JointTicks, LegKinematics

__all__ = [
    "JOINTS",
    "BodyKinematics",
    "BodyPose",
    "JointAngles",
    "JointTicks",
    "LegKinematics",
    "Vec3",
]
