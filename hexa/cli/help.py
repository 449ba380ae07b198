"""What ``hexa --help`` and ``hexa COMMAND --help`` say: plain text for the user, each command
with an example line, in the order a user meets them."""

from __future__ import annotations

import argparse
import re
from typing import Any

DESCRIPTION = (
    "hexa walks legged robots built from Dynamixel servos: the paper's adaptive gait, a byte-"
    "level servo emulator and a MuJoCo twin (the default robot), or your robot on a serial port."
)
ORDER = ["run", "emulate", "scan", "servo", "calibrate", "teleop", "telemetry", "render",
         "export", "experiment", "bench", "doctor", "plugins"]
"""Commands in the order a user meets them (others follow in registration order)."""
EXAMPLES = {
    "run": "hexa run config/sim-flat.yaml --telemetry run.mcap",
    "emulate": "hexa emulate --link /tmp/hexa-bus --ids 1-18",
    "scan": "hexa scan --port /dev/ttyUSB0 --ids 1-20",
    "servo": "hexa servo info --port /dev/ttyUSB0 --id 1",
    "calibrate": "hexa calibrate config/sim-flat.yaml --out calibration.yaml",
    "teleop": "hexa teleop config/sim-flat.yaml",
    "telemetry": "hexa telemetry run.mcap",
    "render": "hexa render run.mcap --out run.gif",
    "export": "hexa export urdf config/sim-flat.yaml --out hexapod.urdf",
    "experiment": "hexa experiment fig4 --out results/",
    "bench": "hexa bench sim",
    "doctor": "hexa doctor --port /dev/ttyUSB0",
    "plugins": "hexa plugins",
}
EPILOG = ("Every command takes --log-level and --log-format; `hexa COMMAND --help` tells more. "
          "Documentation: README.md and docs/.")

_ROLE = re.compile(r":[a-z]+:`~?([^`]+)`")
_LITERAL = re.compile(r"``([^`]+)``")


def plain(text: str | None) -> str | None:
    """``text`` without reStructuredText markup (``literal``, :role:`target`)."""
    if text is None:
        return None
    text = _ROLE.sub(lambda m: m.group(1).rsplit(".", 1)[-1], text)
    return _LITERAL.sub(r"\1", text)


class Formatter(argparse.HelpFormatter):
    """argparse's formatter with the help column close to the command names, keeping the line
    breaks of help texts and the example lines whole."""

    def __init__(self, prog: str, indent_increment: int = 2, max_help_position: int = 16,
                 width: int | None = None) -> None:
        super().__init__(prog, indent_increment, max_help_position, width)

    def _split_lines(self, text: str, width: int) -> list[str]:
        lines: list[str] = []
        for part in text.splitlines():
            if part.startswith("  hexa "):
                lines.append(part)  # an example: copy-pasteable as one line
            else:
                lines += super()._split_lines(part, width) or [""]
        return lines


class Commands:
    """What a command module's ``register`` receives: the sub-command registry, adding each
    command's example line to its help and its own ``--help``, its description without
    markup."""

    def __init__(self, subparsers: Any) -> None:
        self._subparsers = subparsers

    def add_parser(self, name: str, **kwargs: Any) -> argparse.ArgumentParser:
        example = EXAMPLES.get(name)
        if example is not None:
            if "help" in kwargs:
                kwargs["help"] = f"{kwargs['help']}\n  {example}"
            kwargs.setdefault("epilog", f"example: {example}")
        kwargs["description"] = plain(kwargs.get("description"))
        kwargs.setdefault("formatter_class", Formatter)
        parser: argparse.ArgumentParser = self._subparsers.add_parser(name, **kwargs)
        return parser

    def __getattr__(self, name: str) -> Any:
        return getattr(self._subparsers, name)


def ordered(commands: list[str]) -> list[str]:
    """``commands`` in :data:`ORDER`, the unknown ones after, as given."""
    known = [c for c in ORDER if c in commands]
    return known + [c for c in commands if c not in known]
