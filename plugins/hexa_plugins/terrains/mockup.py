"""The paper's rough-terrain mock-up: a track of 10 × 10 cm wooden blocks of varied height and
slope, generated from the sim seed.

The track runs along +x from ``start`` metres ahead of the spawn point for ``length`` metres
(2.1 m in the paper), ``width`` wide, centred on y = 0. Each block's top is a plane through its
centre at a height drawn uniformly from ``[min_height, max_height]``, tilted by a slope drawn
uniformly from ``[0, max_slope_deg]`` toward a uniform random direction. Defaults (heights
0–6 cm, slopes ≤ 15°) keep every step below the robot's foot lift and its trunk clearance
(stance height 9 cm). The blocks are boxes reaching below the floor, so no gaps open under
tilted tops. ``spawn_at`` (metres along the track) starts the robot on the blocks instead of
before them. ``mirror`` builds the same seed's track mirrored across its centre line (y → −y):
a mirror-symmetric robot and gait walk it to the mirror image of the seed's walk.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from hexa.config.robot import RobotDescription
from hexa.sim.terrain import Spawn, Terrain, floor, ground_geom

BASE_DEPTH = 0.03
"""How far the blocks reach below the floor [m]."""


class MockupTerrain(Terrain):
    """Seeded block track (see the module docstring for the parameters)."""

    name = "mockup"

    def __init__(
        self,
        length: float = 2.1,
        width: float = 0.8,
        block: float = 0.10,
        min_height: float = 0.0,
        max_height: float = 0.06,
        max_slope_deg: float = 15.0,
        start: float = 0.30,
        spawn_at: float | None = None,
        friction: float = 0.9,
        mirror: bool = False,
    ) -> None:
        if not 0 < block <= min(length, width):
            raise ValueError(f"block {block} m must be positive and fit the track")
        if not 0 <= min_height <= max_height <= 0.5:
            raise ValueError(f"heights must satisfy 0 <= min_height <= max_height <= 0.5 m, "
                             f"got {min_height}..{max_height}")
        if not 0 <= max_slope_deg < 45:
            raise ValueError(f"max_slope_deg {max_slope_deg} must lie in 0..45")
        if spawn_at is not None and not 0 <= spawn_at <= length:
            raise ValueError(f"spawn_at {spawn_at} m must lie on the track (0..{length})")
        self.length, self.width, self.block = length, width, block
        self.min_height, self.max_height = min_height, max_height
        self.max_slope = math.radians(max_slope_deg)
        if not isinstance(mirror, bool):
            raise ValueError(f"mirror must be true or false, got {mirror!r}")
        self.start, self.spawn_at, self.friction = start, spawn_at, friction
        self.mirror = mirror
        self.nx = max(1, round(length / block))
        self.ny = max(1, round(width / block))
        self.heights: NDArray[np.float64] = np.zeros((self.nx, self.ny))
        """Height of each block's top centre [m], indexed [along x, across y]."""
        self.normals: NDArray[np.float64] = np.tile([0.0, 0.0, 1.0], (self.nx, self.ny, 1))
        """Unit normal of each block's top."""
        self._tops: tuple[Any, Any, list[list[tuple[float, ...]]]] | None = None
        """:meth:`_top_planes` of the arrays above (rebuilt when they are replaced)."""

    def _centre(self, i: int, j: int) -> tuple[float, float]:
        x = self.start + (i + 0.5) * self.block
        y = (j + 0.5) * self.block - self.ny * self.block / 2
        return x, y

    def build(self, spec: mujoco.MjSpec, robot: RobotDescription, rng: np.random.Generator) -> None:
        floor(spec, friction=self.friction)
        self.heights = rng.uniform(self.min_height, self.max_height, (self.nx, self.ny))
        slopes = rng.uniform(0.0, self.max_slope, (self.nx, self.ny))
        azimuths = rng.uniform(0.0, math.tau, (self.nx, self.ny))
        if self.mirror:  # the same draws, block (i, j) moved to (i, ny-1-j), its tilt mirrored
            self.heights = self.heights[:, ::-1].copy()
            slopes = slopes[:, ::-1]
            azimuths = (-azimuths[:, ::-1]) % math.tau
        half = self.block / 2
        self._tops = None
        for i in range(self.nx):
            for j in range(self.ny):
                h, s, a = float(self.heights[i, j]), float(slopes[i, j]), float(azimuths[i, j])
                normal = (math.sin(s) * math.cos(a), math.sin(s) * math.sin(a), math.cos(s))
                self.normals[i, j] = normal
                hz = (h + BASE_DEPTH) / 2
                bx, by = self._centre(i, j)
                pos = (bx - hz * normal[0], by - hz * normal[1], h - hz * normal[2])
                axis = (-math.sin(a), math.cos(a))  # horizontal, perpendicular to the tilt
                quat = (math.cos(s / 2), axis[0] * math.sin(s / 2), axis[1] * math.sin(s / 2), 0.0)
                shade = 0.6 + 0.4 * (h - self.min_height) / max(1e-9, self.max_height)
                ground_geom(
                    spec.worldbody, name=f"block_{i}_{j}", type=mujoco.mjtGeom.mjGEOM_BOX,
                    size=(half, half, hz), pos=pos, quat=quat, friction=self.friction,
                    rgba=(0.72 * shade, 0.56 * shade, 0.38 * shade, 1.0),
                )

    def _cell(self, x: float, y: float) -> tuple[int, int] | None:
        i = math.floor((x - self.start) / self.block)
        j = math.floor((y + self.ny * self.block / 2) / self.block)
        if 0 <= i < self.nx and 0 <= j < self.ny:
            return i, j
        return None

    def height_at(self, x: float, y: float) -> float:
        i = math.floor((x - self.start) / self.block)  # _cell, inline
        j = math.floor((y + self.ny * self.block / 2) / self.block)
        if not (0 <= i < self.nx and 0 <= j < self.ny):
            return 0.0
        tops = self._tops
        if tops is None or tops[0] is not self.heights or tops[1] is not self.normals:
            tops = self._tops = self._top_planes()
        h, n0, n1, n2, bx, by = tops[2][i][j]
        top = h - (n0 * (x - bx) + n1 * (y - by)) / n2
        return max(0.0, top)

    def _top_planes(self) -> tuple[Any, Any, list[list[tuple[float, ...]]]]:
        """Per block: its top's centre height, normal and centre as Python floats (the
        same values as the arrays': the same arithmetic, without numpy scalars), with the
        arrays they were taken from."""
        heights, normals = self.heights.tolist(), self.normals.tolist()
        return self.heights, self.normals, [
            [(heights[i][j], *normals[i][j], *self._centre(i, j)) for j in range(self.ny)]
            for i in range(self.nx)
        ]

    def spawn(self, robot: RobotDescription) -> Spawn:
        if self.spawn_at is None:
            return Spawn()
        return Spawn(x=self.start + self.spawn_at)
