"""Argument helpers shared by the command modules: id lists, baud rates, ports.

Values are taken as strings by argparse and checked here, so a bad value becomes one line
naming the option (a :class:`~hexa.errors.ConfigError`, exit code 2), not a usage dump.
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from typing import TextIO

from hexa.emulator.chain import parse_ids
from hexa.emulator.line import BAUD_TOLERANCE
from hexa.errors import ConfigError
from hexa.protocol.control_table import baud_from_register, register_from_baud

DEFAULT_BAUD = 1_000_000


def add_ids_argument(parser: argparse.ArgumentParser, default: str, help: str) -> None:
    parser.add_argument("--ids", default=default, metavar="IDS", help=f"{help} (default {default})")


def add_robot_arguments(parser: argparse.ArgumentParser) -> None:
    """``--port``, ``--telemetry`` and ``--json`` of the commands that drive a robot."""
    parser.add_argument(
        "--port", metavar="PATH", help="serial port of a real robot or `hexa emulate --world`"
    )
    parser.add_argument("--telemetry", metavar="FILE", help="record the run to this MCAP file")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON, last")


def add_baud_argument(
    parser: argparse.ArgumentParser, *, allow_all: bool = False, help: str | None = None
) -> None:
    either = " or all (every standard rate)" if allow_all else ""
    parser.add_argument(
        "--baud", default=str(DEFAULT_BAUD), metavar="BPS",
        help=help or f"line rate in bit/s{either} (default {DEFAULT_BAUD})",
    )


def id_list(text: str, option: str = "--ids") -> list[int]:
    """Ids named by ``text`` (``"1-18,20"``); :class:`ConfigError` naming ``option``."""
    try:
        return parse_ids(text)
    except ValueError as exc:
        raise ConfigError(str(exc), field=option) from None


def id_ranges(ids: list[int]) -> str:
    """The shortest ``"1-18,20"`` form of ascending ``ids``."""
    parts: list[str] = []
    start = prev = None
    for i in [*ids, None]:
        if i is not None and prev is not None and i == prev + 1:
            prev = i
            continue
        if start is not None:
            parts.append(str(start) if start == prev else f"{start}-{prev}")
        start = prev = i
    return ",".join(parts)


def bounded_number(
    text: str, option: str, low: float, high: float, *, what: str, whole: bool = False
) -> float:
    """A number within ``low..high`` (a whole one if ``whole``); :class:`ConfigError` naming
    ``option`` saying it is not ``what``, or out of range."""
    try:
        value = int(text) if whole else float(text)
    except ValueError:
        raise ConfigError(f"{text!r} is not {what}", field=option) from None
    if not low <= value <= high:
        raise ConfigError(f"{value:g} must lie in {low:g}..{high:g}", field=option)
    return value


def baud_rate(text: str, option: str = "--baud") -> int:
    """A positive baud rate; :class:`ConfigError` naming ``option``."""
    try:
        baud = int(text)
    except ValueError:
        raise ConfigError(f"{text!r} is not a baud rate in bit/s", field=option) from None
    if baud <= 0:
        raise ConfigError(f"{baud} must be positive", field=option)
    return baud


def ax_baud_rate(text: str, option: str = "--baud") -> int:
    """A baud rate an AX-12A can be set to (2 Mbps / (v + 1), within 3 %)."""
    baud = baud_rate(text, option)
    nearest = baud_from_register(register_from_baud(baud))
    if abs(nearest - baud) > BAUD_TOLERANCE * baud:
        raise ConfigError(
            f"{baud} is not an AX-12A rate (nearest {nearest}: 2000000 / (v + 1))", field=option
        )
    return baud


LOG_FORMATS = ("console", "json")


def add_log_arguments(parser: argparse.ArgumentParser) -> None:
    """``--log-level`` and ``--log-format`` on ``parser`` and every sub-command under it.

    The defaults are suppressed, so an option given at any level of ``hexa CMD SUB`` counts."""
    group = parser.add_argument_group("logging")
    group.add_argument(
        "--log-level", default=argparse.SUPPRESS, metavar="LEVEL",
        help="debug, info, warning or error (default warning); log lines go to stderr",
    )
    group.add_argument(
        "--log-format", default=argparse.SUPPRESS, choices=LOG_FORMATS,
        help="console (default on a terminal) or json (JSON lines, the default otherwise)",
    )
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in action.choices.values():
                add_log_arguments(child)


def configure_logging(args: argparse.Namespace) -> None:
    """Configure :mod:`hexa.log` from ``--log-level`` / ``--log-format`` (ConfigError naming
    ``--log-level`` for an unknown level)."""
    from hexa import log

    level = getattr(args, "log_level", "warning")
    try:
        log.level_number(level)
    except ValueError as exc:
        raise ConfigError(str(exc), field="--log-level") from None
    log.configure(level, fmt=getattr(args, "log_format", "auto"))


def add_live_arguments(parser: argparse.ArgumentParser) -> None:
    """``--live``, ``--live-port``, ``--live-host``, ``--live-control`` (see :mod:`hexa.live`)."""
    group = parser.add_argument_group("live view (Foxglove WebSocket)")
    group.add_argument("--live", action="store_true",
                       help="serve the run to Foxglove at ws://127.0.0.1:8765 (the twin in real "
                       "time)")
    group.add_argument("--live-port", default="8765", metavar="PORT",
                       help="port of the live view (default 8765; 0 picks a free one)")
    group.add_argument("--live-host", default=None, metavar="ADDR",
                       help="listen on ADDR instead of 127.0.0.1 (warned: others see the robot)")
    group.add_argument("--live-control", action="store_true",
                       help="let Foxglove clients publish, call services and set parameters")


def live_options(args: argparse.Namespace) -> dict[str, object] | None:
    """The live view's ``host``, ``port`` and ``control`` from the options, or ``None``
    without ``--live`` (a ``--live-*`` option alone is a usage error naming it)."""
    if not args.live:
        for option in ("live_host", "live_control"):
            if getattr(args, option):
                raise ConfigError("needs --live", field="--" + option.replace("_", "-"))
        return None
    from hexa.live import DEFAULT_HOST

    port = int(bounded_number(args.live_port, "--live-port", 0, 65535, what="a port",
                              whole=True))
    return {"host": args.live_host or DEFAULT_HOST, "port": port, "control": args.live_control}


TRANSPORTS_HELP = ("serial (default: the lean POSIX path where it exists, else "
                   "pyserial-asyncio), serial-posix or pyserial-asyncio")


def add_bus_wait_argument(parser: argparse.ArgumentParser, default: str | None) -> None:
    """``--bus-wait sleep|spin|hybrid`` (``bus.wait``, docs/performance.md)."""
    from typing import get_args

    from hexa.config.models import BusConfig

    parser.add_argument(
        "--bus-wait", choices=get_args(BusConfig.model_fields["wait"].annotation),
        default=default, metavar="MODE",
        help="how the bus awaits a reply: sleep (idle CPU ~0), spin (a busy core while a "
        "reply is due, the shortest round trip), hybrid (spin for the last 0.25 ms only)"
        + ("" if default is None else f"; default {default}"),
    )


def add_transport_argument(parser: argparse.ArgumentParser) -> None:
    """``--transport NAME``: which serial transport drives ``--port``."""
    parser.add_argument("--transport", default=None, metavar="NAME", help=TRANSPORTS_HELP)


def transport_overrides(args: argparse.Namespace) -> dict[str, object]:
    """The config override ``--transport`` stands for (none without it); ConfigError naming
    ``--transport`` for an unknown name."""
    if args.transport is None:
        return {}
    check_transport(args.transport)
    return {"backend.serial.transport": args.transport}


def check_transport(name: str) -> None:
    from hexa.transports.registry import available_transports

    known = available_transports()
    if name not in known:
        raise ConfigError(f"unknown transport {name!r}; available: {', '.join(known)}",
                          field="--transport")


class ProgressLine:
    """A progress line on stderr, only when stderr is a terminal: ``show(text)`` rewrites it
    (with the wall time since start), ``finish()`` ends it. Use as a context manager; a
    background thread keeps the elapsed time moving while nothing new is shown."""

    def __init__(self, command: str, stream: TextIO | None = None) -> None:
        self.command = command
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = self.stream.isatty()
        self.text = ""
        self._start = time.monotonic()
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None

    def show(self, text: str) -> None:
        self.text = text
        self._draw()

    def _draw(self) -> None:
        if not self.enabled:
            return
        elapsed = time.monotonic() - self._start
        with self._lock:
            self.stream.write(f"\r\x1b[Khexa {self.command}: {elapsed:5.0f} s  {self.text}")
            self.stream.flush()

    def _tick(self) -> None:
        while not self._stop.wait(0.5):
            self._draw()

    def __enter__(self) -> ProgressLine:
        if self.enabled:
            self._thread = threading.Thread(target=self._tick, daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.finish()

    def finish(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
            with self._lock:
                self.stream.write("\r\x1b[K")
                self.stream.flush()
