"""Where the adaptive tripod's sideways drift comes from, on the twin's truth, seed by seed.

Each run walks ``config/sim-rough.yaml`` through :func:`hexa.runtime.runner.session` (what
``hexa run`` does) on one terrain seed (``backend.sim.seed``), recording at every control tick
the twin's true trunk position and every foot's true position, and the gait's phases from its
events. A step runs from one body shift's end (:class:`~hexa.events.LevelingDone`) to the
next; its *stance legs* are the three that did not swing in it, down the whole step. The
trunk's displacement across the start heading in each step is split exactly into

- **slide**: the mean displacement of the stance feet on the ground — the stance tripod
  sliding as a whole, with the trunk on it;
- **legs**: the rest — the trunk moving relative to its stance feet (the commanded body shift,
  the servos' compliance, the trunk turning over its feet). This is all that any leg odometry
  can see that takes the stance feet as fixed, even with exact joint angles and an exact
  orientation (the identity ``trunk = slide + legs``, per step).

Both are summed over the walk and split by phase (``lift``: the swing-up; ``forward``;
``down``: settle and swing-down until all but one of the group have struck; ``wait``: the
group's last leg still searching, the others struck and held pressed; ``shift``: the body
shift), and the lift's share by which group lifts (and, in ``--json``, each stance foot's mean
slide in a lift and ``step_slide_sd_mm``, the spread of the slide from step to step). Beside
them:
``rise_left``, the mean slope of the ground under the stance feet across the track (∂h/∂y at
each stance foot at each step's start, feet on a block's edge left out; positive: the block
tops rise to the left, so a foot sliding down them slides right), and its correlation with
``lateral_m`` over the seeds. ``--mirror`` walks each seed's track mirrored (terrain
``mirror``). ``--set KEY=VALUE`` overrides a field of the config (a dotted key, a YAML value),
e.g. the twin's friction model, ``--set backend.sim.contact.cone=elliptic``. Each row also
gives the run's walk time, ``fell``, its ``contact`` truth (``--json``) and the CPU seconds of
the whole run (``cpu_s``). Runs one after the other (one CPU-heavy job).

Usage: ``.venv/bin/python benchmarks/track_drift.py [--seeds 0-9] [--mirror] [--set KEY=VALUE]
[--json FILE]``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from hexa.errors import ConfigError

CONFIG = Path(__file__).resolve().parent.parent / "config" / "sim-rough.yaml"
PHASES = {"swing_up": "lift", "swing_forward": "forward", "swing_down": "down"}
SLOPE_STEP_M = 0.001
"""Half the finite difference the ground's slope under a foot is taken over [m]."""
MAX_RISE = 0.3
"""A steeper difference straddles a block's edge (the tops tilt by at most 15°): skipped."""


def record(seed: int, config: Path = CONFIG, *, mirror: bool = False,
           overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Walk ``config`` on terrain ``seed`` (mirrored with ``mirror``, ``overrides`` on top);
    the run summary, the per-tick truth, the terrain's ``height_at`` and the run's CPU
    seconds."""
    from hexa.events import Event, LevelingDone, PhaseChange
    from hexa.runtime.robot import Robot
    from hexa.runtime.runner import run, session

    ticks: list[tuple[float, tuple[float, float], list[tuple[float, float]]]] = []
    marks: list[tuple[float, str, str | None]] = []
    start: dict[str, float] = {}

    async def main(robot: Robot) -> dict[str, Any]:
        world = robot.backend.twin.world  # type: ignore[union-attr]
        feet = list(world.rm.foot_geoms)

        def snap(tick: Any) -> None:
            xy = world.trunk_xy()
            ticks.append((tick.time, xy, [tuple(world.data.geom_xpos[g][:2]) for g in feet]))

        def tap(event: Event) -> None:
            if isinstance(event, PhaseChange):
                marks.append((event.time, event.phase, event.leg))
            elif isinstance(event, LevelingDone):
                marks.append((event.time, "leveled", None))

        def started(robot: Robot) -> None:
            start["heading"] = robot.heading()
            robot.loop.add_listener(snap)
            robot.context.events.add_tap(tap)

        summary = await session(robot, on_started=started)
        return {"legs": list(world.rm.legs), "summary": summary.as_dict(),
                "height_at": world.terrain.height_at}

    fields: dict[str, Any] = {**(overrides or {}), "backend.sim.seed": seed}
    if mirror:
        fields["backend.sim.terrain.params"] = {"mirror": True}
    cpu = time.process_time()
    out = run(main, config, overrides=fields)
    out.update(seed=seed, heading=start["heading"], ticks=ticks, marks=marks,
               cpu_s=time.process_time() - cpu)
    return out


def decompose(rec: dict[str, Any]) -> dict[str, Any]:
    """The slide / legs split of the recorded walk (module docstring), in metres."""
    legs: list[str] = rec["legs"]
    h = rec["heading"]
    across = np.array([-math.sin(h), math.cos(h)])
    t = np.array([row[0] for row in rec["ticks"]])
    trunk = np.array([row[1] for row in rec["ticks"]]) @ across
    xy = np.array([row[2] for row in rec["ticks"]])  # tick, leg, (x, y)
    feet = xy @ across  # tick, leg
    height_at = rec["height_at"]
    rises: list[float] = []
    marks = sorted(rec["marks"], key=lambda m: m[0])
    leveled = [m[0] for m in marks if m[1] == "leveled"]
    totals = {"trunk": 0.0, "slide": 0.0, "legs": 0.0}
    phases: dict[str, dict[str, float]] = {}
    lifts: dict[str, list[float]] = {}
    lift_feet: dict[str, list[float]] = {}
    step_slides: list[float] = []
    for a_t, b_t in itertools.pairwise(leveled):
        group = sorted({m[2] for m in marks if m[1] == "swing_up" and a_t <= m[0] < b_t
                        and m[2] is not None})
        stance = [i for i, leg in enumerate(legs) if leg not in group]
        a, b = np.searchsorted(t, [a_t, b_t])
        _add(totals, trunk, feet, stance, a, b)
        step_slides.append(float(np.mean(feet[b, stance] - feet[a, stance])))
        for i in stance:
            x, y = xy[a, i]
            dx, dy = across[0] * SLOPE_STEP_M, across[1] * SLOPE_STEP_M  # one step left
            rise = (height_at(x + dx, y + dy) - height_at(x - dx, y - dy)) / (2 * SLOPE_STEP_M)
            if abs(rise) <= MAX_RISE:  # not across a block's edge
                rises.append(rise)
        # the step's phases: lift from its start, then what the first leg of it entered
        bounds = [(a, "lift")]
        for name in ("swing_forward", "swing_down"):
            first = min((m[0] for m in marks if m[1] == name and a_t <= m[0] < b_t),
                        default=None)
            if first is not None:
                bounds.append((int(np.searchsorted(t, first)), PHASES[name]))
        ends = sorted(m[0] for m in marks if m[1] == "stance" and a_t <= m[0] < b_t)
        if len(ends) > 1:  # the group's last leg still searching, the others struck and held
            bounds.append((int(np.searchsorted(t, ends[-2])), "wait"))
        if ends:
            bounds.append((int(np.searchsorted(t, ends[-1])), "shift"))
        bounds.append((b, "end"))
        for (i, name), (j, _) in itertools.pairwise(bounds):
            _add(phases.setdefault(name, {"trunk": 0.0, "slide": 0.0, "legs": 0.0}),
                 trunk, feet, stance, i, j)
            if name == "lift":
                lifts.setdefault("+".join(group), []).append(float(trunk[j] - trunk[i]))
                for k in stance:
                    lift_feet.setdefault(legs[k], []).append(float(feet[j, k] - feet[i, k]))
    s = rec["summary"]
    return {
        "seed": rec["seed"], "reason": s["reason"], "distance_m": s["distance_m"],
        "lateral_m": s["lateral_m"], "yaw_deg": s["yaw_deg"], "steps": len(leveled) - 1,
        "walk_time_s": s["walk_time_s"], "fell": s["fell"], "contact": s.get("contact"),
        "cpu_s": round(rec["cpu_s"], 2),
        **{k: round(v, 4) for k, v in totals.items()},
        "phases": {p: {k: round(v, 4) for k, v in d.items()} for p, d in phases.items()},
        "lift_by_group_mm": {g: round(1000 * float(np.mean(v)), 2) for g, v in lifts.items()},
        "lift_slide_by_leg_mm": {leg: round(1000 * float(np.mean(v)), 2)
                                 for leg, v in lift_feet.items()},
        "rise_left": round(float(np.mean(rises)), 5),
        "step_slide_sd_mm": round(1000 * float(np.std(step_slides)), 2),
    }


def _add(acc: dict[str, float], trunk: Any, feet: Any, stance: list[int], i: int,
         j: int) -> None:
    moved = float(trunk[j] - trunk[i])
    slide = float(np.mean(feet[j, stance] - feet[i, stance]))
    acc["trunk"] += moved
    acc["slide"] += slide
    acc["legs"] += moved - slide


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-9", help="terrain seeds, e.g. 0-9 or 2,4,9")
    parser.add_argument("--mirror", action="store_true", help="walk each track mirrored")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a config field (dotted key, YAML value); repeatable")
    parser.add_argument("--json", type=Path, help="write the per-seed figures here")
    args = parser.parse_args()
    seeds = _seeds(args.seeds)
    overrides = _overrides(args.set, parser)
    rows = []
    print("seed  reason  lateral_m  across = slide + legs [cm]  lift slide  down slide  "
          "wait slide  rise_left  lift by group [mm]  walk [s]  CPU [s]")
    for seed in seeds:
        try:
            rec = record(seed, mirror=args.mirror, overrides=overrides)
        except ConfigError as exc:
            parser.error(str(exc))
        d = decompose(rec)
        rows.append(d)
        ph = d["phases"]
        groups = "  ".join(f"{g} {v:+.1f}" for g, v in sorted(d["lift_by_group_mm"].items()))
        print(f"{seed:4d}  {d['reason']:6s}  {d['lateral_m']:+.3f}     {100 * d['trunk']:+6.1f} = "
              f"{100 * d['slide']:+6.1f} + {100 * d['legs']:+5.1f}      "
              f"{100 * ph['lift']['slide']:+6.1f}      {100 * ph['down']['slide']:+6.1f}      "
              f"{100 * ph.get('wait', {}).get('slide', 0.0):+6.1f}    "
              f"{100 * d['rise_left']:+5.2f} %  {groups}  {d['walk_time_s']:6.1f}  "
              f"{d['cpu_s']:5.1f}", flush=True)
    if len(rows) > 2:
        r = np.corrcoef([d["rise_left"] for d in rows], [d["lateral_m"] for d in rows])[0, 1]
        print(f"correlation of rise_left with lateral_m over {len(rows)} seeds: {r:+.2f}")
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")


def _overrides(items: list[str], parser: argparse.ArgumentParser) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            parser.error(f"--set {item!r}: expected KEY=VALUE")
        out[key] = yaml.safe_load(value)
    return out


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return out


if __name__ == "__main__":
    main()
