"""The open-loop tripod: alternate tripods swing, swinging down to the nominal ground."""

from __future__ import annotations

from hexa.config.robot import RobotDescription
from hexa.gaits import Gait, LegOrder


def tripods(robot: RobotDescription) -> LegOrder:
    """The two alternating tripods of ``robot``: on each side, legs front to rear alternate
    between the groups, the right side offset by one (lf, rm, lr / rf, lm, rr)."""
    left = sorted((leg for leg in robot.legs if leg.mount[1] > 0), key=lambda g: -g.mount[0])
    right = sorted((leg for leg in robot.legs if leg.mount[1] <= 0), key=lambda g: -g.mount[0])
    first = [g for i, g in enumerate(left) if i % 2 == 0] + [
        g for i, g in enumerate(right) if i % 2 == 1
    ]
    second = [g for g in robot.legs if g not in first]
    return [
        tuple(g.name for g in sorted(group, key=lambda g: -g.mount[0]))
        for group in (first, second)
        if group
    ]


class TripodGait(Gait):
    """Three legs swing together, three support (the paper's experiments)."""

    name = "tripod"

    def leg_order(self, robot: RobotDescription) -> LegOrder:
        return tripods(robot)
