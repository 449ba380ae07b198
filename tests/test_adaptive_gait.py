"""The adaptive gait on the twin: strikes on flat ground, free swings, orders, t_con budget."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path
from typing import Any

import pytest

from hexa.cli.main import main
from hexa.errors import ConfigError
from hexa.events import FootStrike, NoGround, PhaseChange
from hexa.gaits.feasibility import check_t_con, smallest_t_con_ms, step_budget
from hexa.runtime.robot import Robot
from hexa.runtime.runner import run

ROUGH = Path(__file__).resolve().parent.parent / "config" / "sim-rough.yaml"
FLAT = {"backend.sim.terrain": {"name": "flat"}}


def _on_ground(robot: Robot, leg: str, tolerance_m: float = 0.001) -> bool:
    """The twin's foot of ``leg`` touches the ground (or is within ``tolerance_m`` of it)."""
    world = robot.backend.twin.world  # type: ignore[union-attr]
    if world.foot_contacts()[leg]:
        return True
    x, y, z = world.data.geom_xpos[world.rm.foot_geoms[world.rm.legs.index(leg)]]
    ground = world.terrain.height_at(float(x), float(y))
    return float(z) - ground - robot.config.robot.links.foot_radius <= tolerance_m


def _walk(overrides: dict[str, Any], cycles: int) -> dict[str, Any]:
    """Stand up and walk ``cycles`` on the twin; the events and the truth at every strike."""

    async def main(robot: Robot) -> dict[str, Any]:
        await robot.stand_up()
        world = robot.backend.twin.world  # type: ignore[union-attr]
        sub = robot.events.subscribe(FootStrike, NoGround, PhaseChange, maxsize=100_000)
        touching: list[bool] = []
        phase: dict[str, str] = {}
        in_down: list[bool] = []

        async def watch() -> None:
            async for event in sub:
                if isinstance(event, PhaseChange):
                    phase[event.leg] = event.phase
                elif isinstance(event, FootStrike):
                    touching.append(_on_ground(robot, event.leg))
                    in_down.append(phase.get(event.leg) == "swing_down")

        task = asyncio.get_running_loop().create_task(watch())
        events = robot.events.subscribe(maxsize=100_000)
        await robot.walk(gait_cycles=cycles)
        await asyncio.sleep(0)
        task.cancel()
        return {
            "eps": {leg: robot.config.calibration.epsilon(leg) for leg in robot.joints.legs},
            "events": events.drain(), "touching": touching, "in_down": in_down,
            "fell": world.fell, "progress": robot.progress,
        }

    return run(main, ROUGH, overrides=overrides)


def test_flat_ground_every_swing_down_strikes_only_on_contact() -> None:
    result = _walk(FLAT, cycles=2)
    events = result["events"]
    downs = [e for e in events if isinstance(e, PhaseChange) and e.phase == "swing_down"]
    strikes = [e for e in events if isinstance(e, FootStrike)]
    assert len(downs) == 12
    assert len(strikes) >= 0.95 * len(downs)
    assert all(result["in_down"])  # never during swing-up, swing-forward or stance
    assert all(result["touching"])  # the twin's foot was on the ground at every strike (1 mm)
    assert not any(isinstance(e, NoGround) for e in events)
    assert not result["fell"]
    for s in strikes:
        assert s.error > s.threshold
        assert s.threshold == pytest.approx(result["eps"][s.leg])


def test_free_swings_in_the_air_never_strike_and_never_wait() -> None:
    # trunk held 0.22 m up: the feet hang 10 cm above the floor, 2 cm above the deepest
    # point a swing-down searches (8 cm below the expected ground)
    rig = {"backend.sim.terrain": {"name": "rig", "params": {"height": 0.22}}}
    result = _walk(rig, cycles=1)
    events = result["events"]
    downs = [e for e in events if isinstance(e, PhaseChange) and e.phase == "swing_down"]
    assert len(downs) == 6
    assert not [e for e in events if isinstance(e, FootStrike)]
    assert sorted(e.leg for e in events if isinstance(e, NoGround)) == sorted(
        ["lf", "lm", "lr", "rf", "rm", "rr"]
    )
    assert result["progress"].cycles == 1 and result["progress"].no_ground == 6


def _in_the_air(params: dict[str, Any], post_under: str | None = None) -> dict[str, Any]:
    """Walk one cycle with the trunk held 0.22 m up (every foot hangs in the air), optionally
    with a post whose top is exactly where ``post_under``'s foot stands; the events, and the
    lowest the twin's feet went while swinging down [m]."""
    rig: dict[str, Any] = {"height": 0.22}
    if post_under is not None:
        stance = run(_stance_ticks, ROUGH, overrides={
            "backend.sim.terrain": {"name": "rig", "params": rig}})[post_under]
        femur, tibia = stance[1], stance[2]
        rig.update(leg=post_under, contact_tick=femur, tibia_tick=tibia,
                   start_tick=femur + 200, end_tick=femur - 200)
    overrides = {"backend.sim.terrain": {"name": "rig", "params": rig},
                 **{f"gait.params.{k}": v for k, v in params.items()}}

    async def main(robot: Robot) -> dict[str, Any]:
        await robot.stand_up()
        world = robot.backend.twin.world  # type: ignore[union-attr]
        events = robot.events.subscribe(maxsize=100_000)
        phases = robot.events.subscribe(PhaseChange, maxsize=100_000)
        lowest = dict.fromkeys(world.rm.legs, float("inf"))
        feet = dict(zip(world.rm.legs, world.rm.foot_geoms, strict=True))
        down: set[str] = set()

        def sample(_: Any) -> None:  # after every tick: the phases published so far
            for change in phases.drain():
                (down.add if change.phase == "swing_down" else down.discard)(change.leg)
            for leg in down:
                lowest[leg] = min(lowest[leg], float(world.data.geom_xpos[feet[leg]][2]))

        robot.loop.add_listener(sample)
        await robot.walk(gait_cycles=1)
        return {"events": events.drain(), "lowest": lowest}

    return run(main, ROUGH, overrides=overrides)


async def _stance_ticks(robot: Robot) -> dict[str, tuple[int, ...]]:
    await robot.stand_up()
    return {leg: robot.joints.leg_set_points(leg) or () for leg in robot.joints.legs}


def test_the_probe_takes_a_search_that_finds_nothing_probe_m_deeper() -> None:
    plain = _in_the_air({"probe_m": 0.0})["lowest"]
    probed = _in_the_air({"probe_m": 0.005})["lowest"]
    for leg in ("lf", "rm", "lr"):  # the first tripod: the same swing in both walks (the
        # second swings after a leveling over the first's footholds, which the probe moved)
        assert plain[leg] - probed[leg] == pytest.approx(0.005, abs=0.0015), leg


def test_a_search_that_finds_nothing_searches_again_over_the_old_foothold() -> None:
    # a post stands exactly under lm's stance foot; the step's foothold, and the point
    # half-way to it, are in the air beside it
    once = _in_the_air({"search_again": False}, post_under="lm")["events"]
    again = _in_the_air({"search_again": True}, post_under="lm")["events"]

    def lm(events: list[Any]) -> list[Any]:
        return [e for e in events if isinstance(e, PhaseChange | FootStrike | NoGround)
                and e.leg == "lm"]

    assert [type(e).__name__ for e in lm(once)][-2:] == ["NoGround", "PhaseChange"]
    seen = lm(again)
    down = next(i for i, e in enumerate(seen) if getattr(e, "phase", "") == "swing_down")
    strike, stance = seen[down + 1], seen[down + 2]
    assert isinstance(strike, FootStrike)  # in the same swing-down: no phase between
    assert strike.truth is not None and strike.truth.true  # on the post, says the twin
    assert isinstance(stance, PhaseChange) and stance.phase == "stance"
    assert not any(isinstance(e, NoGround) for e in seen)
    others = [e for e in again if isinstance(e, NoGround)]
    assert sorted(e.leg for e in others) == ["lf", "lr", "rf", "rm", "rr"]  # one each


def test_a_step_too_long_for_t_con_is_refused_with_the_smallest_feasible() -> None:
    async def main(robot: Robot) -> None:
        await robot.stand_up()
        await robot.walk(gait_cycles=1)

    with pytest.raises(ConfigError) as info:
        run(main, ROUGH, overrides={**FLAT, "gait.t_con_ms": 1.5})
    assert info.value.field == "gait.t_con_ms"
    assert "smallest feasible t_con is 2.5 ms" in str(info.value)


def test_step_budget_is_sync_write_plus_sequential_reads() -> None:
    budget = step_budget(9, 3, 1_000_000, 500e-6)
    assert budget.write_s == pytest.approx(35 * 10e-6)  # 8 + 9 × 3 bytes
    assert budget.read_s == pytest.approx(16 * 10e-6 + 500e-6)
    assert budget.total_s == pytest.approx(0.35e-3 + 3 * 0.66e-3)
    assert smallest_t_con_ms(budget) == 2.5
    slow = step_budget(9, 3, 57_600, 500e-6)
    with pytest.raises(ConfigError, match=r"smallest feasible t_con is 16 ms"):
        check_t_con(0.004, n_written=9, n_reads=3, baudrate=57_600, return_delay_s=500e-6)
    assert 15.5 < slow.total_s * 1e3 <= 16.0


def _gait(params: dict[str, Any]) -> Any:
    from hexa.config import load_config
    from hexa.plugins import PluginManager

    cfg = load_config(ROUGH)
    return PluginManager().create(
        "gait", "adaptive", robot=cfg.robot, gait=cfg.gait, params=params
    )


def test_leg_orders_tripod_pentapod_plugin_and_list() -> None:
    assert _gait({"order": "tripod"}).order == [("lf", "rm", "lr"), ("rf", "lm", "rr")]
    assert [len(g) for g in _gait({"order": "pentapod"}).order] == [1] * 6
    assert _gait({}).order == _gait({"order": "tripod"}).order
    custom = [["lf", "rr"], ["lm", "rm"], ["lr", "rf"]]
    assert _gait({"order": custom}).order == [tuple(g) for g in custom]


@pytest.mark.parametrize(
    ("params", "field"),
    [
        ({"order": "no-such-gait"}, "gait.params.order"),
        ({"order": [["lf"]]}, "gait.params.order"),
        ({"reads": ["knee"]}, "gait.params.reads"),
        ({"press_ticks": -1}, "gait.params.press_ticks"),
        ({"probe_m": 0.02}, "gait.params.probe_m"),
        ({"search_again": 1}, "gait.params.search_again"),
        ({"relift_m": 0.5}, "gait.params.relift_m"),
        ({"unknown": 1}, "gait.params.unknown"),
    ],
)
def test_bad_gait_parameters_name_their_field(params: dict[str, Any], field: str) -> None:
    with pytest.raises(ConfigError) as info:
        _gait(params)
    assert info.value.field == field


def test_a_walk_against_an_uncalibrated_threshold_says_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = tmp_path / "adaptive.yaml"
    config.write_text(
        f"robot: {ROUGH.parent / 'robot.yaml'}\n"
        "backend: {kind: sim, sim: {terrain: {name: flat}}}\n"
        "gait: {name: adaptive, t_con_ms: 4.0}\n"
        "calibration: {epsilon_ticks: {lf: 21.0}}\n"
    )
    assert main(["run", str(config), "--duration", "0.5", "--json"]) == 0
    err = capsys.readouterr().err
    warned = [json.loads(line) for line in err.splitlines()
              if "contact_uncalibrated" in line]
    assert len(warned) == 1 and warned[0]["legs"] == ["lm", "lr", "rf", "rm", "rr"]
    assert warned[0]["epsilon"] == 8.0 and "hexa calibrate" in warned[0]["hint"]
    # the shipped adaptive walk has every leg calibrated
    assert main(["run", str(ROUGH), "--duration", "0.5", "--json"]) == 0
    assert "contact_uncalibrated" not in capsys.readouterr().err


def _swing_forward_starts(params: dict[str, Any]) -> list[tuple[float, str, float]]:
    """Walk two cycles on flat ground; at each swing-forward's start: its time, its leg and
    the twin's foot height above the ground [m]."""

    async def main(robot: Robot) -> list[tuple[float, str, float]]:
        await robot.stand_up()
        world = robot.backend.twin.world  # type: ignore[union-attr]
        phases = robot.events.subscribe(PhaseChange, maxsize=100_000)
        feet = dict(zip(world.rm.legs, world.rm.foot_geoms, strict=True))
        radius = robot.config.robot.links.foot_radius
        starts: list[tuple[float, str, float]] = []

        def sample(_: Any) -> None:  # after every tick: the phases published so far
            for change in phases.drain():
                if change.phase == "swing_forward":
                    x, y, z = world.data.geom_xpos[feet[change.leg]]
                    ground = world.terrain.height_at(float(x), float(y))
                    starts.append((change.time, change.leg, float(z) - ground - radius))

        robot.loop.add_listener(sample)
        await robot.walk(gait_cycles=2)
        return starts

    overrides = {**FLAT, **{f"gait.params.{k}": v for k, v in params.items()}}
    return run(main, ROUGH, overrides=overrides)


def test_lift_s_starts_the_swing_forward_with_the_foot_at_the_top_of_its_lift() -> None:
    # swing_height_m 0.05: the servos lag the swing-up, so without the wait a foot is about
    # half-way up when it starts forward (towards a block's face, where there is one)
    plain = _swing_forward_starts({"lift_s": 0.0, "carry": 0.0})
    lifted = _swing_forward_starts({"lift_s": 0.1, "carry": 0.0})
    assert len(plain) == len(lifted) == 12
    assert max(h for _, _, h in plain) < 0.035
    assert min(h for _, _, h in lifted) >= 0.035


def test_a_carried_group_starts_its_swing_forward_together_once_every_leg_is_lifted() -> None:
    starts = _swing_forward_starts({"lift_s": 0.1, "carry": 1.0})
    assert len(starts) == 12
    assert min(h for _, _, h in starts) >= 0.035
    groups = [starts[i:i + 3] for i in range(0, 12, 3)]
    for group in groups:  # a tripod each: one start time
        assert len({leg for _, leg, _ in group}) == 3
        assert len({t for t, _, _ in group}) == 1
    plain = _swing_forward_starts({"lift_s": 0.1, "carry": 0.0})  # each leg on its own
    assert any(len({t for t, _, _ in plain[i:i + 3]}) > 1 for i in range(0, 12, 3))
