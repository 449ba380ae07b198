"""Contact truth: every strike of a twin run judged against the twin's foot contacts, through
the path ``hexa run`` takes (``session``: the watchdog's liveness READs share the ticks)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader

from hexa.events import FootStrike, PhaseChange
from hexa.runtime.robot import Robot, WalkLimits
from hexa.runtime.runner import run, session

ROOT = Path(__file__).resolve().parent.parent
ROUGH = ROOT / "config" / "sim-rough.yaml"
FLAT = {"backend.sim.terrain": {"name": "flat"}}


def _session(config: Any, overrides: dict[str, Any], cycles: int,
             telemetry: Path | None = None) -> dict[str, Any]:
    """``hexa run``'s session for ``cycles`` gait cycles; its summary and events."""

    async def main(robot: Robot) -> dict[str, Any]:
        events = robot.events.subscribe(FootStrike, PhaseChange, maxsize=100_000)
        summary = await session(robot, WalkLimits(gait_cycles=cycles))
        return {"summary": summary.as_dict(), "events": events.drain()}

    result: dict[str, Any] = run(main, config, overrides=overrides, telemetry=telemetry)
    return result


@pytest.mark.parametrize("terrain", ["flat", "mockup"])
@pytest.mark.parametrize("t_con_ms", [4.0, 48.0])
def test_hexa_runs_walk_strikes_only_where_the_twin_touched(terrain: str,
                                                            t_con_ms: float) -> None:
    result = _session(ROUGH, {"backend.sim.terrain.name": terrain, "gait.t_con_ms": t_con_ms},
                      cycles=1)
    contact = result["summary"]["contact"]
    downs = [e for e in result["events"]
             if isinstance(e, PhaseChange) and e.phase == "swing_down"]
    strikes = [e for e in result["events"] if isinstance(e, FootStrike)]
    assert len(downs) == 6 and contact["swing_downs"] == 6
    assert contact["strikes"] == len(strikes) == result["summary"]["foot_strikes"] == 6
    assert contact["false"] == 0 and contact["missed"] == 0 and contact["true"] == 6
    assert all(s.truth is not None and s.truth.true for s in strikes)
    assert contact["delay_ms_median"] is not None
    assert 0 <= contact["delay_ms_median"] <= contact["delay_ms_p95"] < 400


def test_the_default_geometry_at_4_ms_misses_no_touch_down() -> None:
    # the robot's own 9 cm stance (not sim-rough's 12 cm body), ε by the paper's rule
    from hexa.experiments.walk import calibrated_epsilon, hexa_config

    overrides = {"gait.name": "adaptive", "gait.params": {"order": "tripod"},
                 "backend.sim.terrain.name": "flat", "gait.t_con_ms": 4.0, "gait.t_des_s": 0.5,
                 "plugins.contact_detector": "predictive"}
    overrides["calibration.epsilon_ticks"] = calibrated_epsilon(overrides, swings=3)
    contact = _session(hexa_config(overrides, 0), {}, cycles=6)["summary"]["contact"]
    assert contact["swing_downs"] == 36
    assert (contact["strikes"], contact["false"], contact["missed"]) == (36, 0, 0)


def test_a_detector_that_never_fires_misses_every_touch_down() -> None:
    # ε out of reach: every swing-down touches the floor and ends at the bottom unstruck
    result = _session(ROUGH, {**FLAT, "calibration.epsilon_ticks": dict.fromkeys(
        ["lf", "lm", "lr", "rf", "rm", "rr"], 1000.0)}, cycles=1)
    contact = result["summary"]["contact"]
    assert contact["strikes"] == 0 and contact["missed"] == contact["swing_downs"] == 6
    assert contact["delay_ms_median"] is None and contact["delay_ms_p95"] is None


def test_every_foot_strike_in_the_recording_carries_its_truth(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    _session(ROUGH, FLAT, cycles=1, telemetry=path)
    with path.open("rb") as f:
        events = [json.loads(m.data) for _, _, m in make_reader(f).iter_messages(
            topics=["/events"])]
    strikes = [e for e in events if e["type"] == "FootStrike"]
    assert len(strikes) == 6
    for strike in strikes:
        truth = strike["truth"]
        assert truth["true"] is True and truth["touching"] is True
        assert truth["clearance_m"] <= 0.003 and truth["delay_ms"] >= 0


def test_without_a_twin_the_summary_has_no_contact_object() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "hexa.cli.main", "run", str(ROOT / "config" / "sim-flat.yaml"),
         "--port", "loopback", "--duration", "2", "--json"],
        capture_output=True, text=True, timeout=120,
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout.strip().splitlines()[-1])
    assert summary["backend"] == "loopback" and "contact" not in summary


def test_asking_the_twin_for_its_truth_changes_nothing_it_does() -> None:
    # the truth steps the world up to the instant asked about; the world steps in whole
    # physics steps whatever the chunks, so a run asking at every tick for every foot records
    # the same walk as one asking only at strikes and for the swinging feet
    async def main(robot: Robot, every_tick: bool) -> dict[str, Any]:
        if every_tick:
            robot.loop.add_listener(lambda tick: [
                robot.backend.foot_truth(leg, tick.finished) for leg in robot.joints.legs])
        summary = (await session(robot, WalkLimits(gait_cycles=1))).as_dict()
        summary.pop("wall_time_s")
        return summary

    plain = run(lambda robot: main(robot, False), ROUGH, overrides=FLAT)
    asked = run(lambda robot: main(robot, True), ROUGH, overrides=FLAT)
    assert plain == asked


class _Beside:
    """A twin's truth of one foot hanging 4 cm above the floor, ``gap_m`` from a block's
    side."""

    def __init__(self, gap_m: float) -> None:
        self.gap_m = gap_m

    def foot_truth(self, leg: str, at: float) -> Any:
        from hexa.runtime.backend import FootTruth

        return FootTruth(False, 0.04, False)

    def foot_distance(self, leg: str, at: float) -> float:
        return self.gap_m


@pytest.mark.parametrize(("gap_m", "true"), [(0.001, True), (0.01, False)])
def test_a_strike_against_a_blocks_side_is_true_and_counted_apart(gap_m: float,
                                                                   true: bool) -> None:
    import asyncio

    from hexa.runtime.contact_truth import ContactJudge

    judge = ContactJudge(_Beside(gap_m))  # type: ignore[arg-type]

    async def strike_once() -> Any:  # the judge reads the running loop's clock
        judge.observe(PhaseChange(time=0.0, leg="lf", phase="swing_down"))
        return judge.observe(FootStrike(time=0.1, leg="lf", servo_id=2, position=500.0,
                                        expected=505.0, error=5.0, threshold=3.0))

    strike = asyncio.run(strike_once())
    assert isinstance(strike, FootStrike) and strike.truth is not None
    assert strike.truth.true is true and strike.truth.distance_m == gap_m
    contact = judge.summary().as_dict()
    assert (contact["true"], contact["false"]) == ((1, 0) if true else (0, 1))
    assert contact["true_near_block_side"] == int(true)


def test_hexa_run_on_the_mockup_strikes_nothing_in_the_air_for_its_first_20_s(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """The shipped fast walk through ``hexa run`` (watchdog on, terrain seed 0): about 55
    strikes over the first blocks, every one true — none with the femur still dragged by the
    swing-forward when its swing-down started — and no touch-down missed."""
    from hexa.cli.main import main

    assert main(["run", str(ROUGH), "--duration", "20", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    contact = summary["contact"]
    assert contact["strikes"] >= 50
    assert contact["false"] == 0 and contact["missed"] == 0
