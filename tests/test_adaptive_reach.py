"""The adaptive gait plans its swings within the legs' workspace (joint tick ranges, reach)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
from hexa_plugins.gaits.adaptive import SWING_PATH_CHECKS, AdaptiveGait

import hexa.log
from hexa.config import load_config
from hexa.errors import KinematicsError
from hexa.gaits.context import GaitProgress
from hexa.gaits.motion import path_fractions
from hexa.kinematics import BodyKinematics, BodyPose
from hexa.runtime.robot import Robot
from hexa.runtime.runner import run, session

ROUGH = Path(__file__).resolve().parent.parent / "config" / "sim-rough.yaml"
T_CON = 0.004
# A front-left swing whose straight path at the nominal top (5 cm up) passes close by the
# mount: reachable at the first checks (0, ¼, ½, ¾, 1 of the way) but its femur beyond
# max_tick 923 at ticks in between, where the leg folds most.
START = (0.1414, 0.1828, -0.0800)
FOOTHOLD = (0.2687, 0.1403, -0.0800)


def _gait_and_ctx() -> tuple[AdaptiveGait, Any]:
    config = load_config(ROUGH)
    gait = AdaptiveGait(robot=config.robot, gait=config.gait)
    ctx = SimpleNamespace(
        kinematics=BodyKinematics(config.robot), odometry=SimpleNamespace(body=BodyPose()),
        t_con=T_CON, progress=GaitProgress(), now=lambda: 0.0,
    )
    return gait, ctx


def _path(start: tuple[float, ...], end: tuple[float, ...], z: float,
          fractions: tuple[float, ...]) -> list[tuple[float, float, float]]:
    return [(start[0] + (end[0] - start[0]) * u, start[1] + (end[1] - start[1]) * u, z)
            for u in fractions]


def test_the_swing_top_is_lowered_until_every_tick_of_the_swing_forward_is_in_reach(
    capsys: pytest.CaptureFixture[str],
) -> None:
    gait, ctx = _gait_and_ctx()
    kin = ctx.kinematics.leg("lf")
    nominal = START[2] + gait.gait.swing_height_m
    ticks = path_fractions(gait.gait.swing_forward_s, T_CON)
    for p in _path(START, FOOTHOLD, nominal, SWING_PATH_CHECKS):  # the first checks pass
        kin.set_points(p)
    with pytest.raises(KinematicsError, match=r"femur .* beyond its max_tick") as missed:
        for p in _path(START, FOOTHOLD, nominal, ticks):
            kin.set_points(p)
    assert missed.value.leg == "lf" and missed.value.joint == "femur"

    top = gait.swing_top(ctx, "lf", START, FOOTHOLD)
    assert top < nominal - 1e-9
    for p in _path(START, FOOTHOLD, top, ticks):  # every commanded point within the limits
        kin.set_points(p)
    # the plan is reported once, with the leg and the joint the nominal plan met
    hexa.log.configure(level="debug", fmt="json")
    try:
        gait.reach_limited(ctx, "lf", START, FOOTHOLD, top)
    finally:
        hexa.log.configure(level="warning", fmt="json")
    assert ctx.progress.reach_limited == 1
    lines = [line for line in capsys.readouterr().err.splitlines()
             if "swing_reach_limited" in line]
    assert len(lines) == 1 and '"leg": "lf"' in lines[0] and '"joint": "femur"' in lines[0]
    gait.reach_limited(ctx, "lf", START, FOOTHOLD, top)  # reported once: nothing new
    assert ctx.progress.reach_limited == 1


def test_a_swing_within_reach_keeps_its_nominal_top_and_is_not_counted() -> None:
    gait, ctx = _gait_and_ctx()
    start, foothold = (0.20, 0.145, -0.12), (0.24, 0.15, -0.12)  # stance at 12 cm
    assert gait.swing_top(ctx, "lf", start, foothold) == pytest.approx(-0.07)
    gait.reach_limited(ctx, "lf", start, foothold, -0.07)
    assert ctx.progress.reach_limited == 0


def test_a_low_trunk_crosses_the_mockup_with_every_servo_inside_its_tick_range() -> None:
    # At a 11 cm body height, terrain seed 0, a front leg's swing-forward at 1.06 m passes
    # close by its mount with the foot high: planned at five points of the way only, its
    # femur went 1 tick beyond max_tick between them and the walk stopped there.
    async def main(robot: Robot) -> tuple[dict[str, Any], dict[int, tuple[float, float]]]:
        world = robot.backend.twin.world  # type: ignore[union-attr]
        index = world.servo_index()
        seen: dict[int, tuple[float, float]] = {}

        def sample(_: Any) -> None:  # the twin's shafts after every tick
            shafts = world.positions()
            for sid, i in index.items():
                tick = float(shafts[i])
                lo, hi = seen.get(sid, (tick, tick))
                seen[sid] = (min(lo, tick), max(hi, tick))

        robot.loop.add_listener(sample)
        summary = await session(robot)
        return summary.as_dict(), seen

    summary, seen = run(main, ROUGH, overrides={"gait.body_height_m": 0.11,
                                                "backend.sim.seed": 0})
    assert summary["reason"] == "done", summary["message"]
    assert summary["distance_m"] >= 2.1 and not summary["fell"]
    assert summary["reach_limited"] > 0
    config = load_config(ROUGH)
    servos = {s.id: s for leg in config.robot.legs for s in leg.servos}
    assert set(seen) == set(servos)
    for sid, (lo, hi) in seen.items():  # the shafts follow set points kept in range
        assert servos[sid].min_tick - 2 <= lo and hi <= servos[sid].max_tick + 2, sid


def test_a_leg_with_no_swing_in_reach_faults_naming_the_leg_and_joint() -> None:
    gait, ctx = _gait_and_ctx()
    ctx.odometry.support_plane = lambda legs: SimpleNamespace(z=lambda x, y: -0.03)
    folded = (0.1475, 0.1808, -0.0300)  # lf's femur at tick 924 already, on the ground
    gait.foothold = lambda ctx, leg, stance: (0.2, 0.16, -0.03)  # type: ignore[method-assign]
    with pytest.raises(KinematicsError) as fault:
        gait.reachable_foothold(ctx, "lf", folded, ["lm", "rf", "rr"])
    message = str(fault.value)
    assert message.startswith("leg lf: no swing within reach (femur)") and "\n" not in message
    assert "beyond its max_tick 923" in message
    assert fault.value.leg == "lf" and fault.value.joint == "femur"
