"""Threshold calibration on the twin: free swings in the air, ε = median + 3, the file format."""

from __future__ import annotations

import statistics
from pathlib import Path

import pytest
import yaml

from hexa.calibration import Calibration, LegCalibration, calibrate, read_thresholds
from hexa.cli.main import main as hexa_main
from hexa.config import load_config
from hexa.errors import ConfigError
from hexa.runtime.robot import Robot
from hexa.runtime.runner import run

ROOT = Path(__file__).resolve().parent.parent
ROUGH = ROOT / "config" / "sim-rough.yaml"
FLAT = {"backend.sim.terrain": {"name": "flat"}, "calibration.file": None}


def test_epsilon_is_the_median_plus_three_ticks() -> None:
    cal = LegCalibration("lf", (1.0, 2.0, 2.0, 9.0))
    assert cal.median == 2.0
    assert cal.epsilon == 5.0
    assert LegCalibration("lf", (0.3, 0.4, 0.6)).epsilon == 3.5  # rounded to half a tick


def test_free_swings_never_touch_and_give_small_errors() -> None:
    async def main(robot: Robot) -> tuple[Calibration, bool]:
        result = await calibrate(robot, legs=["lf", "rr"], swings=1)
        world = robot.backend.twin.world  # type: ignore[union-attr]
        return result, world.fell

    result, fell = run(main, ROUGH, overrides=FLAT)
    assert not fell
    assert set(result.legs) == {"lf", "rr"}
    for cal in result.legs.values():
        assert len(cal.errors) > 50
        assert cal.epsilon == round(2 * (statistics.median(cal.errors) + 3)) / 2
        assert cal.epsilon < 8  # the predictive detector's free-swing error is a few ticks
    assert result.setup["detector"] == "predictive"


def test_hexa_calibrate_writes_a_file_the_config_loader_reads(tmp_path: Path) -> None:
    config = tmp_path / "rough.yaml"
    data = yaml.safe_load(ROUGH.read_text())
    data["robot"] = str(ROOT / "config" / "robot.yaml")
    data["backend"]["sim"]["terrain"] = {"name": "flat"}
    data["calibration"] = {"file": "thresholds.yaml"}  # does not exist yet
    config.write_text(yaml.safe_dump(data))
    code = hexa_main(["calibrate", str(config), "--leg", "lm", "--swings", "1"])
    assert code == 0
    thresholds = read_thresholds(tmp_path / "thresholds.yaml")
    assert set(thresholds) == {"lm"}
    loaded = load_config(config)
    assert loaded.calibration.epsilon("lm") == thresholds["lm"]
    assert loaded.calibration.epsilon("lf") == loaded.calibration.default_epsilon_ticks


def test_unknown_leg_and_bad_swings_name_the_option(capsys: pytest.CaptureFixture[str]) -> None:
    assert hexa_main(["calibrate", str(ROUGH), "--swings", "0"]) == 2
    assert "--swings" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="--leg"):
        from hexa.calibration import legs_argument

        legs_argument(["xx"], ["lf", "rf"])


def test_the_file_header_names_the_margin_used(tmp_path: Path) -> None:
    from hexa.calibration import write_thresholds

    cal = Calibration(setup={"margin_ticks": 4.0})
    cal.legs["lf"] = LegCalibration("lf", (0.5, 0.5), 4.0)
    text = write_thresholds(cal, tmp_path / "t.yaml").read_text()
    assert "median free-swing error + 4 ticks" in text.splitlines()[0]
    assert read_thresholds(tmp_path / "t.yaml") == {"lf": 4.5}
