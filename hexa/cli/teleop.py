"""``hexa teleop CONFIG``: drive the robot by hand from the keyboard (or a gamepad).

Stands the robot up, then walks to the command built up from the keys — arrows / WASD step
the velocity, Q/E the turn, R/F (+/-) the body height, C centres it, space stops — with a
live status line on stderr; Esc stands it down, turns torque off, prints the summary (``--json``:
one JSON object on stdout) and exits 0. A gamepad plugged in (evdev) drives it too: left stick
velocity, right stick turn. The twin runs paced to real time; ``--port`` drives a real robot.
A zero command stops stepping after the step (``--mark-time``: step in place instead).
Exit code: 0 on Esc, 130 on SIGINT, 143 on SIGTERM, 1 on a fault or fall, 2 without a terminal.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import math
import os
import sys
from typing import Any, TextIO

from hexa import clock
from hexa.cli.common import (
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
from hexa.teleop.drive import Driver
from hexa.teleop.keys import ESC_WAIT_S, KeyDecoder, cbreak

STATUS_EVERY_S = 0.1
"""Wall-clock seconds between status line updates."""


def register(subparsers: Any) -> None:
    parser: argparse.ArgumentParser = subparsers.add_parser(
        "teleop", help="drive the robot by hand (keyboard, gamepad)",
        description=__doc__.splitlines()[0] if __doc__ else None,
    )
    parser.add_argument("config", metavar="CONFIG", help="run configuration (YAML)")
    add_robot_arguments(parser)
    parser.add_argument(
        "--mark-time", action="store_true", help="step in place on a zero command (default: stop)"
    )
    parser.add_argument("--no-gamepad", action="store_true", help="ignore any gamepad")
    add_transport_argument(parser)
    add_live_arguments(parser)
    parser.set_defaults(func=run)


class StatusLine:
    """The driver's status line on a terminal, refreshed at most every 0.1 s of wall time."""

    def __init__(self, stream: TextIO, driver: Driver) -> None:
        self.stream = stream
        self.driver = driver
        self._next = 0.0
        self.shown = False

    def start(self, robot: Robot) -> None:
        robot.loop.add_listener(self.on_tick)
        self.stream.write("teleop: arrows/WASD move, Q/E turn, R/F height, space stop, "
                          "Esc stand down and exit\n")
        self.stream.flush()

    def on_tick(self, tick: Tick) -> None:
        wall = clock.wall()
        if wall < self._next:
            return
        self._next = wall + STATUS_EVERY_S
        self.stream.write("\r\x1b[K" + self.driver.status())
        self.stream.flush()
        self.shown = True

    def finish(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()


class KeyboardInput:
    """Key presses on ``fd`` (in cbreak mode) to the driver, read by the event loop."""

    def __init__(self, fd: int, driver: Driver) -> None:
        self.fd = fd
        self.driver = driver
        self.decoder = KeyDecoder()
        self._escape: asyncio.TimerHandle | None = None

    def readable(self) -> None:
        try:
            data = os.read(self.fd, 1024)
        except OSError:
            return
        if self._escape is not None:
            self._escape.cancel()
            self._escape = None
        self._press(self.decoder.feed(data))
        if self.decoder.pending_escape:
            loop = asyncio.get_running_loop()
            self._escape = loop.call_later(ESC_WAIT_S, self._flush)

    def _flush(self) -> None:
        self._escape = None
        self._press(self.decoder.flush())

    def _press(self, keys: list[str]) -> None:
        for key in keys:
            self.driver.press(key)


def run(args: argparse.Namespace) -> int:
    fd = sys.stdin.fileno() if sys.stdin is not None else -1
    keyboard = fd >= 0 and os.isatty(fd)
    gamepad = None
    if not args.no_gamepad:
        from hexa.teleop.gamepad import find_gamepad

        gamepad = find_gamepad()
    if not keyboard and gamepad is None:
        raise ConfigError("needs a terminal for the keys (or a gamepad plugged in)",
                          field="stdin")
    overrides = {"gait.zero_velocity": "mark_time" if args.mark_time else "stop",
                 **transport_overrides(args)}
    live = live_options(args)
    received: list[int] = []
    quit_by_key: list[bool] = []

    async def main(robot: Robot) -> RunSummary:
        task = asyncio.current_task()
        assert task is not None
        remove = stop_on_signals(robot, task, received)
        robot.set_velocity()  # standing still until told otherwise
        view = None
        if live is not None:
            from hexa.live import serve_live

            view = serve_live(robot, **live)  # type: ignore[arg-type]

        def on_quit() -> None:
            quit_by_key.append(True)
            robot.request_stop()

        driver = Driver(robot, on_quit=on_quit)
        status = StatusLine(sys.stderr, driver)
        loop = asyncio.get_running_loop()
        pad: asyncio.Task[None] | None = None
        with contextlib.ExitStack() as stack:
            if keyboard:
                stack.enter_context(cbreak(fd))
                reader = KeyboardInput(fd, driver)
                loop.add_reader(fd, reader.readable)
                stack.callback(loop.remove_reader, fd)
            if gamepad is not None:
                from hexa.teleop.gamepad import drive_with

                pad = loop.create_task(drive_with(gamepad, driver), name="teleop:gamepad")
            try:
                return await session(robot, WalkLimits(duration_s=math.inf),
                                     on_started=status.start)
            finally:
                if pad is not None:
                    pad.cancel()
                await driver.settle()
                remove()
                status.finish()
                if view is not None:
                    view.close()

    summary = run_robot(main, args.config, port=args.port, overrides=overrides,
                        telemetry=args.telemetry, realtime=True)
    print(json.dumps(summary.as_dict()) if args.json else summary_text(summary))
    if summary.reason in ("fault", "fell") and summary.message:
        print(f"hexa teleop: {summary.message}", file=sys.stderr)
    if received:
        return 128 + received[0]
    if summary.reason == "interrupted" and quit_by_key:
        return 0
    return {"done": 0, "interrupted": 130}.get(summary.reason, 1)
