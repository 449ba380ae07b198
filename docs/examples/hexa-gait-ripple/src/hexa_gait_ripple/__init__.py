"""hexa plugin: the ``ripple`` gait (entry point ``ripple`` in group ``hexa``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hexa.hookspecs import Factory


def ripple(**kwargs: Any) -> Any:
    """Two legs swing at a time, one on each side, in a wave along each side."""
    from hexa_gait_ripple.gait import RippleGait  # imported only when the gait is chosen

    return RippleGait(**kwargs)


def hexa_add_gaits() -> Mapping[str, Factory]:
    return {"ripple": ripple}
