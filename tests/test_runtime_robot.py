"""The Robot API and the run session on the MuJoCo twin, in virtual time (short runs)."""

from __future__ import annotations

import asyncio
import math
from pathlib import Path
from typing import Any

import pytest

from hexa.errors import ConfigError
from hexa.events import FootStrike, LevelingDone
from hexa.runtime import Robot, RunSummary, WalkLimits, run, session
from hexa.telemetry.summary import summarize

FLAT = Path(__file__).resolve().parents[1] / "config" / "sim-flat.yaml"


def _session(seconds: float, **overrides: Any) -> RunSummary:
    async def main(robot: Robot) -> RunSummary:
        return await session(robot, WalkLimits(duration_s=seconds))

    return run(main, FLAT, overrides=overrides)


@pytest.fixture(scope="module")
def tripod_run() -> RunSummary:
    return _session(4.8)


def test_tripod_walks_the_flat_twin_forward(tripod_run: RunSummary) -> None:
    s = tripod_run
    assert s.reason == "done" and not s.fell
    assert s.gait == "tripod" and s.backend == "sim"
    assert s.gait_cycles == 2 and s.steps == 4
    assert s.speed_cm_s >= 1.0
    assert abs(s.lateral_m) < 0.01 and abs(s.yaw_deg) < 3.0
    assert s.t_con_ms == pytest.approx(10.0)
    assert s.overruns == 0
    assert s.bus["transactions"] > 0 and s.bus["timeouts"] == 0
    assert s.foot_strikes == 0  # open loop: no detector


def test_two_runs_give_the_same_summary(tripod_run: RunSummary) -> None:
    again = _session(4.8)
    first, second = tripod_run.as_dict(), again.as_dict()
    assert first.pop("wall_time_s") >= 0 and second.pop("wall_time_s") >= 0
    assert first == second


def test_pentapod_walks() -> None:
    s = _session(7.2, **{"gait.name": "pentapod"})
    assert s.reason == "done" and not s.fell
    assert s.gait_cycles == 1 and s.steps == 6
    assert s.distance_m > 0.025  # one cycle: a 4 cm stride, less the first step's start-up


def test_turning_in_place_turns_left() -> None:
    s = _session(4.8, **{"gait.stride_m": 0.0, "gait.turn_deg_per_cycle": 20.0})
    assert not s.fell
    assert 30.0 < s.yaw_deg < 45.0  # two cycles of 20 deg, less slip
    assert abs(s.distance_m) < 0.01 and abs(s.lateral_m) < 0.01


def test_walking_sideways_to_the_right() -> None:
    s = _session(4.8, **{"gait.direction_deg": -90.0})
    assert not s.fell
    assert s.distance_m > 0.05  # along the walking direction, i.e. to the right
    assert abs(s.lateral_m) < 0.01


def test_library_calls_on_the_twin(tmp_path: Path) -> None:
    recording = tmp_path / "run.mcap"

    async def main(robot: Robot) -> dict[str, Any]:
        levels = robot.events.subscribe(LevelingDone)
        strikes = robot.events.subscribe(FootStrike)
        await robot.stand_up()
        joints = await robot.joint_state()
        before = await robot.body_state()
        await robot.walk(gait_cycles=1)
        after = await robot.body_state()
        await robot.stand_down()
        seated = await robot.body_state()
        await robot.torque_off()
        return {"joints": joints, "before": before, "after": after, "seated": seated,
                "levels": levels.drain(), "strikes": strikes.drain()}

    out = run(main, FLAT, telemetry=recording)
    joints = out["joints"]
    assert len(joints) == 18 and all(j.present is not None for j in joints)
    assert all(abs(j.present - j.set_point) < 15 for j in joints)
    before, after, seated = out["before"], out["after"], out["seated"]
    assert before.trunk is not None and after.trunk is not None and seated.trunk is not None
    assert after.trunk.x - before.trunk.x > 0.03
    # one cycle of the 3.75 cm stride; the heading hold (the twin's IMU) moves it by micrometres
    assert after.odometry.x - before.odometry.x == pytest.approx(0.0375, abs=1e-4)
    assert seated.trunk.z < before.trunk.z - 0.03 and not seated.fell
    assert len(out["levels"]) == 2 and out["strikes"] == []
    summary = summarize(recording)
    assert summary["complete"]
    channels = summary["channels"]
    assert channels["/trunk/pose"] > 100 and channels["/imu"] > 1000
    assert channels["/servo/2"] > 100 and "/bus/stats" in channels
    assert summary["events"]["LevelingDone"] == 2
    assert summary["events"]["PhaseChange"] == 24


def test_the_twin_refuses_a_wall_clock_loop() -> None:
    robot = Robot.from_config(FLAT)

    async def main() -> None:
        async with robot:
            pass

    with pytest.raises(ConfigError, match=r"backend\.kind: the twin runs in virtual time"):
        asyncio.run(main())


def test_cancel_mid_swing_on_the_twin_leaves_no_task() -> None:
    async def main(robot: Robot) -> tuple[int, float]:
        await robot.stand_up()
        walk = asyncio.create_task(robot.walk(duration_s=10))
        await asyncio.sleep(0.5)  # in the first swing
        walk.cancel()
        with pytest.raises(asyncio.CancelledError):
            await walk
        await robot.stand_down()
        state = await robot.body_state()
        assert state.trunk is not None
        others = [t for t in asyncio.all_tasks() if t is not asyncio.current_task()]
        return len([t for t in others if not t.get_name().startswith("hexa-")]), state.trunk.z

    leftover, z = run(main, FLAT)
    assert leftover == 0
    assert z > 0.02 and not math.isnan(z)


ROUGH = FLAT.parent / "sim-rough.yaml"


@pytest.mark.parametrize("roll", [-0.12, 0.12])
def test_a_trunk_left_tilted_by_its_leveler_stands_down_square_on_its_feet(roll: float) -> None:
    # The support-plane leveler leaves the trunk parallel to the footholds; the mock-up's
    # geometry stands at 0.12 m, its stance near the legs' reach. Stand-down squares the feet
    # on that plane, each on its stance point in the trunk frame.
    from hexa.gaits import move_body
    from hexa.kinematics import BodyPose

    async def main(robot: Robot) -> tuple[float, float]:
        await robot.stand_up()
        ctx = robot.context
        body = ctx.odometry.body
        with ctx.joints.owned("test", ctx.joints.ids):
            await move_body(ctx, "test", BodyPose(body.x, body.y, body.z, roll, 0.0, 0.0), 1.0)
        await robot.stand_down()
        state = await robot.body_state()
        assert state.trunk is not None
        return state.trunk.z, robot.odometry.body.roll

    z, left_roll = run(main, ROUGH, overrides={"backend.sim.terrain.name": "flat"})
    assert 0.02 < z < 0.09 and left_roll == 0.0  # seated, level


def test_a_foot_left_up_where_the_plane_below_is_beyond_its_reach_stands_down() -> None:
    # A rear foot left on a higher block far behind (a second search brings a foot back over
    # the foothold it lifted from): straight below it, on the trunk's foot plane, is out of
    # the leg's reach; stand-down brings it to its stance point through its group's step.
    from hexa.errors import KinematicsError
    from hexa.gaits import move_feet

    async def main(robot: Robot) -> float:
        await robot.stand_up()
        ctx = robot.context
        body = ctx.odometry.body
        height = ctx.body_height
        sx, sy, _ = ctx.odometry.stance_trunk["rr"]
        raised = None
        for k in range(1, 40):
            x = sx - 0.005 * k
            up, down = (x, sy, 0.03 - height), (x, sy, -height)
            try:
                ctx.kinematics.set_points({"rr": body.to_world(up)}, body)
            except KinematicsError:
                break
            try:
                ctx.kinematics.set_points({"rr": body.to_world(down)}, body)
            except KinematicsError:
                raised = body.to_world(up)
                break
        assert raised is not None  # such a point exists in this geometry
        with ctx.joints.owned("test", ctx.joints.ids):
            await move_feet(ctx, "test", {"rr": raised}, 0.5)
        await robot.stand_down()
        state = await robot.body_state()
        assert state.trunk is not None
        return state.trunk.z

    assert 0.02 < run(main, ROUGH, overrides={"backend.sim.terrain.name": "flat"}) < 0.09
