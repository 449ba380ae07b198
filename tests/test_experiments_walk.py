"""Walking runs for Fig. 5, Table 1 and the sweep: a short walk's figures, and the reductions."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hexa.errors import ConfigError
from hexa.experiments import fig5, sweep, table1
from hexa.experiments.harness import configure, derive_seed, dumps, run_experiment
from hexa.experiments.walk import five_numbers, hexa_config, walk_run

# the open-loop tripod on flat ground for a few seconds: cheap, and enough for the plumbing
SHORT = {"hexa": {"gait.name": "tripod", "gait.t_con_ms": 10.0, "backend.sim.terrain.name": "flat"},
         "limits": {"duration_s": 3.0, "distance_m": 0.02}, "window_s": 1.0}


@pytest.fixture(scope="module")
def walked() -> dict[str, Any]:
    return walk_run(SHORT, 0)


def test_a_walk_reports_traverse_speed_and_imu_figures(walked: dict[str, Any]) -> None:
    assert walked["reason"] == "done" and walked["fell"] is False
    traverse = walked["traverse_time_s"]
    assert isinstance(traverse, float) and 0 < traverse < 3.0  # 2 cm reached
    assert walked["distance_m"] >= 0.02
    windows = walked["window_velocities_m_s"]
    assert isinstance(windows, list) and len(windows) == math.floor(traverse)
    assert all(v > 0 for v in windows)
    assert walked["imu_samples"] >= 400 * traverse - 10
    for key in ("roll_deg", "pitch_deg", "acc_z"):
        low, q1, med, q3, high = walked[key]
        assert low <= q1 <= med <= q3 <= high and low < 0 < high  # mean removed


def test_the_same_walk_twice_gives_the_same_figures(walked: dict[str, Any]) -> None:
    assert dumps(walk_run(SHORT, 0)) == dumps(walked)


def test_imu_figures_do_not_depend_on_when_the_ring_is_drained(walked: dict[str, Any]) -> None:
    # a 64-sample ring is drained at every 32nd sample, the default one once at the end
    small = walk_run({**SHORT, "hexa": {**SHORT["hexa"], "backend.sim.imu_buffer": 64}}, 0)
    assert dumps(small) == dumps(walked)


def test_table1_setup_is_the_shipped_rough_config() -> None:
    from hexa.config.loader import load_config

    shipped = load_config(Path(__file__).resolve().parent.parent / "config" / "sim-rough.yaml")
    for dotted, value in table1.ROUGH.items():
        if dotted.startswith("backend."):
            continue
        node: Any = shipped
        for part in dotted.split("."):
            node = getattr(node, part)
        assert node == value, dotted
    tuned = ({f"gait.{k}" for k in shipped.gait.model_fields_set}
             | {f"plugins.{k}" for k in shipped.plugins.model_fields_set})
    missing = tuned - {"gait.t_con_ms", "gait.t_des_s"} - set(table1.ROUGH)
    assert not missing, f"config/sim-rough.yaml sets {missing}, table1.ROUGH does not"


def test_seed_and_overrides_reach_the_config() -> None:
    cfg = hexa_config({"gait.t_des_s": 0.75, "backend.sim.terrain.name": "mockup"}, 42)
    assert (cfg.backend.sim.seed, cfg.seed, cfg.gait.t_des_s) == (42, 42, 0.75)
    with pytest.raises(ConfigError, match=r"gait\.t_con_ms"):
        hexa_config({"gait.t_con_ms": -1}, 0)


def test_five_numbers() -> None:
    assert five_numbers(np.arange(5.0)) == [0.0, 1.0, 2.0, 3.0, 4.0]


def test_table1_pairs_terrain_seeds_across_cells() -> None:
    config = configure("table1", runs=3)
    specs = table1.plan(config, 7)
    assert len(specs) == 12
    by_cell = [[s.seed for s in specs[i * 3:(i + 1) * 3]] for i in range(4)]
    assert by_cell[0] == by_cell[1] == by_cell[2] == by_cell[3]
    assert by_cell[0] == [derive_seed(7, i) for i in range(3)]
    assert {s.config["hexa"]["gait.name"] for s in specs} == {"adaptive"}
    assert {s.config["hexa"]["plugins.contact_detector"] for s in specs} == {"predictive"}
    assert all(s.config["calibrate"] == {"swings": 3} for s in specs)
    assert [specs[i * 3].config["hexa"]["gait.t_con_ms"] for i in range(4)] == [4, 48, 4, 48]


def test_table1_means_leave_out_falls_and_unfinished_traversals() -> None:
    config = {**configure("table1", runs=3), "cells": [[4, 0.5], [48, 1.0]]}

    def r(time: float | None, v: float, fell: bool = False) -> dict[str, Any]:
        return {"traverse_time_s": time, "velocity_m_s": v, "fell": fell, "reason": "done",
                "distance_m": 2.1, "roll_deg_std": 1.0, "pitch_deg_std": 1.0}

    results = [r(40.0, 0.05), r(50.0, 0.04), r(None, 0.01, fell=True),
               r(60.0, 0.03), r(None, 0.0), r(80.0, 0.02)]
    doc = table1.reduce(config, results)
    fast, slow = doc["cells"]
    assert (fast["traverse_time_s"], fast["fell"], fast["incomplete"]) == (45.0, 1, 0)
    assert fast["velocity_m_s"] == pytest.approx(0.045)
    assert (slow["traverse_time_s"], slow["fell"], slow["incomplete"]) == (70.0, 0, 1)
    assert doc["speedup"] == pytest.approx(70.0 / 45.0)


def test_fig5_and_sweep_plans_cover_their_cells() -> None:
    assert [(s.config["hexa"]["gait.t_con_ms"], s.config["hexa"]["gait.t_des_s"])
            for s in fig5.plan(fig5.DEFAULTS, 0)] == [(4, 0.5), (48, 0.5), (4, 1.0), (48, 1.0)]
    points = sweep.points({**sweep.DEFAULTS, "t_con_ms": [1, 64], "t_des_s": [0.25]})
    assert points == [("position-error", 1, 0.25), ("position-error", 64, 0.25),
                      ("predictive", 1, 0.25), ("predictive", 64, 0.25)]


def test_fig5_writes_cells_and_box_plots(tmp_path: Path) -> None:
    config = {**configure("fig5"), "cells": [[10, 0.5]], "gait_cycles": 1, "calibrate": None,
              "hexa": {"gait.name": "tripod", "backend.sim.terrain.name": "flat"}}
    _, doc = run_experiment("fig5", tmp_path, config=config)
    (cell,) = doc["cells"]
    assert (cell["t_con_ms"], cell["t_des_s"], cell["gait_cycles"]) == (10, 0.5, 1)
    assert all(len(cell[k]) == 5 for k in ("roll", "pitch", "acc_z"))
    assert (tmp_path / "fig5.png").is_file()


def test_calibrated_epsilon_follows_the_setup() -> None:
    from hexa.experiments.walk import calibrated_epsilon

    base = {"gait.name": "adaptive", "gait.params": {"order": "tripod"},
            "plugins.contact_detector": "position-error", "gait.t_des_s": 0.5}
    fast = calibrated_epsilon({**base, "gait.t_con_ms": 4, "backend.sim.seed": 1})
    slow = calibrated_epsilon({**base, "gait.t_con_ms": 48, "backend.sim.terrain.name": "mockup"})
    assert set(fast) == set(slow) == {"lf", "lm", "lr", "rf", "rm", "rr"}
    # longer interpolation steps lag further behind their set points: a larger ε (Fig. 4)
    assert min(slow.values()) > max(fast.values()) >= 3.0


def test_calibrate_margin_moves_every_threshold_by_the_margin() -> None:
    from hexa.experiments.walk import calibrated_epsilon

    setup = {"gait.name": "adaptive", "gait.params": {"order": "tripod"},
             "plugins.contact_detector": "predictive", "gait.t_des_s": 0.5, "gait.t_con_ms": 4}
    paper = calibrated_epsilon(setup)
    wider = calibrated_epsilon(setup, margin=4.0)
    assert wider == {leg: eps + 1.0 for leg, eps in paper.items()}
