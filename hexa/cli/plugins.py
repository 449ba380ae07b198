"""``hexa plugins``: list each role's installed plugins and the distribution each comes from.

A plugin that fails to load is reported on stderr (naming it) and makes the exit code 1; the
others are still listed.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from hexa.plugins import PluginManager


def register(subparsers: Any) -> None:
    parser: argparse.ArgumentParser = subparsers.add_parser(
        "plugins", help="list installed plugins by role",
        description=__doc__.splitlines()[0] if __doc__ else None,
    )
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object: role -> [{name, dist}]")
    parser.add_argument("--block", action="append", default=[], metavar="NAME",
                        help="leave out a plugin (entry-point name) or one offering (role:name)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    pm = PluginManager(block=args.block, strict=False)
    listing = pm.listing()
    for failure in pm.failures:
        print(f"hexa plugins: error: {failure}", file=sys.stderr)
    if args.json:
        print(json.dumps(listing, indent=2))
    else:
        width = max((len(e["name"]) for entries in listing.values() for e in entries), default=4)
        for role, entries in listing.items():
            print(f"{role}:")
            if not entries:
                print("  (none installed)")
            for entry in entries:
                print(f"  {entry['name']:<{width}}  {entry['dist']}")
    return 1 if pm.failures else 0
