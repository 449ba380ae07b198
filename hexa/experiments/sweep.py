"""Beyond the paper: a t_con × t_des grid, with and without latency compensation.

Every grid point walks the adaptive tripod (Table 1's gait) for ``duration_s`` (flat ground by
default; ``hexa``
holds the dotted config overrides, e.g. :data:`hexa.experiments.table1.ROUGH` for the mockup)
with each contact detector of ``detectors`` — ``position-error`` (expected = the set point: no
compensation) and ``predictive`` (expected = a model of the servo fed the same set points with
the bus delays: the paper's earlier latency compensation). Drawn as heat maps per detector:
velocity (mean over 5 s windows) and stability (the spread of the trunk's attitude,
√(σ_roll² + σ_pitch²) from the IMU; falls and faults marked). The default grid runs in minutes;
``hexa experiment sweep --grid 1,2,4,8,16,32,64:0.25,0.5,0.75,1,1.5`` goes wide.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from hexa.experiments.runner import Result, RunSpec
from hexa.experiments.table1 import ROUGH
from hexa.experiments.walk import walk_spec

NAME = "sweep"
DEFAULTS: dict[str, Any] = {
    "t_con_ms": [4, 16, 48],
    "t_des_s": [0.5, 1.0],
    "detectors": ["position-error", "predictive"],
    "duration_s": 30.0,
    "window_s": 5.0,
    "calibrate": {"swings": 3},
    "hexa": {
        # Table 1's gait (config/sim-rough.yaml's), on flat ground
        **{k: v for k, v in ROUGH.items() if not k.startswith("backend.")},
        "backend.sim.terrain.name": "flat",
    },
}


def points(config: dict[str, Any]) -> list[tuple[str, float, float]]:
    """(detector, t_con ms, t_des s) of every run, in plan order."""
    return [(d, t_con, t_des) for d in config["detectors"] for t_des in config["t_des_s"]
            for t_con in config["t_con_ms"]]


def plan(config: dict[str, Any], seed: int) -> list[RunSpec]:
    return [
        walk_spec(
            {"hexa": {**config["hexa"], "gait.t_con_ms": t_con, "gait.t_des_s": t_des,
                      "plugins.contact_detector": detector},
             "limits": {"duration_s": config["duration_s"]}, "window_s": config["window_s"],
             "calibrate": config["calibrate"]},
            seed, f"{detector} t_con={t_con}ms t_des={t_des}s",
        )
        for detector, t_con, t_des in points(config)
    ]


def reduce(config: dict[str, Any], results: list[Result]) -> dict[str, Any]:
    grid = []
    for (detector, t_con, t_des), r in zip(points(config), results, strict=True):
        grid.append({
            "detector": detector, "t_con_ms": t_con, "t_des_s": t_des,
            "velocity_m_s": r["velocity_m_s"], "distance_m": r["distance_m"],
            "stability_deg": math.hypot(r["roll_deg_std"], r["pitch_deg_std"]),
            "fell": r["fell"], "reason": r["reason"], "foot_strikes": r["foot_strikes"],
            "contact": r.get("contact"),
        })
    return {"grid": grid}


def plot(doc: dict[str, Any], out_dir: Path) -> list[Path]:
    import numpy as np

    from hexa.experiments import plots

    config = doc["config"]
    t_cons, t_dess, detectors = config["t_con_ms"], config["t_des_s"], config["detectors"]
    fig, axes = plots.grid(len(detectors), 2, 10.0, 3.4 * len(detectors))
    limits = {key: (min(g[key] for g in doc["grid"]), max(g[key] for g in doc["grid"]))
              for key in ("velocity_m_s", "stability_deg")}
    for row, detector in enumerate(detectors):
        cells = {(g["t_con_ms"], g["t_des_s"]): g for g in doc["grid"]
                 if g["detector"] == detector}
        for col, (key, scale, unit, cmap) in enumerate((
            ("velocity_m_s", 100.0, "velocity [cm/s]", "viridis"),
            ("stability_deg", 1.0, "attitude spread [deg] (lower is steadier)", "magma_r"),
        )):
            ax = axes[row][col]
            values = np.array([[cells[(tc, td)][key] * scale for tc in t_cons] for td in t_dess])
            low, high = limits[key]
            image = ax.imshow(values, cmap=cmap, origin="lower", aspect="auto",
                              vmin=low * scale, vmax=high * scale)
            fig.colorbar(image, ax=ax, label=unit)
            for i, td in enumerate(t_dess):
                for j, tc in enumerate(t_cons):
                    cell = cells[(tc, td)]
                    mark = " ✕" if cell["fell"] else " !" if cell["reason"] != "done" else ""
                    ax.text(j, i, f"{values[i, j]:.2f}{mark}", ha="center", va="center",
                            fontsize=7, bbox={"facecolor": "white", "alpha": 0.7, "lw": 0})
            ax.set_xticks(range(len(t_cons)), [f"{t:g}" for t in t_cons])
            ax.set_yticks(range(len(t_dess)), [f"{t:g}" for t in t_dess])
            ax.set_xlabel("t_con [ms]")
            ax.set_ylabel("t_des [s]")
            ax.set_title(f"{detector}: {unit.split(' [')[0]}", fontsize=9)
    terrain = config["hexa"].get("backend.sim.terrain.name", "flat")
    fig.suptitle(f"Adaptive tripod on {terrain} ground, {config['duration_s']:g} s per point "
                 "(✕ fell, ! stopped by a fault)")
    return [plots.save(fig, out_dir / "sweep.png")]
