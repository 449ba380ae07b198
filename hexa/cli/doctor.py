"""``hexa doctor --port PATH [--fix]``: check (and fix) what slows a real bus.

The FTDI USB latency timer, each servo's Return Delay Time and Status Return Level (see
:mod:`hexa.doctor`). Exit code 0 when nothing needs fixing (or everything was fixed), 1 when
something still does or a fix failed.
"""

from __future__ import annotations

import argparse
import asyncio
import json
from typing import Any

from hexa.cli.common import add_baud_argument, add_ids_argument, ax_baud_rate, id_list
from hexa.doctor import Check, diagnose
from hexa.errors import ConfigError

_BAD = {"needs-fix", "failed"}


def register(subparsers: Any) -> None:
    parser: argparse.ArgumentParser = subparsers.add_parser(
        "doctor", help="check (and fix) what slows a real bus",
        description=__doc__.splitlines()[0] if __doc__ else None,
    )
    parser.add_argument("--port", required=True, metavar="PATH", help="serial port")
    add_ids_argument(parser, "1-18", "servo ids to check")
    add_baud_argument(parser)
    parser.add_argument("--fix", action="store_true",
                        help="set latency timer 1 ms, Return Delay Time 0, and "
                             "Status Return Level (0 -> 1, or --status-return-level)")
    parser.add_argument("--status-return-level", type=int, choices=(1, 2), default=None,
                        help="level to set with --fix (default: leave 1 and 2 alone)")
    parser.add_argument("--json", action="store_true", help="print the checks as JSON")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.status_return_level is not None and not args.fix:
        raise ConfigError("only means something with --fix", field="--status-return-level")
    checks = asyncio.run(diagnose(
        args.port, ids=id_list(args.ids), baudrate=ax_baud_rate(args.baud), fix=args.fix,
        status_return_level=args.status_return_level,
    ))
    if args.json:
        print(json.dumps({"port": args.port, "fix": args.fix,
                          "checks": [c.as_dict() for c in checks]}, indent=2))
    else:
        print(format_checks(checks))
    return 1 if any(c.status in _BAD for c in checks) else 0


def format_checks(checks: list[Check]) -> str:
    """One aligned line per check, then a summary line."""
    lines = [f"{'check':<20} {'target':<12} {'status':<10} {'found':<12} {'wanted':<8} note"]
    for c in checks:
        lines.append(f"{c.check:<20} {c.target:<12} {c.status:<10} {c.found:<12} "
                     f"{c.wanted:<8} {c.detail}".rstrip())
    counts = {s: sum(c.status == s for c in checks)
              for s in ("ok", "fixed", "needs-fix", "failed", "n/a")}
    lines.append(", ".join(f"{n} {s}" for s, n in counts.items() if n))
    return "\n".join(lines)
