"""What the commands that walk a robot (``hexa run``, ``hexa teleop``) share at the edge:
the stop signals and the summary printed for a person."""

from __future__ import annotations

import asyncio
import signal
from collections.abc import Callable
from typing import Any

from hexa.runtime.robot import Robot
from hexa.runtime.summary import RunSummary


def stop_on_signals(
    robot: Robot, task: asyncio.Task[Any], received: list[int]
) -> Callable[[], None]:
    """First SIGINT/SIGTERM: stop after the current step; second: stop at once. Each signal
    number is appended to ``received`` (the exit code is 128 + the first one)."""
    loop = asyncio.get_running_loop()

    def handler(signum: int) -> None:
        received.append(signum)
        if len(received) == 1:
            robot.request_stop()
        else:
            task.cancel()

    installed = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            loop.add_signal_handler(sig, handler, int(sig))
            installed.append(sig)
        except (NotImplementedError, RuntimeError, ValueError):  # not the main thread
            pass

    def remove() -> None:
        for sig in installed:
            loop.remove_signal_handler(sig)

    return remove


def summary_text(summary: RunSummary) -> str:
    """The run summary for a person: the outcome, then one figure a line."""
    d = summary.as_dict()
    lines = [f"{summary.gait} on {summary.backend}: {summary.reason}"
             + (f" ({summary.message})" if summary.message else "")]
    for key in ("distance_m", "speed_cm_s", "yaw_deg", "lateral_m", "gait_cycles",
                "foot_strikes", "fell", "t_con_ms", "ticks", "overruns", "t_con_held",
                "sim_time_s", "wall_time_s"):
        lines.append(f"  {key:14} {d[key]}")
    contact = summary.contact
    if contact is not None:  # the twin's truth (absent on hardware)
        delay = ("" if contact["delay_ms_median"] is None else
                 f"; delay median {contact['delay_ms_median']} ms, "
                 f"p95 {contact['delay_ms_p95']} ms")
        lines.append(f"  contact        {contact['true']} true, {contact['false']} false, "
                     f"{contact['missed']} missed{delay}")
    bus = summary.bus
    lines.append("  bus            " + ", ".join(f"{k} {v}" for k, v in bus.items()))
    return "\n".join(lines)
