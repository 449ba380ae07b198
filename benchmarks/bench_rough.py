"""The adaptive tripod against the open-loop tripod over the 2.1 m mock-up, seed by seed.

For each terrain seed (``backend.sim.seed``) both gaits walk ``config/sim-rough.yaml``'s run
(2.1 m along the start heading, or its time cap) on the twin from the same start: the adaptive
gait exactly as configured, the open-loop tripod with the same geometry and timing (swing-down
to the nominal ground, equilibrium leveler, no detector). Per run it reports whether the robot
fell (checked at every tick, before any stand-down), the distance made, the lateral offset and
yaw, how it ended, and the spread (standard deviation) of the trunk's roll and pitch sampled
every 10 ms while walking. Runs go to a process pool (``--jobs``, default 2 cores).

Usage: ``.venv/bin/python benchmarks/bench_rough.py [--seeds 10] [--jobs 2] [--json FILE]
[--plot FILE.png]``; ``--from FILE`` reports (and plots) a written ``--json`` without running.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

CONFIG = Path(__file__).resolve().parent.parent / "config" / "sim-rough.yaml"
OPEN_LOOP: dict[str, Any] = {
    "gait.name": "tripod", "gait.params": {}, "plugins.contact_detector": None,
    "plugins.leveler": None,
}
SAMPLE_EVERY_S = 0.01


def walk(job: tuple[str, int]) -> dict[str, Any]:
    """One run: ``job`` is (gait label, seed); returns its figures."""
    from hexa import clock
    from hexa.errors import HexaError
    from hexa.runtime.robot import Robot
    from hexa.runtime.runner import run

    label, seed = job
    overrides: dict[str, Any] = {"backend.sim.seed": seed}
    if label == "open-loop":
        overrides |= OPEN_LOOP
    wall = time.monotonic()

    async def main(robot: Robot) -> dict[str, Any]:
        await robot.stand_up()
        start = robot.backend.trunk_pose()
        assert start is not None
        rolls: list[float] = []
        pitches: list[float] = []
        state = {"fell": False, "next": 0.0}

        def sample(_: Any) -> None:
            now = clock.now()
            state["fell"] = state["fell"] or robot.backend.fell()
            if now >= state["next"]:
                state["next"] = now + SAMPLE_EVERY_S
                pose = robot.backend.trunk_pose()
                if pose is not None:
                    rolls.append(math.degrees(pose.roll))
                    pitches.append(math.degrees(pose.pitch))

        robot.loop.add_listener(sample)
        t0, reason = clock.now(), "done"
        try:
            await robot.walk()
        except HexaError as exc:
            reason = f"fault: {exc}"
        end = robot.backend.trunk_pose()
        assert end is not None
        dx, dy = end.x - start.x, end.y - start.y
        c, s = math.cos(start.yaw), math.sin(start.yaw)
        fell = bool(state["fell"] or robot.backend.fell())
        return {
            "gait": label, "seed": seed, "fell": fell,
            "reason": "fell" if fell and reason == "done" else reason,
            "distance_m": round(dx * c + dy * s, 3), "lateral_m": round(-dx * s + dy * c, 3),
            "yaw_deg": round(math.degrees(math.remainder(end.yaw - start.yaw, math.tau)), 1),
            "time_s": round(clock.now() - t0, 1), "cycles": robot.progress.cycles,
            "strikes": robot.progress.foot_strikes, "no_ground": robot.progress.no_ground,
            "roll_sd_deg": round(statistics.pstdev(rolls), 2) if rolls else None,
            "pitch_sd_deg": round(statistics.pstdev(pitches), 2) if pitches else None,
        }

    result = run(main, CONFIG, overrides=overrides)
    result["wall_s"] = round(time.monotonic() - wall, 1)
    return result


def crossed(r: dict[str, Any], distance: float) -> bool:
    return not r["fell"] and r["distance_m"] >= distance


def report(results: list[dict[str, Any]], distance: float) -> str:
    lines = [f"{'seed':>4} | {'gait':9} | {'fell':5} {'dist m':>6} {'lat m':>6} {'yaw':>6} "
             f"{'time s':>6} {'roll sd':>7} {'pitch sd':>8} | end"]
    for r in sorted(results, key=lambda r: (r["seed"], r["gait"])):
        lines.append(
            f"{r['seed']:>4} | {r['gait']:9} | {r['fell']!s:5} {r['distance_m']:6.2f} "
            f"{r['lateral_m']:6.2f} {r['yaw_deg']:6.1f} {r['time_s']:6.1f} "
            f"{r['roll_sd_deg'] or 0:7.2f} {r['pitch_sd_deg'] or 0:8.2f} | {r['reason'][:60]}"
        )
    for gait in ("adaptive", "open-loop"):
        rs = [r for r in results if r["gait"] == gait]
        if not rs:
            continue
        ok = sum(crossed(r, distance) for r in rs)
        falls = sum(r["fell"] for r in rs)
        roll = statistics.mean(r["roll_sd_deg"] or 0 for r in rs)
        pitch = statistics.mean(r["pitch_sd_deg"] or 0 for r in rs)
        lines.append(f"{gait}: {ok}/{len(rs)} reached {distance} m without falling, "
                     f"{falls} falls, mean roll sd {roll:.2f} deg, pitch sd {pitch:.2f} deg")
    return "\n".join(lines)


def plot(results: list[dict[str, Any]], distance: float, path: str) -> None:
    """Per seed: traverse time (hatched: did not reach ``distance`` or fell) and the trunk's
    roll and pitch spread, both gaits side by side."""
    from hexa.experiments.plots import grid, save

    fig, axes = grid(1, 3, 12.0, 3.6)
    seeds = sorted({r["seed"] for r in results})
    for i, gait in enumerate(("adaptive", "open-loop")):
        rs = {r["seed"]: r for r in results if r["gait"] == gait}
        if not rs:
            continue
        x = [s + (i - 0.5) * 0.4 for s in seeds if s in rs]
        runs = [rs[s] for s in seeds if s in rs]
        for ax, key, label in zip(axes[0], ("time_s", "roll_sd_deg", "pitch_sd_deg"),
                                  ("time [s]", "roll sd [deg]", "pitch sd [deg]"), strict=True):
            bars = ax.bar(x, [r[key] or 0 for r in runs], width=0.4, label=gait)
            for bar, r in zip(bars, runs, strict=True):
                if not crossed(r, distance):
                    bar.set_hatch("//")
            ax.set_xlabel("terrain seed")
            ax.set_ylabel(label)
            ax.set_xticks(seeds)
    axes[0][0].set_title(f"time to {distance} m (hatched: not reached)", fontsize=9)
    axes[0][1].set_title("trunk roll spread", fontsize=9)
    axes[0][2].set_title("trunk pitch spread", fontsize=9)
    axes[0][0].legend(fontsize=8)
    save(fig, Path(path))


def main() -> int:
    from hexa.config import load_config

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--gait", choices=("both", "adaptive", "open-loop"), default="both")
    parser.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    parser.add_argument("--plot", metavar="FILE", help="also draw the results as PNG")
    parser.add_argument("--from", dest="source", metavar="FILE", help="results of a --json run")
    args = parser.parse_args()
    distance = load_config(CONFIG).run.distance_m or 0.0
    if args.source:
        results = json.loads(Path(args.source).read_text("utf-8"))
        print(report(results, distance))
    else:
        labels = ("adaptive", "open-loop") if args.gait == "both" else (args.gait,)
        jobs = [(label, seed) for seed in range(args.seeds) for label in labels]
        start = time.monotonic()
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            results = list(pool.map(walk, jobs))
        print(report(results, distance))
        print(f"wall {time.monotonic() - start:.0f} s on {args.jobs} workers")
    if args.json and not args.source:
        Path(args.json).write_text(json.dumps(results, indent=1), "utf-8")
    if args.plot:
        plot(results, distance, args.plot)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
