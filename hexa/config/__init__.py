"""Configuration: pydantic models for the robot, backend, gait, plugins and run; YAML loading."""

from __future__ import annotations

from hexa.config.robot import (
    JointServo,
    LegDescription,
    LinkDescription,
    RobotDescription,
    StanceDescription,
    TrunkDescription,
)

__all__ = [
    "JointServo",
    "LegDescription",
    "LinkDescription",
    "RobotDescription",
    "StanceDescription",
    "TrunkDescription",
]
