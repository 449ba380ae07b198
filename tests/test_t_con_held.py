"""t_con held on the serial path: the feasibility check counts every READ a tick carries (the
safety watchdog's too), a run says when the measured period does not fit t_con, and the
summary reports ``ticks`` beside ``overruns``. On the twin (virtual time): no timing flakes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from hexa.cli.main import main
from hexa.clock import DurationEstimate
from hexa.errors import ConfigError
from hexa.gaits.feasibility import check_t_con, step_budget
from hexa.runtime.period import period_held

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"


def _config(tmp_path: Path, name: str, **gait: object) -> str:
    """``config/NAME`` with its files made absolute and ``gait`` fields replaced."""
    data = yaml.safe_load((CONFIG / name).read_text())
    data["robot"] = str(CONFIG / data["robot"])
    if "calibration" in data:
        data["calibration"]["file"] = str(CONFIG / data["calibration"]["file"])
    data["gait"].update(gait)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return str(path)


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, dict, str]:
    code = main(["run", *argv, "--json"])
    out, err = capsys.readouterr()
    return code, json.loads(out.strip().splitlines()[-1]), err


def test_the_budget_counts_the_reads_a_tick_carries_for_others() -> None:
    # a tripod's swing-down step: SYNC WRITE of 9 set points 0.35 ms + 3 READs of 0.66 ms
    alone = check_t_con(0.004, n_written=9, n_reads=3, baudrate=1_000_000,
                        return_delay_s=500e-6)
    assert alone.total_s == pytest.approx(2.33e-3)
    shared = step_budget(9, 3, 1_000_000, 500e-6, other_reads=2)
    assert shared.total_s == pytest.approx(2.33e-3 + 2 * 0.66e-3)
    with pytest.raises(ConfigError, match=r"3 READs × 0.66 ms \+ 3 watchdog READs") as info:
        check_t_con(0.004, n_written=9, n_reads=3, baudrate=1_000_000, return_delay_s=500e-6,
                    other_reads=3)
    assert info.value.field == "gait.t_con_ms"


def test_the_adaptive_gait_refuses_a_t_con_the_watchdog_leaves_too_short(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # 2.5 ms holds the step's 2.33 ms alone, not beside the watchdog's liveness READ (0.66 ms)
    code, summary, _ = _run([_config(tmp_path, "sim-rough.yaml", t_con_ms=2.5),
                             "--duration", "1"], capsys)
    assert code == 1 and summary["reason"] == "fault"
    assert "watchdog READs" in summary["message"] and "2.5 ms is too short" in summary["message"]


def test_the_summary_counts_ticks_beside_overruns_and_says_t_con_held(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, summary, err = _run([str(CONFIG / "sim-flat.yaml"), "--duration", "1.2"], capsys)
    assert code == 0
    assert summary["ticks"] == pytest.approx(120, abs=2) and summary["overruns"] == 0
    assert summary["t_con_held"] is True and "t_con_not_held" not in err


def test_a_period_the_ticks_do_not_fit_is_said_early_and_in_the_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # 0.1 ms: a SYNC WRITE of one set point alone takes 0.13 ms on the wire (the watchdog's
    # liveness READs are spare: they do not overrun a tick, so the writes must)
    code, summary, err = _run([_config(tmp_path, "sim-flat.yaml", t_con_ms=0.1),
                               "--duration", "1.1"], capsys)
    assert code == 0
    assert summary["t_con_held"] is False
    assert summary["overruns"] > 0.01 * summary["ticks"] > 0
    assert "t_con_not_held" in err  # the warning early in the walk, saying where time goes
    assert "read_ms" in err and "host_ms" in err
    assert "hexa run: t_con not held" in err  # and with the summary


def test_period_held_is_the_issue_s_bar() -> None:
    assert period_held(0.004, 0.00408, 1000, 10) is True
    assert period_held(0.004, 0.00409, 1000, 0) is False
    assert period_held(0.004, 0.004, 1000, 11) is False
    assert period_held(0.004, None, 0, 0) is None


def test_a_duration_estimate_bounds_a_jittery_duration_above_its_mean() -> None:
    # what a tick plans a spare READ with: a steady READ is bounded by itself, a jittery one
    # by its mean plus four mean deviations, above most samples
    steady = DurationEstimate()
    assert steady.bound is None
    for _ in range(50):
        steady.add(0.8e-3)
    assert steady.bound == pytest.approx(0.8e-3)
    jittery = DurationEstimate()
    samples = [0.8e-3, 1.2e-3] * 50
    for s in samples:
        jittery.add(s)
    assert jittery.mean is not None and 0.8e-3 < jittery.mean < 1.2e-3
    assert jittery.bound is not None and jittery.bound > 1.2e-3
