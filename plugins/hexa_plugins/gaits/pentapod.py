"""The open-loop pentapod: one leg swings at a time, five support."""

from __future__ import annotations

from hexa.config.robot import RobotDescription
from hexa.gaits import Gait, LegOrder
from hexa_plugins.gaits.tripod import tripods


class PentapodGait(Gait):
    """One leg at a time, alternating sides: the tripods' legs one by one
    (lf, rm, lr, rf, lm, rr on the paper's robot), so every shift is small and balanced."""

    name = "pentapod"

    def leg_order(self, robot: RobotDescription) -> LegOrder:
        return [(leg,) for group in tripods(robot) for leg in group]
