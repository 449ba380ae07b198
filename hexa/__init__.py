"""hexa: adaptive locomotion for legged robots built from Dynamixel smart servos."""

from __future__ import annotations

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

__all__ = [
    "BusTimeout",
    "ConfigError",
    "CorruptReply",
    "HexaError",
    "KinematicsError",
    "PluginError",
    "ProtocolError",
    "SafeStop",
    "ServoError",
    "TransportError",
    "__version__",
]
