"""Flat ground: a wooden floor plane at z = 0."""

from __future__ import annotations

import mujoco
import numpy as np

from hexa.config.robot import RobotDescription
from hexa.sim.terrain import Terrain, floor


class FlatTerrain(Terrain):
    """An endless floor; the robot starts at the origin heading +x."""

    name = "flat"

    def __init__(self, friction: float = 0.9) -> None:
        if friction <= 0:
            raise ValueError(f"friction must be positive, got {friction}")
        self.friction = friction

    def build(self, spec: mujoco.MjSpec, robot: RobotDescription, rng: np.random.Generator) -> None:
        floor(spec, friction=self.friction)

    def height_at(self, x: float, y: float) -> float:
        return 0.0

