"""The heading and track hold: the trunk IMU corrects the turn and direction of each step."""

from __future__ import annotations

import asyncio
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
import structlog

from hexa.config.models import HeadingHoldConfig
from hexa.events import GaitCycle
from hexa.gaits.heading import HeadingHold
from hexa.kinematics import BodyPose
from hexa.runtime.robot import Robot
from hexa.runtime.runner import run


@dataclass
class _Imu:
    value: float | None = 0.0

    def yaw(self) -> float | None:
        return self.value


@dataclass
class _Odometry:
    body: BodyPose = field(default_factory=BodyPose)


@dataclass
class _Leg:
    name: str = "lf"
    coxa: object | None = "yaw joint"


@dataclass
class _Robot:
    legs: list[_Leg] = field(default_factory=lambda: [_Leg()])


@dataclass
class _Ctx:
    """What the hold reads of a GaitContext: the IMU, the odometry's trunk, the legs."""

    imu: _Imu | None = field(default_factory=_Imu)
    odometry: _Odometry = field(default_factory=_Odometry)
    robot: _Robot = field(default_factory=_Robot)


def _correct(hold: HeadingHold, ctx: Any, turn: float = 0.0) -> Any:
    return hold.correct(ctx, turn_rad=turn, direction_rad=0.0, step_m=0.035)


def test_a_yaw_error_turns_the_next_step_back_within_its_limit() -> None:
    hold = HeadingHold(HeadingHoldConfig(yaw_gain=0.5, max_turn_deg=4.0))
    ctx = _Ctx()
    hold.begin(ctx)  # type: ignore[arg-type]
    assert not hold.open_loop
    ctx.imu.value = math.radians(2.0)  # type: ignore[union-attr]
    assert math.degrees(_correct(hold, ctx).turn_rad) == pytest.approx(-1.0)
    ctx.imu.value = math.radians(-20.0)  # type: ignore[union-attr]
    assert math.degrees(_correct(hold, ctx).turn_rad) == pytest.approx(4.0)


def test_the_commanded_turn_is_no_error() -> None:
    """The reference is the integral of the commanded turn, not the start heading."""
    hold = HeadingHold(HeadingHoldConfig())
    ctx = _Ctx()
    hold.begin(ctx)  # type: ignore[arg-type]
    step = math.radians(3.0)
    for k in range(1, 6):
        correction = _correct(hold, ctx, turn=step)
        assert correction.turn_rad == pytest.approx(0.0)
        ctx.imu.value = k * step  # type: ignore[union-attr]
    assert hold.yaw_error == pytest.approx(0.0)


def test_the_yaw_is_unwrapped_across_pi() -> None:
    hold = HeadingHold(HeadingHoldConfig(yaw_gain=1.0, max_turn_deg=20.0))
    ctx = _Ctx(_Imu(math.pi - 0.01))
    hold.begin(ctx)  # type: ignore[arg-type]
    ctx.imu.value = -math.pi + 0.01  # type: ignore[union-attr]
    _correct(hold, ctx)
    assert hold.yaw_error == pytest.approx(0.02)


def test_a_lateral_offset_steers_the_walking_direction_back() -> None:
    hold = HeadingHold(HeadingHoldConfig(track_gain=0.5, max_side_deg=25.0))
    ctx = _Ctx()
    hold.begin(ctx)  # type: ignore[arg-type]
    ctx.odometry.body = BodyPose(0.1, 0.02, 0.12)  # 2 cm to the left of the track
    side = _correct(hold, ctx).side_rad
    assert hold.lateral == pytest.approx(0.02)
    assert math.degrees(side) == pytest.approx(-math.degrees(math.atan(0.5 * 0.02 / 0.035)))


def test_a_crawl_corrects_its_cycles_mean_not_the_gaits_own_periodic_yaw() -> None:
    """A four-step cycle whose trunk yaws +3, -1, -1, -1 degrees with the gait (no drift: the
    mean is 0) gets no correction once a cycle is seen; a drift of the whole cycle does, at
    half the per-step gain (2 / 4 steps). A two-step cycle is corrected step by step."""
    hold = HeadingHold(HeadingHoldConfig(yaw_gain=0.8, max_turn_deg=20.0))
    ctx = _Ctx()
    hold.begin(ctx)  # type: ignore[arg-type]
    turns = []
    for k in range(8):
        ctx.imu.value = math.radians((3.0, -1.0, -1.0, -1.0)[k % 4])  # type: ignore[union-attr]
        turns.append(hold.correct(ctx, turn_rad=0.0, direction_rad=0.0, step_m=0.01,
                                  cycle_steps=4).turn_rad)
    assert [math.degrees(t) for t in turns[3:]] == pytest.approx([0.0] * 5, abs=1e-9)
    ctx.imu.value = math.radians(2.0)  # type: ignore[union-attr]
    for _ in range(4):
        turn = hold.correct(ctx, turn_rad=0.0, direction_rad=0.0, step_m=0.01, cycle_steps=4)
    assert math.degrees(turn.turn_rad) == pytest.approx(-0.8 * 0.5 * 2.0)
    tripod = HeadingHold(HeadingHoldConfig(yaw_gain=0.8, max_turn_deg=20.0))
    ctx = _Ctx()
    tripod.begin(ctx)  # type: ignore[arg-type]
    ctx.imu.value = math.radians(3.0)  # type: ignore[union-attr]
    turn = tripod.correct(ctx, turn_rad=0.0, direction_rad=0.0, step_m=0.04, cycle_steps=2)
    assert math.degrees(turn.turn_rad) == pytest.approx(-0.8 * 3.0)


def test_the_odometry_step_is_turned_to_the_imu_heading() -> None:
    """The odometry says straight ahead, the IMU that the trunk had turned 90 degrees left:
    the step went across the track."""
    hold = HeadingHold(HeadingHoldConfig())
    ctx = _Ctx()
    hold.begin(ctx)  # type: ignore[arg-type]
    ctx.imu.value = math.pi / 2  # type: ignore[union-attr]
    ctx.odometry.body = BodyPose(0.04, 0.0, 0.12)
    _correct(hold, ctx)
    assert hold.lateral == pytest.approx(0.04 * math.sin(math.pi / 4))


def test_without_an_imu_the_heading_is_open_loop_and_says_so() -> None:
    hold = HeadingHold(HeadingHoldConfig())
    with structlog.testing.capture_logs() as logs:
        hold.begin(_Ctx(imu=None))  # type: ignore[arg-type]
    assert hold.open_loop
    assert [e["event"] for e in logs] == ["heading_open_loop"]
    assert _correct(hold, _Ctx(imu=None)).turn_rad == 0.0


ROUGH = Path(__file__).resolve().parent.parent / "config" / "sim-rough.yaml"


def _turned_after_an_imu_offset(offset_deg: float, overrides: dict[str, Any]) -> float:
    """Walk 8 cycles of ``config/sim-rough.yaml``'s gait on flat ground; from the second cycle
    on the IMU reads ``offset_deg`` more than the trunk's yaw (a heading error the feet did not
    cause). Returns the twin's true trunk yaw change [deg]."""

    async def main(robot: Robot) -> float:
        await robot.stand_up()
        ctx = robot.context
        real = ctx.imu
        assert real is not None
        offset = [0.0]

        class Offset:
            def yaw(self) -> float | None:
                value = real.yaw()
                return None if value is None else value + offset[0]

        ctx.imu = Offset()  # type: ignore[assignment]
        cycles = robot.events.subscribe(GaitCycle)

        async def arm() -> None:
            async for _ in cycles:
                offset[0] = math.radians(offset_deg)

        task = asyncio.get_running_loop().create_task(arm())
        start = robot.backend.trunk_pose()
        await robot.walk(gait_cycles=8)
        task.cancel()
        end = robot.backend.trunk_pose()
        assert start is not None and end is not None and not robot.fell()
        return math.degrees(math.remainder(end.yaw - start.yaw, math.tau))

    turned: float = run(main, ROUGH, overrides={"backend.sim.terrain": {"name": "flat"},
                                               **overrides})
    return turned


def test_on_the_twin_the_hold_turns_the_trunk_by_the_heading_error_its_imu_reports() -> None:
    """The loop through the real twin: the IMU says the trunk is 10 degrees left of the
    commanded heading, so the hold turns it right by about that; without the hold it walks
    straight on."""
    held = _turned_after_an_imu_offset(10.0, {})
    free = _turned_after_an_imu_offset(10.0, {"gait.heading_hold.enabled": False})
    assert -13.0 < held < -7.0
    assert abs(free) < 3.0


def test_legs_without_a_yaw_joint_leave_the_heading_open_loop() -> None:
    hold = HeadingHold(HeadingHoldConfig())
    ctx = _Ctx(robot=_Robot([_Leg("lf", None), _Leg("rf", None)]))
    with structlog.testing.capture_logs() as logs:
        hold.begin(ctx)  # type: ignore[arg-type]
    assert hold.open_loop and logs[0]["legs"] == ["lf", "rf"]
    ctx.imu.value = 0.3  # type: ignore[union-attr]
    assert _correct(hold, ctx).turn_rad == 0.0


def test_the_twin_gives_the_hold_its_imu_and_a_port_none() -> None:
    flat = Path(__file__).resolve().parent.parent / "config" / "sim-flat.yaml"
    assert Robot.from_config(flat, port="loopback").imu is None
    assert Robot.from_config(flat).imu is not None
