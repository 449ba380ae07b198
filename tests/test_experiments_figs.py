"""Fig. 3 and Fig. 4 on the twin: the staircase is eq. 1's, and the rig shows the paper's trend."""

from __future__ import annotations

from pathlib import Path

import pytest

from hexa.config.robot import RobotDescription
from hexa.experiments import fig3, fig4
from hexa.experiments.harness import configure, run_experiment
from hexa.experiments.swing import swing_plan


def test_fig3_staircase_is_the_swing_down_interpolation_as_written(tmp_path: Path) -> None:
    _, doc = run_experiment("fig3", tmp_path, seed=0)
    assert doc["t_con_ms"] == [32, 96]
    assert doc["n_steps"] == [31, 10]  # round(1 s / t_con)
    robot = RobotDescription()
    for series, t_con in zip(doc["series"], (0.032, 0.096), strict=True):
        swing = swing_plan(robot, "lm", (700, 300), 512, 512, 1.0, t_con)
        assert series["set_point"] == [swing.set_point(k)[1] for k in range(1, swing.n_steps + 1)]
        gaps = {round(b - a, 9) for a, b in zip(series["t_s"], series["t_s"][1:], strict=False)}
        assert gaps == {t_con}  # one set point per control tick
        assert series["set_point"][-1] == 300
        # the servo follows: the last read is within one step of the set point before it
        assert abs(series["position"][-1] - series["set_point"][-2]) <= abs(series["step_ticks"])
    assert doc["step_ticks"][1] == pytest.approx(-40.0)  # 96 ms: 40-tick steps, thrice 32 ms's
    assert (tmp_path / "fig3.png").is_file()


def test_fig4_detection_delay_and_peak_error_grow_with_t_con(tmp_path: Path) -> None:
    config = {**configure("fig4", runs=1), "t_con_ms": [4, 48], "settle_s": 0.5}
    _, doc = run_experiment("fig4", tmp_path, config=config, seed=0)
    n = len(doc["t_con_ms"])
    assert len(doc["peak_error_ticks"]) == len(doc["detection_delay_s"]) == n == 2
    fast, slow = doc["per_run"]
    assert fast["free_swing_contact"] == slow["free_swing_contact"] == [False]
    # the foot meets the post about when the set point passes 500 ticks (0.5 s, plus lag)
    for run in (fast, slow):
        assert 0.45 < run["contact_s"][0] < 0.6
    assert all(d is not None and 0 < d < 0.1 for d in doc["detection_delay_s"])
    assert doc["detection_delay_s"][0] < doc["detection_delay_s"][1]
    assert doc["peak_error_ticks"][0] < doc["peak_error_ticks"][1]
    assert doc["epsilon_ticks"][0] < doc["epsilon_ticks"][1]  # longer steps, larger free error
    assert {p.name for p in tmp_path.glob("*.png")} == {"fig4.png", "fig4_summary.png"}


def test_fig4_spreads_the_post_over_the_jitter() -> None:
    assert fig4.offsets(1, 10) == [0]
    assert fig4.offsets(5, 10) == [-10, -5, 0, 5, 10]
    specs = fig4.plan({**fig4.DEFAULTS, "runs": 3, "t_con_ms": [4]}, 0)
    assert [s.config["post_offset_ticks"] for s in specs] == [-10, 0, 10]


def test_fig3_plan_has_one_run_per_t_con() -> None:
    specs = fig3.plan(fig3.DEFAULTS, 0)
    assert [s.config["t_con_ms"] for s in specs] == [32, 96]
