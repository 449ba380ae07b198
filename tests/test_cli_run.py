"""``hexa run`` on the twin: the JSON summary, option errors, telemetry, Ctrl-C."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hexa.cli.main import main
from hexa.telemetry.summary import summarize

ROOT = Path(__file__).resolve().parents[1]
FLAT = str(ROOT / "config" / "sim-flat.yaml")
KEYS = {"sim_time_s", "wall_time_s", "distance_m", "gait_cycles", "foot_strikes", "fell",
        "t_con_ms", "bus"}


def test_json_summary_is_printed_last(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    recording = tmp_path / "flat.mcap"
    code = main(["run", FLAT, "--duration", "2.4", "--json", "--telemetry", str(recording)])
    out = capsys.readouterr().out.strip().splitlines()
    summary = json.loads(out[-1])
    assert code == 0
    assert set(summary) >= KEYS
    assert set(summary["bus"]) >= {"transactions", "timeouts", "corrupt", "retries"}
    assert summary["reason"] == "done" and summary["fell"] is False
    assert summary["gait_cycles"] == 1 and summary["distance_m"] > 0.02
    assert summary["t_con_ms"] == pytest.approx(10.0)
    # the twin's contact truth: an open-loop tripod strikes nothing and misses nothing
    assert summary["contact"]["strikes"] == 0 and summary["contact"]["missed"] == 0
    assert summary["contact"]["swing_downs"] == 6
    recorded = summarize(recording)
    assert recorded["complete"] and recorded["events"]["RunStarted"] == 1
    assert recorded["events"]["RunStopped"] == 1


def test_human_summary(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", FLAT, "--duration", "1.2"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("tripod on sim: done") and "distance_m" in out
    assert "contact        0 true, 0 false, 0 missed" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--duration", "soon"], "--duration: 'soon' is not a number of seconds"),
        (["--duration", "-3"], "--duration: -3 must be positive"),
        (["--port", "/dev/hexa-no-such-port"], "/dev/hexa-no-such-port: cannot open"),
        (["--seed", "two"], "--seed: 'two' is not a whole number"),
        (["--seed", "-1"], "--seed: -1 must not be negative"),
        (["--seed", "2", "--port", "/dev/hexa-no-such-port"],
         "--seed: the terrain seed is the twin's; a run over --port has none"),
    ],
)
def test_user_errors_are_one_line_exit_2(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", FLAT, *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_seed_walks_the_twin_on_that_terrain_seed(capsys: pytest.CaptureFixture[str]) -> None:
    from hexa.runtime.runner import run, session

    rough = str(ROOT / "config" / "sim-rough.yaml")
    assert main(["run", rough, "--seed", "3", "--duration", "1.5", "--json"]) == 0
    by_option = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    by_config = run(session, rough, overrides={
        "backend.sim.seed": 3, "run.duration_s": 1.5, "run.distance_m": None,
        "run.gait_cycles": None}).as_dict()
    default = run(session, rough, overrides={
        "run.duration_s": 1.5, "run.distance_m": None, "run.gait_cycles": None}).as_dict()
    for summary in (by_option, by_config, default):
        del summary["wall_time_s"]
    assert by_option == by_config  # the twin's true pose and contacts on terrain seed 3
    assert by_option != default


def test_unknown_config_field_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("gait: {name: tripod, strid_m: 0.04}\n")
    assert main(["run", str(bad)]) == 2
    assert "gait.strid_m: unknown field" in capsys.readouterr().err


def test_ctrl_c_stops_after_the_step_and_stands_down(tmp_path: Path) -> None:
    recording = tmp_path / "run.mcap"  # created just before the signal handlers go in
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "hexa.cli.main", "run", FLAT, "--duration", "600", "--json",
         "--telemetry", str(recording)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT,
    )
    try:
        deadline = time.monotonic() + 60
        while not recording.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(1.0)  # walking by now
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["reason"] == "interrupted" and summary["fell"] is False
    assert summary["walk_time_s"] < 600
