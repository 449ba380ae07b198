"""``hexa render RECORDING --out FILE.gif|.mp4``: pictures of a recorded twin run.

Replays the run's ``/twin/qpos`` in MuJoCo offscreen (EGL) through a camera following the trunk.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any


def register(subparsers: Any) -> None:
    parser: argparse.ArgumentParser = subparsers.add_parser(
        "render", help="render a recorded twin run to a GIF or MP4",
        description=__doc__.splitlines()[0] if __doc__ else None,
    )
    parser.add_argument("recording", metavar="RECORDING", help="MCAP file of a twin run")
    parser.add_argument("--out", required=True, metavar="FILE", help="FILE.gif or FILE.mp4")
    parser.add_argument("--fps", type=float, default=30.0, metavar="N", help="frames/s (30)")
    parser.add_argument("--width", type=int, default=640, metavar="W", help="pixels (640)")
    parser.add_argument("--height", type=int, default=480, metavar="H", help="pixels (480)")
    parser.add_argument("--speed", type=float, default=1.0, metavar="X",
                        help="playback speed: recorded seconds per video second (1)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco
    from hexa.render import View, render

    view = View(width=args.width, height=args.height, fps=args.fps, speed=args.speed)
    count = render(args.recording, args.out, view)
    print(args.out)
    print(f"hexa render: {count} frames", file=sys.stderr)
    return 0
