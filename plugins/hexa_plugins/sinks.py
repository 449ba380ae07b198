"""Built-in telemetry sink ``mcap``: the run recorded as an MCAP file (see
:mod:`hexa.telemetry.recorder`). Registered through the ``hexa`` entry-point group."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from hexa.hookspecs import Factory, hookimpl
from hexa.telemetry.recorder import McapRecorder


def mcap(*, path: str | Path, robot: Any = None, **options: Any) -> McapRecorder:
    """An MCAP recorder at ``path``; options as :class:`McapRecorder` (rates, chunk_size, ...)."""
    return McapRecorder(path, robot=robot, **options)


@hookimpl
def hexa_add_sinks() -> Mapping[str, Factory]:
    return {"mcap": mcap}
