"""``hexa telemetry FILE``: summarize a recording (duration, channels, events, bus, distance).

Reads files a crash left without a footer too, and says so.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from hexa.telemetry.summary import format_summary, summarize


def register(subparsers: Any) -> None:
    parser: argparse.ArgumentParser = subparsers.add_parser(
        "telemetry", help="summarize an MCAP recording of a run",
        description=__doc__.splitlines()[0] if __doc__ else None,
    )
    parser.add_argument("file", metavar="FILE", help="MCAP file written by hexa run")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    summary = summarize(args.file)
    print(json.dumps(summary, indent=2) if args.json else format_summary(summary))
    return 0
