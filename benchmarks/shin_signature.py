"""Where on the leg a strike's contact is, from the knee: the tibia against a free model of it.

Walks ``config/sim-rough.yaml`` across the mock-up (``hexa run``'s session, terrain seeds
``--seeds``) and, at every swing-down step, runs a free-shaft model of the swinging leg's tibia
(:func:`hexa.servo.free_shaft.free_shaft`, the predictive detector's law, fed the tibia's set
point staircase) beside the detector. At each strike it compares the tibia — the twin's shaft at
the instant the strike was decided (a measurement: the gait reads only the femur) — with that
model, in the foot-up direction (the joint angle's sign), and prints, per class of strike (true
on front / middle / hind legs, false), how far the tibia is *ahead* of its model, and how many
strikes of each class a rule "not a strike when the tibia is more than X ticks ahead" would
reject.

Usage: ``.venv/bin/python benchmarks/shin_signature.py [--seeds 0-9] [--set KEY=JSON ...]``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "config" / "sim-rough.yaml"
THRESHOLDS = (0.8, 1.0, 1.5)


def strikes(seed: int, overrides: dict[str, Any]) -> list[tuple[str, bool, float, int]]:
    """(leg, true, tibia ahead of its model [ticks], step) of every strike of one traversal."""
    from hexa import clock
    from hexa.events import FootStrike
    from hexa.gaits import SwingDown, SwingDownStep
    from hexa.runtime.robot import Robot
    from hexa.runtime.runner import run, session
    from hexa.servo.free_shaft import free_shaft

    async def main(robot: Robot) -> list[tuple[str, bool, float, int]]:
        detector: Any = robot.detector
        world = robot.backend.twin.world if robot.backend.twin is not None else None
        assert world is not None, "the twin's shafts are the measurement"
        begin, step = detector.begin, detector.step
        shafts: dict[str, Any] = {}
        seen: dict[tuple[str, float], tuple[float, int]] = {}
        models = robot.config.robot.servo_models()

        def on_begin(swing: SwingDown) -> None:
            begin(swing)
            sid = swing.servo_ids[2]
            shafts[swing.leg] = free_shaft(models.get(sid), round(swing.init[2]),
                                           detector.servo_params, dt=detector.dt,
                                           start=swing.start_time)

        def on_step(s: SwingDownStep) -> Any:
            strike = step(s)
            shaft = shafts[s.leg]
            shaft.command(int(s.set_points[2]), s.written_at if s.written_at else s.time)
            if strike is not None:
                now = clock.now()
                world.advance_to(now - robot.backend.t0)
                sid = s.swing.servo_ids[2]
                tibia = world.servo_state(world.rm.servo_ids.index(sid))[0]
                up = robot.config.robot.leg(s.leg).joint("tibia").direction
                seen[(s.leg, strike.time)] = (up * (tibia - shaft.position_at(now)), s.k)
            return strike

        detector.begin, detector.step = on_begin, on_step
        events = robot.events.subscribe(FootStrike, maxsize=1_000_000)
        await session(robot)
        out = []
        for e in events.drain():
            if isinstance(e, FootStrike) and e.truth is not None:
                ahead, k = seen[(e.leg, e.time)]
                out.append((e.leg, e.truth.true, ahead, k))
        return out

    result: list[tuple[str, bool, float, int]] = run(
        main, CONFIG, overrides={"backend.sim.seed": seed, **overrides})
    return result


def quantiles(values: list[float]) -> str:
    v = sorted(values)
    if not v:
        return "-"
    q = [v[min(len(v) - 1, int(p * len(v)))] for p in (0.05, 0.5, 0.9, 0.95)]
    return (f"n {len(v):4d}  q05 {q[0]:+6.2f}  median {q[1]:+6.2f}  q90 {q[2]:+6.2f}  "
            f"q95 {q[3]:+6.2f}  max {v[-1]:+6.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-9", help="terrain seeds, e.g. 0-9 or 0,3,5")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=JSON")
    args = parser.parse_args()
    if "-" in args.seeds:
        a, b = args.seeds.split("-")
        seeds = list(range(int(a), int(b) + 1))
    else:
        seeds = [int(x) for x in args.seeds.split(",")]
    overrides = {k: json.loads(v) for k, v in (s.split("=", 1) for s in args.set)}
    rows = [row for seed in seeds for row in strikes(seed, overrides)]
    classes = {
        "true, front legs": [r for r in rows if r[1] and r[0][1] == "f"],
        "true, middle legs": [r for r in rows if r[1] and r[0][1] == "m"],
        "true, hind legs": [r for r in rows if r[1] and r[0][1] == "r"],
        "false": [r for r in rows if not r[1]],
    }
    print(f"seeds {args.seeds}: the tibia ahead of its free model at the strike "
          "(foot-up direction, ticks)")
    for name, group in classes.items():
        print(f"  {name:18s} {quantiles([r[2] for r in group])}")
    true = [r for r in rows if r[1]]
    false = classes["false"]
    for x in THRESHOLDS:
        late = sum(1 for r in true if r[2] > x and r[3] >= 40)
        print(f"  not a strike above {x:.1f}: true {sum(r[2] > x for r in true)} of "
              f"{len(true)} (from step 40 on: {late}), false {sum(r[2] > x for r in false)} "
              f"of {len(false)}")


if __name__ == "__main__":
    main()
