"""The adaptive gait plans its swings within the legs' workspace (joint tick ranges, reach)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from hexa.config import load_config
from hexa.errors import KinematicsError
from hexa.gaits.context import GaitProgress
from hexa.gaits.motion import path_fractions
from hexa.kinematics import BodyKinematics, BodyPose
from hexa_plugins.gaits.adaptive import SWING_PATH_CHECKS, AdaptiveGait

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
    with pytest.raises(KinematicsError, match="femur .* beyond its max_tick") as missed:
        for p in _path(START, FOOTHOLD, nominal, ticks):
            kin.set_points(p)
    assert missed.value.leg == "lf" and missed.value.joint == "femur"

    top = gait.swing_top(ctx, "lf", START, FOOTHOLD)
    assert top < nominal - 1e-9
    for p in _path(START, FOOTHOLD, top, ticks):  # every commanded point within the limits
        kin.set_points(p)
    # the plan is reported once, with the leg and the joint the nominal plan met
    import hexa.log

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
