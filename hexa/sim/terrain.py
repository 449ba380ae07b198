"""The terrain plugin contract and its registry (entry-point group ``hexa.terrains``).

A terrain adds its geoms to the MuJoCo spec (:meth:`Terrain.build`), answers the ground height
under a point (:meth:`Terrain.height_at`) and says where the robot starts (:meth:`Terrain.spawn`);
``fixed_trunk`` terrains (the single-leg rig) hold the trunk in the air instead of letting it
fall free. Plugins offer factories ``factory(**params) -> Terrain`` by name through the
``hexa_add_terrains`` hook (entry-point group ``hexa``, see :mod:`hexa.hookspecs`); the built-in
``flat``, ``mockup`` and ``rig`` live in :mod:`hexa_plugins.terrains`. Randomness comes from the
``rng`` given to :meth:`Terrain.build` (seeded from ``sim.seed``), never from a factory argument.

Collision filtering: terrain geoms use :data:`TERRAIN_CONTYPE` / :data:`TERRAIN_CONAFFINITY`
(:func:`ground_geom` sets them) so they touch the robot but not each other.
"""

from __future__ import annotations

import abc
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from hexa.config.robot import RobotDescription
from hexa.errors import ConfigError, PluginError

if TYPE_CHECKING:
    from hexa.plugins import PluginManager

TERRAIN_CONTYPE, TERRAIN_CONAFFINITY = 0, 1
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 1, 0
WOOD_RGBA = (0.72, 0.56, 0.38, 1.0)


@dataclass(frozen=True, slots=True)
class Spawn:
    """Where the trunk starts: position of its centre in the world [m] and heading [rad].

    ``z=None`` lets the world put the trunk at the stance height above ``height_at(x, y)``.
    """

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    z: float | None = None


class Terrain(abc.ABC):
    """The ground the twin walks on (see the module docstring)."""

    name: str = "terrain"
    fixed_trunk: bool = False
    """True: the trunk is welded in place (a test rig), not free to fall."""

    @abc.abstractmethod
    def build(self, spec: mujoco.MjSpec, robot: RobotDescription, rng: np.random.Generator) -> None:
        """Add this terrain's geoms (and lights, if any) to ``spec``'s world body."""

    @abc.abstractmethod
    def height_at(self, x: float, y: float) -> float:
        """Ground height [m] under the world point (x, y)."""

    def spawn(self, robot: RobotDescription) -> Spawn:
        """The robot's starting pose; the default stands at the origin heading +x."""
        return Spawn()


def ground_geom(
    parent: mujoco.MjsBody,
    *,
    name: str,
    type: mujoco.mjtGeom,
    size: tuple[float, float, float],
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0),
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0),
    friction: float = 0.9,
    rgba: tuple[float, float, float, float] = WOOD_RGBA,
) -> mujoco.MjsGeom:
    """Add a static terrain geom with the terrain's collision filter and friction."""
    geom = parent.add_geom(
        name=name, type=type, size=list(size), pos=list(pos), quat=list(quat), rgba=list(rgba)
    )
    geom.contype, geom.conaffinity = TERRAIN_CONTYPE, TERRAIN_CONAFFINITY
    geom.friction = [friction, 0.005, 0.0001]
    return geom


def floor(spec: mujoco.MjSpec, *, friction: float = 0.9, size: float = 10.0) -> mujoco.MjsGeom:
    """A plane at z = 0 (wooden floor) with a light above."""
    spec.worldbody.add_light(pos=[0, 0, 3], dir=[0, 0, -1])
    return ground_geom(
        spec.worldbody, name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=(size, size, 0.1), friction=friction, rgba=(0.55, 0.5, 0.45, 1.0),
    )


def yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) of a rotation by ``yaw`` about +z."""
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))


TerrainFactory = Callable[..., Terrain]
"""What a plugin offers for a terrain name: ``factory(**params) -> Terrain``."""


def load_terrain(
    name: str, params: dict[str, Any] | None = None, plugins: PluginManager | None = None
) -> Terrain:
    """Build terrain ``name`` with ``params`` through the plugin manager (when ``plugins`` is
    None, one loading every installed plugin, made once per process: every twin run asks).

    Raises :class:`ConfigError` (field ``sim.terrain.*``) for an unknown name or parameters the
    factory rejects, :class:`PluginError` when the factory returns something else.
    """
    if plugins is None:
        plugins = _installed()
    names = plugins.names("terrain")
    if name not in names:
        known = ", ".join(names) or "none installed"
        raise ConfigError(f"unknown terrain {name!r} (known: {known})", field="sim.terrain.name")
    try:
        terrain = plugins.create("terrain", name, **(params or {}))
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"terrain {name!r}: {exc}", field="sim.terrain.params") from None
    if not isinstance(terrain, Terrain):
        raise PluginError(f"terrain {name!r} returned {type(terrain).__name__}, not a Terrain")
    return terrain


@functools.cache
def _installed() -> PluginManager:
    """A plugin manager of every installed plugin (entry points do not change while a
    process runs)."""
    from hexa.plugins import PluginManager

    return PluginManager()
