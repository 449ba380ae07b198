"""Where a Table 1 traversal's time and advance go, step by step, on the twin's truth.

Each run is one Table 1 walk (:data:`hexa.experiments.table1.ROUGH`, the cell's t_con and
t_des, ε calibrated the paper's way, the traversal's terrain seed) recording at every control
tick the twin's true trunk x/y and every foot's true position, and the gait's phases from its
events. A step runs from one body shift's end (:class:`~hexa.events.LevelingDone`) to the
next. Per step, averaged over the walk:

- durations: ``lift`` (swing-up), ``forward`` (swing-forward), ``settle`` (the wait before the
  group's first swing-down), ``down`` (from there to its last leg's stance: the other legs'
  waits, the swing-downs, second searches), ``shift`` (the body shift); ``long_downs``: the
  swing-downs a step that lasted over 1.25 t_des (a second search, a search to the bottom);
- the trunk's true advance along the start heading in each of those phases, and the mean
  along-track slide of the feet standing in it (the stance tripod; in the shift, all six);
- ``odometry``: the advance the gait's odometry counts (its trunk pose at each LevelingDone).

Usage: ``.venv/bin/python benchmarks/step_budget.py --cell 48,1.0 [--cell 4,1.0] [--runs 3]
[--set KEY=VALUE] [--json FILE]``. Runs one after the other (one CPU-heavy job).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

PHASES = ("lift", "forward", "settle", "down", "shift")


def record(t_con_ms: float, t_des_s: float, seed: int,
           extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """One Table 1 traversal of the cell on terrain ``seed`` with its per-tick truth."""
    from hexa.errors import HexaError
    from hexa.events import Event, FootStrike, LevelingDone, NoGround, PhaseChange
    from hexa.experiments.harness import derive_seed
    from hexa.experiments.table1 import DEFAULTS, cell_overrides
    from hexa.experiments.walk import calibrated_epsilon, hexa_config
    from hexa.runtime import Robot, run

    overrides = {**cell_overrides(DEFAULTS, t_con_ms, t_des_s), **(extra or {})}
    overrides["calibration.epsilon_ticks"] = calibrated_epsilon(overrides, 3)
    run_seed = derive_seed(0, seed)
    cfg = hexa_config(overrides, run_seed)
    rows: list[tuple[float, float, float, list[tuple[float, float, float]]]] = []
    marks: list[tuple[float, str, str | None, Any]] = []

    async def main(robot: Robot) -> dict[str, Any]:
        await robot.stand_up()
        world = robot.backend.twin.world  # type: ignore[union-attr]
        feet = list(world.rm.foot_geoms)

        def snap(tick: Any) -> None:
            x, y = world.trunk_xy()
            rows.append((tick.time, x, y,
                         [tuple(world.data.geom_xpos[g][:3]) for g in feet]))

        def tap(event: Event) -> None:
            if isinstance(event, PhaseChange):
                marks.append((event.time, event.phase, event.leg, None))
            elif isinstance(event, LevelingDone):
                marks.append((event.time, "leveled", None, event.pose))
            elif isinstance(event, FootStrike):
                marks.append((event.time, "strike", event.leg, None))
            elif isinstance(event, NoGround):
                marks.append((event.time, "noground", event.leg, None))

        heading = robot.heading()
        robot.loop.add_listener(snap)
        robot.context.events.add_tap(tap)
        reason = "done"
        try:
            await robot.walk(distance_m=2.1, duration_s=300.0)
        except HexaError as exc:  # a stall ends the traversal
            reason = f"fault: {exc}"
        return {"legs": list(world.rm.legs), "heading": heading, "reason": reason,
                "fell": robot.backend.fell(),
                "contact": None if robot.contact_truth is None
                else robot.contact_truth.summary().as_dict()}

    out: dict[str, Any] = run(main, cfg)
    out.update(rows=rows, marks=marks, t_con_s=t_con_ms / 1000.0, t_des_s=t_des_s,
               swing_forward_s=float(overrides["gait.swing_forward_s"]))
    return out


def budget(rec: dict[str, Any]) -> dict[str, Any]:
    """The per-step averages of the module docstring."""
    legs: list[str] = rec["legs"]
    h = rec["heading"]
    along = np.array([math.cos(h), math.sin(h)])
    t = np.array([r[0] for r in rec["rows"]])
    trunk = np.array([[r[1], r[2]] for r in rec["rows"]]) @ along
    feet = np.array([[f[:2] for f in r[3]] for r in rec["rows"]]) @ along  # tick, leg
    marks = sorted(rec["marks"], key=lambda m: m[0])
    leveled = [m for m in marks if m[1] == "leveled"]
    dur = {p: [] for p in PHASES}
    adv = {p: [] for p in PHASES}
    slide = {p: [] for p in PHASES}
    searches: list[int] = []
    odo: list[float] = []
    crossed = trunk - trunk[0] >= 2.1
    end_t = t[int(np.argmax(crossed))] if crossed.any() else t[-1]
    for a, b in itertools.pairwise(leveled):
        a_t, b_t = a[0], b[0]
        if b_t > end_t:
            break
        inside = [m for m in marks if a_t <= m[0] < b_t]
        group = sorted({m[2] for m in inside if m[1] == "swing_up"})
        if not group:
            continue
        stance = [i for i, leg in enumerate(legs) if leg not in group]
        fwd = min(m[0] for m in inside if m[1] == "swing_forward")
        fwd_end = fwd + round(rec["swing_forward_s"] / rec["t_con_s"]) * rec["t_con_s"]
        downs = [m[0] for m in inside if m[1] == "swing_down"]
        down = min(downs)
        stance_t = max(m[0] for m in inside if m[1] == "stance")
        started = {m[2]: m[0] for m in inside if m[1] == "swing_down"}
        searches.append(sum(1 for m in inside if m[1] == "stance" and m[2] in started
                            and m[0] - started[m[2]] > 1.25 * rec["t_des_s"]))
        cut = [a_t, fwd, fwd_end, down, stance_t, b_t]
        for p, (u, v) in zip(PHASES, itertools.pairwise(cut), strict=True):
            i, j = (int(x) for x in np.searchsorted(t, [u, v]))
            j = min(j, len(t) - 1)
            dur[p].append(v - u)
            adv[p].append(float(trunk[j] - trunk[i]))
            who = list(range(len(legs))) if p == "shift" else stance
            slide[p].append(float(np.mean(feet[j, who] - feet[i, who])))
        odo.append((b[3][0] - a[3][0]) * along[0] + (b[3][1] - a[3][1]) * along[1])
    n = len(odo)

    def mean(v: list[float], scale: float = 1.0) -> float:
        return round(scale * float(np.mean(v)), 2) if v else float("nan")

    return {
        "steps": n, "reason": rec["reason"], "fell": rec["fell"],
        "traverse_s": round(float(end_t - t[0]), 1) if crossed.any() else None,
        "step_s": mean([sum(dur[p][k] for p in PHASES) for k in range(n)]),
        "dur_ms": {p: mean(dur[p], 1000) for p in PHASES},
        "advance_mm": {p: mean(adv[p], 1000) for p in PHASES},
        "slide_mm": {p: mean(slide[p], 1000) for p in PHASES},
        "true_mm": mean([sum(adv[p][k] for p in PHASES) for k in range(n)], 1000),
        "odometry_mm": mean(odo, 1000),
        "long_downs": mean([float(s) for s in searches]),
        "contact": {k: (rec["contact"] or {}).get(k) for k in ("false", "missed")},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cell", action="append", default=[], help="t_con_ms,t_des_s")
    parser.add_argument("--runs", type=int, default=3, help="traversals 0..N-1 of the cell")
    parser.add_argument("--first", type=int, default=0, help="first traversal")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    extra = {}
    for item in args.set:
        key, _, value = item.partition("=")
        extra[key] = yaml.safe_load(value)
    out = []
    for cell in args.cell or ["48,1.0"]:
        t_con, t_des = (float(x) for x in cell.split(","))
        for i in range(args.first, args.first + args.runs):
            b = budget(record(t_con, t_des, i, extra))
            b.update(cell=cell, run=i)
            out.append(b)
            print(json.dumps(b), flush=True)
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
