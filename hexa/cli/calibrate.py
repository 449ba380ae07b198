"""``hexa calibrate CONFIG [--out FILE] [--port PATH]``: contact thresholds from free swings.

Stands the robot up (the twin by default, or a real robot / ``hexa emulate --world`` on
``--port``), swings each leg down in the air as the config's gait would, with the others
supporting, and sets ε = median free-swing error + 3 ticks per leg (:mod:`hexa.calibration`;
``--margin`` changes the 3).
The thresholds go to ``--out``, else to the file the config's ``calibration.file`` names (which
need not exist yet), else ``calibration.yaml``; ``--json`` prints the result on stdout.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from hexa.cli.common import (
    ProgressLine,
    add_transport_argument,
    bounded_number,
    transport_overrides,
)


def register(subparsers: Any) -> None:
    parser: argparse.ArgumentParser = subparsers.add_parser(
        "calibrate", help="measure contact thresholds (eps per leg) from free swings",
        description=__doc__.splitlines()[0] if __doc__ else None,
    )
    parser.add_argument("config", metavar="CONFIG", help="run configuration (YAML)")
    parser.add_argument("--out", metavar="FILE", help="thresholds file to write")
    parser.add_argument(
        "--port", metavar="PATH", help="serial port of a real robot or `hexa emulate --world`"
    )
    parser.add_argument("--leg", action="append", metavar="LEG", help="only this leg (repeat)")
    parser.add_argument(
        "--swings", default="3", metavar="N", help="free swings per leg (default 3)"
    )
    parser.add_argument(
        "--margin", default="3", metavar="MARGIN",
        help="eps = median free-swing error + MARGIN, in the detector's unit (default 3 "
        "ticks, the paper's rule; mA for present-current)",
    )
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    add_transport_argument(parser)
    parser.set_defaults(func=run)


def _configured_file(config_path: Path) -> Path | None:
    """``calibration.file`` of the YAML at ``config_path``, relative to it (read raw: the file
    may not exist yet, which the config loader would refuse)."""
    from hexa.config.loader import read_yaml

    data = read_yaml(config_path)
    section = data.get("calibration") if isinstance(data, dict) else None
    name = section.get("file") if isinstance(section, dict) else None
    return config_path.parent / name if isinstance(name, str) else None


def run(args: argparse.Namespace) -> int:
    from hexa.calibration import Calibration, calibrate, legs_argument, write_thresholds
    from hexa.runtime.robot import Robot
    from hexa.runtime.runner import run as run_robot

    config_path = Path(args.config)
    swings = int(bounded_number(args.swings, "--swings", 1, 100, what="a whole number",
                                whole=True))
    margin = bounded_number(args.margin, "--margin", 0, 1000, what="a number")
    out = Path(args.out) if args.out else _configured_file(config_path) or Path("calibration.yaml")
    overrides = {"calibration.file": None, **transport_overrides(args)}

    progress = ProgressLine("calibrate")

    def on_swing(leg: str, done: int, total: int) -> None:
        progress.show(f"leg {leg}, swing {done} of {total}")

    async def main(robot: Robot) -> Calibration:
        legs = legs_argument(args.leg, robot.joints.legs)
        with progress:
            result = await calibrate(robot, legs=legs, swings=swings, margin=margin,
                                     on_swing=on_swing)
        await robot.stand_down()
        await robot.torque_off()
        return result

    result = run_robot(main, config_path, port=args.port, overrides=overrides)
    path = write_thresholds(result, out)
    if args.json:
        print(json.dumps({**result.as_dict(), "file": str(path)}))
    else:
        unit = result.setup.get("unit", "ticks")
        for leg, cal in result.legs.items():
            print(f"{leg}: eps {cal.epsilon:5.1f} {unit} (median {cal.median:.1f}, "
                  f"max {max(cal.errors):.1f}, {len(cal.errors)} steps)")
        print(f"wrote {path}")
    return 0
