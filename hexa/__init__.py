"""hexa: adaptive locomotion for legged robots built from Dynamixel smart servos."""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from hexa.errors import (
    BusTimeout,
    ConfigError,
    CorruptReply,
    HexaError,
    KinematicsError,
    PluginError,
    ProtocolError,
    SafeStop,
    ServoError,
    TransportError,
)

__version__ = "0.1.0"

# The library API (Robot, run, events, gait contracts) is imported on first use through
# __getattr__ below, keeping `import hexa` and the command line's start fast.
__all__ = [
    "BodyState",
    "BusTimeout",
    "ConfigError",
    "ContactDetector",
    "CorruptReply",
    "Fault",
    "FootStrike",
    "Gait",
    "GaitContext",
    "HexaError",
    "KinematicsError",
    "Leveler",
    "LevelingDone",
    "PhaseChange",
    "PluginError",
    "ProtocolError",
    "Robot",
    "RunSummary",
    "SafeStop",
    "ServoError",
    "TransportError",
    "WalkLimits",
    "__version__",
    "run",
    "run_on_twin",
]

_LAZY = {
    "BodyState": "hexa.runtime.robot",
    "Robot": "hexa.runtime.robot",
    "WalkLimits": "hexa.runtime.robot",
    "RunSummary": "hexa.runtime.summary",
    "run": "hexa.runtime.runner",
    "run_on_twin": "hexa.runtime.runner",
    "Fault": "hexa.events",
    "FootStrike": "hexa.events",
    "LevelingDone": "hexa.events",
    "PhaseChange": "hexa.events",
    "ContactDetector": "hexa.gaits.contracts",
    "Leveler": "hexa.gaits.contracts",
    "Gait": "hexa.gaits.base",
    "GaitContext": "hexa.gaits.context",
}

if TYPE_CHECKING:
    from hexa.events import Fault, FootStrike, LevelingDone, PhaseChange
    from hexa.gaits.base import Gait
    from hexa.gaits.context import GaitContext
    from hexa.gaits.contracts import ContactDetector, Leveler
    from hexa.runtime.robot import BodyState, Robot, WalkLimits
    from hexa.runtime.runner import run, run_on_twin
    from hexa.runtime.summary import RunSummary


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'hexa' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value
