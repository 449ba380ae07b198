"""Table 1: traverse time and velocity across the 2.1 m rough-terrain mockup, four cells.

The adaptive tripod crosses the seeded block track (``mockup``, trunk starting at its near end)
``runs`` times per cell, each traversal on another terrain seed — the same seeds in every cell,
so the cells compare on equal ground. Traverse time: until the trunk is 2.1 m along; velocity:
mean over 5 s windows, as the paper measured it; a traversal that falls (or faults, or runs
out of time) counts in ``fell`` (or ``incomplete``) and not in the means.
"""

from __future__ import annotations

import statistics
from pathlib import Path
from typing import Any

from hexa.experiments.harness import derive_seed
from hexa.experiments.runner import Result, RunSpec
from hexa.experiments.walk import walk_spec

NAME = "table1"
ROUGH: dict[str, Any] = {
    # the rough-terrain walk of config/sim-rough.yaml (its gait and plugins; t_con and t_des
    # are each cell's): tests/test_experiments_walk.py checks that the two agree
    "gait.name": "adaptive",
    "gait.stride_m": 0.085,
    "gait.body_height_m": 0.12,
    "gait.swing_height_m": 0.05,
    "gait.swing_up_s": 0.15,
    "gait.swing_forward_s": 0.15,
    "gait.leveling_s": 0.1,
    "gait.params": {"order": "tripod", "reads": ["femur"], "press_ticks": 4,
                    "search_depth_m": 0.045, "reach_depth_m": 0.08, "settle_s": 0.3,
                    "probe_m": 0.005, "search_again": True, "relift_m": 0.03},
    "plugins.contact_detector": "predictive",
    "plugins.leveler": "support-plane",
    "backend.sim.terrain.name": "mockup",
    "backend.sim.terrain.params": {"spawn_at": 0.0},
}
DEFAULTS: dict[str, Any] = {
    "runs": 10,
    # the paper's column order: (t_con ms, t_des s)
    "cells": [[4, 1.0], [48, 1.0], [4, 0.5], [48, 0.5]],
    "track_m": 2.1,
    "max_time_s": 300.0,  # the adaptive tripod needs ~50-130 s of sim time for the 2.1 m
    "window_s": 5.0,
    "calibrate": {"swings": 3},
    # the shipped walk's detector (the latency-compensated one), ε calibrated per cell the
    # paper's way; the sweep sets the paper's position-error detector beside it
    "hexa": dict(ROUGH),
}
PAPER = {  # (t_con ms, t_des s) -> (traverse time s, velocity cm/s), Table 1
    (4, 1.0): (58.6, 3.6), (48, 1.0): (62.3, 3.4), (4, 0.5): (47.3, 4.7), (48, 0.5): (83.1, 2.9),
}


def cell_overrides(config: dict[str, Any], t_con_ms: float, t_des_s: float) -> dict[str, Any]:
    """The dotted ``hexa`` overrides of one cell."""
    return {**config["hexa"], "gait.t_con_ms": t_con_ms, "gait.t_des_s": t_des_s}


def plan(config: dict[str, Any], seed: int) -> list[RunSpec]:
    limits = {"distance_m": config["track_m"], "duration_s": config["max_time_s"]}
    return [
        walk_spec(
            {"hexa": cell_overrides(config, t_con, t_des), "limits": limits,
             "window_s": config["window_s"], "calibrate": config["calibrate"]},
            derive_seed(seed, i),
            f"t_con={t_con}ms t_des={t_des}s traversal {i}",
        )
        for t_con, t_des in config["cells"]
        for i in range(int(config["runs"]))
    ]


def _mean(values: list[float]) -> float | None:
    return statistics.fmean(values) if values else None


def reduce(config: dict[str, Any], results: list[Result]) -> dict[str, Any]:
    runs = int(config["runs"])
    cells = []
    for c, (t_con, t_des) in enumerate(config["cells"]):
        group = results[c * runs:(c + 1) * runs]
        done = [r for r in group if r["traverse_time_s"] is not None and not r["fell"]]
        cells.append({
            "t_con_ms": t_con,
            "t_des_s": t_des,
            "runs": len(group),
            "traverse_time_s": _mean([r["traverse_time_s"] for r in done]),
            "velocity_m_s": _mean([r["velocity_m_s"] for r in done]),
            "fell": sum(bool(r["fell"]) for r in group),
            "incomplete": sum(not r["fell"] and r["traverse_time_s"] is None for r in group),
            "per_run": {k: [r.get(k) for r in group] for k in (
                "traverse_time_s", "velocity_m_s", "fell", "reason", "distance_m",
                "yaw_deg", "lateral_m", "roll_deg_std", "pitch_deg_std", "contact")},
            "epsilon_ticks": group[0].get("epsilon_ticks") if group else None,
        })
    return {"cells": cells, "speedup": _speedup(cells)}


def _speedup(cells: list[dict[str, Any]]) -> float | None:
    """Traverse time of (48 ms, 1 s) over (4 ms, 0.5 s): the paper's headline ≈ 1.3–1.4×."""
    by = {(c["t_con_ms"], c["t_des_s"]): c["traverse_time_s"] for c in cells}
    slow, fast = by.get((48, 1.0)), by.get((4, 0.5))
    return None if slow is None or fast is None else slow / fast


def plot(doc: dict[str, Any], out_dir: Path) -> list[Path]:
    from hexa.experiments import plots

    cells = doc["cells"]
    labels = [f"t_des {c['t_des_s']} s\nt_con {c['t_con_ms']} ms" for c in cells]
    paper = [PAPER.get((c["t_con_ms"], c["t_des_s"]), (None, None)) for c in cells]
    fig, axes = plots.grid(1, 2, 10.0, 3.8)
    x = list(range(len(cells)))
    for ax, key, scale, index, unit in (
        (axes[0][0], "traverse_time_s", 1.0, 0, "traverse time [s]"),
        (axes[0][1], "velocity_m_s", 100.0, 1, "velocity [cm/s]"),
    ):
        twin = [0.0 if c[key] is None else c[key] * scale for c in cells]
        ref = [0.0 if p[index] is None else p[index] for p in paper]
        ax.bar([i - 0.2 for i in x], twin, width=0.4, label="twin")
        ax.bar([i + 0.2 for i in x], ref, width=0.4, label="paper", color="tab:gray")
        for i, c in enumerate(cells):
            if c["fell"] or c["incomplete"]:
                ax.annotate(f"{c['fell']} fell, {c['incomplete']} incomplete", (i - 0.2, 0),
                            fontsize=7, rotation=90, va="bottom", ha="center")
        ax.set_xticks(x, labels, fontsize=8)
        ax.set_ylabel(unit)
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=8)
    runs = cells[0]["runs"] if cells else 0
    fig.suptitle(f"Crossing the 2.1 m mockup, adaptive tripod, {runs} traversals per cell")
    return [plots.save(fig, out_dir / "table1.png")]
