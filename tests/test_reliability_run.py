"""Run-level fault × expected behaviour on the twin (config/sim-flat.yaml's robot and terrain).

| fault during a walk               | expected                                                   |
|-----------------------------------|------------------------------------------------------------|
| corrupt 2 % + drop 1 % (tripod)   | 20 s walked, no fall, retries counted in --json's bus      |
| same, adaptive tripod             | the same (20 s: opt-in, HEXA_LONG_TESTS=1; 4 s by default) |
| servo 5 silent from 5 s           | SafeStop ≤ 100 ms sim time naming servo 5 (lm.femur), trunk |
|                                   | lowered as far as reachable, torque off, recording complete |
| servo 5 overloaded from 3 s       | SafeStop naming servo 5 and OVERLOAD, stood down, torque off |
| SIGTERM / SIGINT                  | safe stop, exit 143 / 130, recording complete              |

The silent and overloaded cases run hexa.runtime.safety (Watchdog, walk_safely, safe_stop) in a
session of their own; the ``hexa run`` versions of them check the command line.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from hexa import clock
from hexa.cli.main import main
from hexa.errors import HexaError, SafeStop
from hexa.events import Fault
from hexa.runtime.robot import Robot
from hexa.runtime.runner import run
from hexa.runtime.safety import SafeStopReport, safe_stop, walk_safely
from hexa.telemetry.summary import summarize

ROOT = Path(__file__).resolve().parents[1]
LONG = os.environ.get("HEXA_LONG_TESTS") == "1"


def config(tmp_path: Path, faults: str, gait: str = "tripod", t_con_ms: float = 10.0) -> Path:
    path = tmp_path / "run.yaml"
    path.write_text(
        f"robot: {ROOT / 'config' / 'robot.yaml'}\n"
        "backend: {kind: sim, sim: {terrain: {name: flat}, seed: 0}}\n"
        f"gait: {{name: {gait}, t_con_ms: {t_con_ms}}}\n"
        "run: {duration_s: 20.0}\n"
        f"faults: {faults}\n"
        "seed: 1\n"
    )
    return path


def hexa_json(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, dict[str, object]]:
    code = main(list(args))
    out = capsys.readouterr().out.strip().splitlines()
    return code, json.loads(out[-1])


@pytest.mark.parametrize(
    ("gait", "t_con_ms", "duration"),
    [("tripod", 10.0, "20"), ("adaptive", 4.0, "20" if LONG else "4")],
)
def test_transient_faults_are_retried_and_the_walk_goes_on(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], gait: str, t_con_ms: float, duration: str
) -> None:
    path = config(tmp_path, "{corrupt_rate: 0.02, drop_rate: 0.01}", gait, t_con_ms)
    code, summary = hexa_json(capsys, "run", str(path), "--duration", duration, "--json")
    bus = summary["bus"]
    assert isinstance(bus, dict)
    assert code == 0 and summary["reason"] == "done" and summary["fell"] is False
    # the walk ends at a step boundary past the limit, measured to within one control tick
    assert float(str(summary["walk_time_s"])) >= float(duration) - t_con_ms / 1e3
    assert isinstance(summary["distance_m"], float) and summary["distance_m"] > 0.01
    assert bus["retries"] > 0 and bus["failures"] == 0
    assert bus["retries"] == bus["timeouts"] + bus["corrupt"]


@dataclass
class Stopped:
    fault_at: float
    report: SafeStopReport
    faults: list[Fault]
    z_standing: float
    z_after: float
    torque: list[int]
    other_goals_held: bool


async def walk_until_fault(robot: Robot) -> Stopped:
    """Stand up, walk under the watchdog, and on a fault stop the robot safely."""
    faults = robot.events.subscribe(Fault)
    await robot.stand_up()
    twin = robot.backend.twin
    assert twin is not None
    z_standing = float(twin.world.trunk_position()[2])
    try:
        await walk_safely(robot, duration_s=10.0)
    except HexaError as exc:
        fault_at = clock.now()
        sid = getattr(exc, "servo_id", None)
        goals = {s.id: s.get("GOAL_POSITION") for s in twin.servos}
        with contextlib.suppress(HexaError):
            await robot.stop_gait(now=True)
        held = goals == {s.id: s.get("GOAL_POSITION") for s in twin.servos}
        if robot.loop.failure() is not None:
            report = await safe_stop(robot, exc)
        else:  # the loop still runs: the normal stand-down, then torque off
            await robot.stand_down()
            await robot.torque_off()
            report = SafeStopReport(f"safe stop: {exc}", 0.0, True)
        await asyncio.sleep(0.3)
        return Stopped(
            fault_at, report, faults.drain(), z_standing,
            float(twin.world.trunk_position()[2]),
            [s.get("TORQUE_ENABLE") for s in twin.servos], held and sid is not None,
        )
    raise AssertionError("the walk ended without a fault")


def test_a_silent_servo_stops_the_run_safely_within_100_ms(tmp_path: Path) -> None:
    recording = tmp_path / "silent.mcap"
    path = config(tmp_path, "{silence: [{id: 5, at_s: 5.0}]}")
    stopped = run(walk_until_fault, path, telemetry=recording)
    persistent = [f for f in stopped.faults if f.persistent]
    assert len(persistent) == 1 and persistent[0].servo_id == 5 and persistent[0].leg == "lm"
    assert 5.0 < stopped.fault_at < 5.1
    assert stopped.report.message.startswith("safe stop: servo 5 (lm.femur): ")
    assert "no status packet" in stopped.report.message
    assert stopped.other_goals_held
    assert stopped.report.lowered_m > 0.02 and stopped.report.torque_off
    assert stopped.torque == [0] * 18
    assert stopped.z_after < stopped.z_standing - 0.03
    recorded = summarize(recording)
    assert recorded["complete"]
    assert recorded["events"]["Fault"] == len(stopped.faults) == 5
    assert recorded["end_s"] >= persistent[0].time - 0.011


def test_an_overloaded_servo_stops_the_run_naming_the_flag(tmp_path: Path) -> None:
    path = config(tmp_path, "{overload: [{id: 5, at_s: 3.0}]}")
    stopped = run(walk_until_fault, path)
    assert 3.0 < stopped.fault_at < 3.1
    assert "servo 5 (lm.femur): OVERLOAD reported" in stopped.report.message
    assert stopped.torque == [0] * 18
    assert stopped.z_after < stopped.z_standing - 0.03


def test_the_watchdog_does_not_disturb_a_healthy_walk(tmp_path: Path) -> None:
    async def walk(robot: Robot) -> tuple[int, int]:
        await robot.stand_up()
        await walk_safely(robot, duration_s=3.0)
        return robot.bus.stats.failures, robot.loop.reads

    failures, reads = run(walk, config(tmp_path, "{}"))
    assert failures == 0 and reads > 3.0 / 0.01 * 6 * 0.9  # six liveness reads a tick


# -- the command line ----------------------------------------------------------------------


def test_hexa_run_stops_on_a_silent_servo(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = config(tmp_path, "{silence: [{id: 5, at_s: 5.0}]}")
    code, summary = hexa_json(capsys, "run", str(path), "--duration", "8", "--json")
    assert code == 1 and summary["reason"] == "fault"
    assert "servo 5 (lm.femur)" in str(summary["message"])
    assert isinstance(summary["sim_time_s"], float) and summary["sim_time_s"] < 5.1 + 1.5


def test_hexa_run_stops_on_an_overloaded_servo(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = config(tmp_path, "{overload: [{id: 5, at_s: 5.0}]}")
    code = main(["run", str(path), "--duration", "8", "--json"])
    out, err = capsys.readouterr()
    summary = json.loads(out.strip().splitlines()[-1])
    assert code == 1 and summary["reason"] == "fault"
    assert "servo 5 (lm.femur): OVERLOAD reported" in str(summary["message"])
    assert "hexa run: safe stop: servo 5 (lm.femur): OVERLOAD" in err


def test_hexa_run_stops_on_a_silent_servo_the_gait_reads(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = config(tmp_path, "{silence: [{id: 5, at_s: 2.0}]}", "adaptive", 4.0)
    code, summary = hexa_json(capsys, "run", str(path), "--duration", "6", "--json")
    assert code == 1 and summary["reason"] == "fault"
    assert "servo 5 (lm.femur): 5 reads in a row failed" in str(summary["message"])
    assert "Traceback" not in capsys.readouterr().err


def start_run(path: Path, recording: Path) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "hexa.cli.main", "run", str(path), "--duration", "600", "--json",
         "--telemetry", str(recording)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT,
    )
    deadline = time.monotonic() + 60
    while not recording.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)
    return proc


@pytest.mark.parametrize(
    ("signum", "code"),
    [
        (signal.SIGTERM, 143),
        (signal.SIGINT, 130),
    ],
    ids=["SIGTERM", "SIGINT"],
)
def test_a_signal_brings_a_safe_stop_and_a_complete_recording(
    tmp_path: Path, signum: int, code: int
) -> None:
    recording = tmp_path / "run.mcap"
    proc = start_run(config(tmp_path, "{}"), recording)
    try:
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert "Traceback" not in err
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["reason"] == "interrupted" and summary["fell"] is False
    recorded = summarize(recording)
    assert recorded["complete"] and recorded["events"]["RunStopped"] == 1
    assert proc.returncode == code


def test_safe_stop_error_is_a_hexa_error() -> None:
    assert issubclass(SafeStop, HexaError)
