"""Configuration: pydantic models for the robot, backend, gait, plugins and run; YAML loading."""

from __future__ import annotations

from hexa.config.loader import check_plugin_names, load_config, load_with_plugins
from hexa.config.models import (
    BackendConfig,
    BusConfig,
    CalibrationConfig,
    FaultsConfig,
    GaitConfig,
    HexaConfig,
    PluginsConfig,
    RunConfig,
    SerialConfig,
    TelemetryConfig,
    TimedFaultConfig,
)
from hexa.config.robot import (
    JointServo,
    LegDescription,
    LinkDescription,
    RobotDescription,
    StanceDescription,
    TrunkDescription,
)

__all__ = [
    "BackendConfig",
    "BusConfig",
    "CalibrationConfig",
    "FaultsConfig",
    "GaitConfig",
    "HexaConfig",
    "JointServo",
    "LegDescription",
    "LinkDescription",
    "PluginsConfig",
    "RobotDescription",
    "RunConfig",
    "SerialConfig",
    "StanceDescription",
    "TelemetryConfig",
    "TimedFaultConfig",
    "TrunkDescription",
    "check_plugin_names",
    "load_config",
    "load_with_plugins",
]
