"""Fig. 5: how smoothly the trunk moves on flat ground, t_con {4, 48} ms × t_des {0.5, 1} s.

The adaptive tripod (Table 1's gait: :data:`hexa.experiments.table1.ROUGH`) walks 20 gait
cycles on the flat twin per cell; the trunk IMU (400 Hz)
gives roll, pitch and vertical specific force, each with its mean removed, summarised by five
numbers [min, q1, median, q3, max] and drawn as box plots as in the paper. Flat ground holds no
randomness, so one walk per cell says it all; the seed still goes into the run's config.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hexa.experiments.runner import Result, RunSpec
from hexa.experiments.table1 import ROUGH
from hexa.experiments.walk import walk_spec

NAME = "fig5"
DEFAULTS: dict[str, Any] = {
    "cells": [[4, 0.5], [48, 0.5], [4, 1.0], [48, 1.0]],
    "gait_cycles": 20,
    "calibrate": {"swings": 3},
    "hexa": {
        # Table 1's gait (config/sim-rough.yaml's), on flat ground
        **{k: v for k, v in ROUGH.items() if not k.startswith("backend.")},
        "backend.sim.terrain.name": "flat",
    },
}
SIGNALS = (("roll", "roll_deg", "roll [deg]"), ("pitch", "pitch_deg", "pitch [deg]"),
           ("acc_z", "acc_z", "vertical acceleration [m/s²]"))


def plan(config: dict[str, Any], seed: int) -> list[RunSpec]:
    return [
        walk_spec(
            {"hexa": {**config["hexa"], "gait.t_con_ms": t_con, "gait.t_des_s": t_des},
             "limits": {"gait_cycles": config["gait_cycles"]}, "calibrate": config["calibrate"]},
            seed, f"t_con={t_con}ms t_des={t_des}s",
        )
        for t_con, t_des in config["cells"]
    ]


def reduce(config: dict[str, Any], results: list[Result]) -> dict[str, Any]:
    cells = []
    for (t_con, t_des), r in zip(config["cells"], results, strict=True):
        cell: dict[str, Any] = {"t_con_ms": t_con, "t_des_s": t_des}
        for key, source, _ in SIGNALS:
            cell[key] = r[source]
            cell[f"{key}_std"] = r[f"{source}_std"]
        for key in ("gait_cycles", "foot_strikes", "fell", "reason", "walk_time_s",
                    "distance_m", "imu_samples", "epsilon_ticks", "contact"):
            cell[key] = r.get(key)
        cells.append(cell)
    return {"cells": cells}


def plot(doc: dict[str, Any], out_dir: Path) -> list[Path]:
    from hexa.experiments import plots

    cells = doc["cells"]
    fig, axes = plots.grid(1, 3, 12.0, 3.8)
    labels = [f"{c['t_con_ms']} ms\n{c['t_des_s']} s" for c in cells]
    colors = ["tab:blue" if c["t_con_ms"] == min(x["t_con_ms"] for x in cells) else "tab:red"
              for c in cells]
    for ax, (key, _, unit) in zip(axes[0], SIGNALS, strict=True):
        stats = [{"whislo": c[key][0], "q1": c[key][1], "med": c[key][2], "q3": c[key][3],
                  "whishi": c[key][4], "label": label} for c, label in zip(cells, labels,
                                                                            strict=True)]
        boxes = ax.bxp(stats, showfliers=False, patch_artist=True)
        for patch, color in zip(boxes["boxes"], colors, strict=True):
            patch.set_facecolor(color)
            patch.set_alpha(0.35)
        ax.set_ylabel(unit)
        ax.set_xlabel("t_con / t_des")
        ax.grid(True, axis="y", alpha=0.3)
        ax.tick_params(axis="x", labelsize=8)
    cycles = doc["config"]["gait_cycles"]
    fig.suptitle(f"Trunk IMU on flat ground, adaptive tripod, {cycles} gait cycles "
                 "(mean removed; whiskers min–max)")
    return [plots.save(fig, out_dir / "fig5.png")]
