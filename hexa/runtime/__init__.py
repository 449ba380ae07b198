"""The runtime: the assembled robot, its control loop, joint tables, lifecycle and run summary."""

from __future__ import annotations

from hexa.runtime.control_loop import ControlLoop, Tick
from hexa.runtime.joints import JointOwnershipError, JointReading, JointTable
from hexa.runtime.odometry import Odometry, Plane, fit_plane
from hexa.runtime.robot import BodyState, Robot, WalkLimits
from hexa.runtime.runner import run, run_on_twin, session
from hexa.runtime.summary import RunSummary

__all__ = [
    "BodyState",
    "ControlLoop",
    "JointOwnershipError",
    "JointReading",
    "JointTable",
    "Odometry",
    "Plane",
    "Robot",
    "RunSummary",
    "Tick",
    "WalkLimits",
    "fit_plane",
    "run",
    "run_on_twin",
    "session",
]
