"""Open-loop walking on the flat twin: speed, drift and the done-when checks of issue 4.

Runs what ``hexa run config/sim-flat.yaml --duration S --json`` runs, for the tripod, the
pentapod and turning in place, and prints one line per scenario; exits 1 if the tripod is
slower than 1 cm/s, any scenario falls, or turning in place does not turn left.

Usage: ``.venv/bin/python benchmarks/bench_walk.py [--seconds 30]``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from hexa.runtime import Robot, RunSummary, WalkLimits, run, session

FLAT = Path(__file__).resolve().parents[1] / "config" / "sim-flat.yaml"

SCENARIOS: dict[str, dict[str, Any]] = {
    "tripod": {},
    "pentapod": {"gait.name": "pentapod"},
    "turn-left": {"gait.stride_m": 0.0, "gait.turn_deg_per_cycle": 20.0},
    "sideways": {"gait.direction_deg": 90.0},
}


def walk(seconds: float, overrides: dict[str, Any]) -> RunSummary:
    async def main(robot: Robot) -> RunSummary:
        return await session(robot, WalkLimits(duration_s=seconds))

    return run(main, FLAT, overrides=overrides)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0, help="walking time per scenario")
    args = parser.parse_args()
    failed = []
    print(f"{'scenario':10} {'cm/s':>6} {'dist m':>7} {'lat m':>7} {'yaw deg':>8} {'cycles':>6} "
          f"{'fell':>5} {'t_con ms':>8} {'wall s':>6}")
    results = {}
    for name, overrides in SCENARIOS.items():
        s = walk(args.seconds, overrides)
        results[name] = s
        print(f"{name:10} {s.speed_cm_s:6.2f} {s.distance_m:7.3f} {s.lateral_m:7.3f} "
              f"{s.yaw_deg:8.1f} {s.gait_cycles:6d} {s.fell!s:>5} {s.t_con_ms or 0:8.3f} "
              f"{s.wall_time_s:6.1f}")
        if s.fell:
            failed.append(f"{name} fell")
    if results["tripod"].speed_cm_s < 1.0:
        failed.append("tripod slower than 1 cm/s")
    if results["turn-left"].yaw_deg <= 0:
        failed.append("turning in place did not turn left")
    for problem in failed:
        print("FAIL:", problem, file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
