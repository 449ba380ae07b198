"""The swing-down control step against the wire floor, tripod and pentapod (what
``hexa bench cycle`` runs), on a fresh wire-timed ``hexa emulate`` pty at return delay 0
(under SCHED_FIFO where permitted; ``--normal-emulator`` leaves it normally scheduled).

Usage: ``.venv/bin/python benchmarks/bench_cycle.py [--count 500] [--normal-emulator]``.
"""

from __future__ import annotations

import argparse
import json

from hexa.bench import bench_cycle, machine


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--count", type=int, default=500)
    parser.add_argument("--normal-emulator", action="store_true")
    args = parser.parse_args()
    for gait in ("tripod", "pentapod"):
        figures = bench_cycle(gait, count=args.count, realtime=not args.normal_emulator)
        print(json.dumps({**figures, "machine": machine()}))


if __name__ == "__main__":
    main()
