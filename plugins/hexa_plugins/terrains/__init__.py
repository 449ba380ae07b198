"""Built-in terrains for the twin: ``flat``, ``mockup`` (the paper's rough-terrain track) and
``rig`` (the single-leg test rig of the paper's Fig. 4).

Registered through the ``hexa`` entry-point group like any third-party plugin; each factory
imports its module only when called.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hexa.hookspecs import Factory, hookimpl
from hexa.sim.terrain import Terrain


def flat_terrain(**params: Any) -> Terrain:
    """Flat wooden floor (``friction``)."""
    from hexa_plugins.terrains.flat import FlatTerrain

    return FlatTerrain(**params)


def mockup_terrain(**params: Any) -> Terrain:
    """The 2.1 m track of 10 × 10 cm blocks (see :class:`MockupTerrain` for parameters)."""
    from hexa_plugins.terrains.mockup import MockupTerrain

    return MockupTerrain(**params)


def rig_terrain(**params: Any) -> Terrain:
    """One leg swinging down onto an obstacle, trunk held (see :class:`RigTerrain`)."""
    from hexa_plugins.terrains.rig import RigTerrain

    return RigTerrain(**params)


@hookimpl
def hexa_add_terrains() -> Mapping[str, Factory]:
    # the factories are not named like the submodules: importing a submodule rebinds its name
    return {"flat": flat_terrain, "mockup": mockup_terrain, "rig": rig_terrain}
