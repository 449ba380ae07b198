"""``hexa run CONFIG``: stand up, walk to the run's limit, stand down, torque off, summarise.

The run ends at the config's ``run`` limit (or ``--duration``), on Ctrl-C / SIGTERM (after the
current step; a second one stops at once), on a fault, or when the twin falls. ``--port`` runs
the same config against a serial port (a real robot, or ``hexa emulate --world``) instead of
its backend. ``--realtime`` paces the twin to the wall clock; ``--ros`` runs the ROS 2 node
(docs/steering.md). On a terminal a progress line is kept on stderr; ``--json`` prints the
summary as one JSON object, last, on stdout. Exit code: 0 done, 130 on SIGINT, 143 on
SIGTERM, 1 fault or fall.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import math
import sys
from typing import Any, TextIO

from hexa import clock
from hexa.cli.common import (
    add_bus_wait_argument,
    add_live_arguments,
    add_robot_arguments,
    add_transport_argument,
    live_options,
    transport_overrides,
)
from hexa.cli.walk_session import stop_on_signals, summary_text
from hexa.errors import ConfigError
from hexa.runtime.control_loop import Tick
from hexa.runtime.robot import Robot, WalkLimits
from hexa.runtime.runner import run as run_robot
from hexa.runtime.runner import session
from hexa.runtime.summary import RunSummary

EXIT_CODES = {"done": 0, "interrupted": 130, "fault": 1, "fell": 1}
PROGRESS_EVERY_S = 0.25
"""Wall-clock seconds between progress line updates."""


def register(subparsers: Any) -> None:
    parser: argparse.ArgumentParser = subparsers.add_parser(
        "run", help="walk the robot (the twin by default) as a config says",
        description=__doc__.splitlines()[0] if __doc__ else None,
    )
    parser.add_argument("config", metavar="CONFIG", help="run configuration (YAML)")
    parser.add_argument(
        "--duration", metavar="S", help="walk S seconds instead of the config's run limits"
    )
    parser.add_argument(
        "--seed", metavar="N",
        help="the twin's terrain seed (backend.sim.seed) instead of the config's",
    )
    add_robot_arguments(parser)
    parser.add_argument(
        "--realtime", action="store_true", help="pace the twin to the wall clock (steering by hand)"
    )
    parser.add_argument(
        "--ros", action="store_true",
        help="run the ROS 2 node `hexa` (needs hexa[ros]): stand still until /cmd_vel, walk "
        "until Ctrl-C (or --duration); the twin paced to real time",
    )
    add_transport_argument(parser)
    add_bus_wait_argument(parser, default=None)
    parser.add_argument(
        "--rt-priority", metavar="N",
        help="on a port: run under SCHED_FIFO at priority N (1-99; 0 normal) where permitted "
        "(realtime.priority; docs/performance.md)",
    )
    add_live_arguments(parser)
    parser.set_defaults(func=run)


def _seed(text: str | None, port: str | None) -> dict[str, Any]:
    if text is None:
        return {}
    if port is not None:
        raise ConfigError("the terrain seed is the twin's; a run over --port has none",
                          field="--seed")
    try:
        value = int(text)
    except ValueError:
        raise ConfigError(f"{text!r} is not a whole number", field="--seed") from None
    if value < 0:
        raise ConfigError(f"{text} must not be negative", field="--seed")
    return {"backend.sim.seed": value}


def _rt_priority(text: str | None) -> dict[str, Any]:
    if text is None:
        return {}
    try:
        value = int(text)
    except ValueError:
        raise ConfigError(f"{text!r} is not a whole number", field="--rt-priority") from None
    if not 0 <= value <= 99:
        raise ConfigError(f"{text} is not a priority from 0 to 99", field="--rt-priority")
    return {"realtime.priority": value}


def _duration(text: str | None) -> dict[str, Any]:
    if text is None:
        return {}
    try:
        value = float(text)
    except ValueError:
        raise ConfigError(f"{text!r} is not a number of seconds", field="--duration") from None
    if not value > 0:
        raise ConfigError(f"{text} must be positive", field="--duration")
    return {"run.duration_s": value, "run.distance_m": None, "run.gait_cycles": None}


class Progress:
    """The live progress line on a terminal (stderr), refreshed at most every 0.25 s."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.robot: Robot | None = None
        self._next = 0.0
        self._origin: tuple[float, float, float, float] | None = None
        self.shown = False

    def start(self, robot: Robot) -> None:
        self.robot = robot
        pose = robot.backend.trunk_pose() or robot.odometry.body
        self._origin = (clock.now(), pose.x, pose.y, robot.heading())
        robot.loop.add_listener(self.on_tick)

    def on_tick(self, tick: Tick) -> None:
        wall = clock.wall()
        if wall < self._next or self.robot is None or self._origin is None:
            return
        self._next = wall + PROGRESS_EVERY_S
        robot, (t0, x0, y0, heading) = self.robot, self._origin
        pose = robot.backend.trunk_pose() or robot.odometry.body
        d = (pose.x - x0) * math.cos(heading) + (pose.y - y0) * math.sin(heading)
        t = tick.time - t0
        speed = 100 * d / t if t > 0 else 0.0
        p = robot.progress
        self.stream.write(
            f"\r{robot.gait.name}: t {t:7.1f} s  distance {d:+.3f} m  {speed:+5.2f} cm/s  "
            f"cycles {p.cycles}  strikes {p.foot_strikes}  "
        )
        self.stream.flush()
        self.shown = True

    def finish(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()


def run(args: argparse.Namespace) -> int:
    overrides = {**_duration(args.duration), **_seed(args.seed, args.port),
                 **_rt_priority(args.rt_priority), **transport_overrides(args)}
    if args.bus_wait is not None:
        overrides["bus.wait"] = args.bus_wait
    live = live_options(args)
    progress = Progress(sys.stderr) if sys.stderr.isatty() else None
    received: list[int] = []

    async def main(robot: Robot) -> RunSummary:
        task = asyncio.current_task()
        assert task is not None
        remove = stop_on_signals(robot, task, received)
        view = None
        if live is not None:
            from hexa.live import serve_live

            view = serve_live(robot, **live)  # type: ignore[arg-type]
        try:
            async with contextlib.AsyncExitStack() as front_ends:
                limits = None
                if args.ros:
                    from hexa.ros import RosNode

                    await front_ends.enter_async_context(RosNode(robot))
                    robot.set_velocity()  # stand still until /cmd_vel says otherwise
                    if args.duration is None:
                        limits = WalkLimits(duration_s=math.inf)
                return await session(robot, limits,
                                     on_started=progress.start if progress else None)
        finally:
            remove()
            if view is not None:
                view.close()
            if progress is not None:
                progress.finish()

    summary = run_robot(
        main, args.config, port=args.port, overrides=overrides, telemetry=args.telemetry,
        realtime=args.realtime or args.ros or live is not None,  # a live view: real time
    )
    print(json.dumps(summary.as_dict()) if args.json else summary_text(summary))
    if summary.t_con_held is False and summary.t_con_ms is not None:
        print(f"hexa run: t_con not held: median period {summary.t_con_ms:.2f} ms, "
              f"{summary.overruns} overruns in {summary.ticks} ticks (docs/performance.md)",
              file=sys.stderr)
    if summary.reason in ("fault", "fell") and summary.message:
        print(f"hexa run: {summary.message}", file=sys.stderr)
    if summary.reason == "interrupted" and received:
        return 128 + received[0]
    return EXIT_CODES.get(summary.reason, 1)
