"""Built-in open-loop gaits ``tripod`` and ``pentapod``.

Registered through the ``hexa`` entry-point group like any third-party plugin; each factory
imports its module only when called. Factories take the keywords of the ``hexa_add_gaits``
hook: ``robot``, ``gait`` (the config's gait section) and ``params``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hexa.gaits import Gait
from hexa.hookspecs import Factory, hookimpl


def tripod_gait(**kwargs: Any) -> Gait:
    """Three legs swing, three support: (lf, rm, lr) then (rf, lm, rr)."""
    from hexa_plugins.gaits.tripod import TripodGait

    return TripodGait(**kwargs)


def pentapod_gait(**kwargs: Any) -> Gait:
    """One leg swings, five support: lf, rm, lr, rf, lm, rr."""
    from hexa_plugins.gaits.pentapod import PentapodGait

    return PentapodGait(**kwargs)


def adaptive_gait(**kwargs: Any) -> Gait:
    """Swing down until a foot strike, then level (the paper's method); order: tripod."""
    from hexa_plugins.gaits.adaptive import AdaptiveGait

    return AdaptiveGait(**kwargs)


@hookimpl
def hexa_add_gaits() -> Mapping[str, Factory]:
    # factories are not named like their submodules: importing a submodule rebinds that name
    return {"tripod": tripod_gait, "pentapod": pentapod_gait, "adaptive": adaptive_gait}
