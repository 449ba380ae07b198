"""The gait side's per-tick fast paths against their general paths: same results, same order.

The fused kinematics, the joint table's held sets and owners' version, the one-foot move and the
body move with their differences taken once, the odometry's inline to_world: each run next to
the general code it replaces, and must agree to the bit.
"""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexa.config import HexaConfig
from hexa.config.robot import RobotDescription
from hexa.errors import KinematicsError
from hexa.gaits.motion import lerp, lerp_pose, move_body, move_feet, smooth
from hexa.kinematics import BodyKinematics, BodyPose, Vec3
from hexa.runtime import Robot
from hexa.runtime.control_loop import Tick
from hexa.runtime.joints import JointOwnershipError, JointTable
from hexa.runtime.odometry import Odometry
from hexa.sim.virtual_time import run_virtual

ROBOT = RobotDescription()

# -- kinematics -------------------------------------------------------------------------------

BODY = BodyKinematics(ROBOT)
STANCE = BODY.stance_feet()
small = st.floats(-0.06, 0.06)
angle = st.floats(-0.4, 0.4)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.sampled_from(list(STANCE)), min_size=1, max_size=6, unique=True),
    st.tuples(small, small, small), st.tuples(angle, angle, angle), st.floats(0.0, 0.5),
)
def test_body_set_points_is_set_points_trunk_of_feet_in_trunk(
    legs: list[str], shift: tuple[float, float, float], rpy: tuple[float, float, float],
    reach: float,
) -> None:
    """The fused pass gives the numbers (and the first error) of the two general methods."""
    pose = BodyPose(*shift, *rpy)
    stance = BODY.stance_pose()
    feet = {leg: stance.to_world(STANCE[leg]) for leg in legs}
    feet = {leg: (x * (1 + reach), y, z) for leg, (x, y, z) in feet.items()}  # some unreachable
    pose = BodyPose(pose.x, pose.y, stance.z + pose.z, pose.roll, pose.pitch, pose.yaw)
    try:
        expected = BODY.set_points_trunk(BODY.feet_in_trunk(feet, pose))
    except KinematicsError as e:
        with pytest.raises(KinematicsError) as got:
            BODY.set_points(feet, pose)
        assert str(got.value) == str(e)
    else:
        assert BODY.set_points(feet, pose) == expected


# -- the joint table --------------------------------------------------------------------------

OWNERS = ["a", "b", "leveler"]
ids_ = st.lists(st.sampled_from(ROBOT.servo_ids), min_size=1, max_size=6, unique=True)
table_ops = st.lists(
    st.tuples(st.sampled_from(["claim", "release", "release_all", "command", "leg"]),
              st.sampled_from(OWNERS), ids_, st.sampled_from([leg.name for leg in ROBOT.legs])),
    max_size=30,
)


@settings(max_examples=150, deadline=None)
@given(table_ops)
def test_commands_are_refused_exactly_when_a_row_has_another_owner(
    program: list[tuple[str, str, list[int], str]],
) -> None:
    """The owners' held sets (one subset test a command) agree with the rows' owners."""
    joints = JointTable(ROBOT)
    for step, (kind, owner, ids, leg) in enumerate(program):
        if kind == "claim":
            try:
                joints.claim(owner, ids)
            except JointOwnershipError:
                assert any(joints.owner_of(i) not in (None, owner) for i in ids)
        elif kind == "release":
            joints.release(owner, ids)
        elif kind == "release_all":
            joints.release(owner)
        else:
            targets = list(joints.leg_ids(leg)) if kind == "leg" else ids
            refused = any(joints.owner_of(i) != owner for i in targets)
            before = [joints.set_point(i) for i in ROBOT.servo_ids]
            values = [100 + step + k for k in range(len(targets))]
            try:
                if kind == "leg":
                    joints.command_leg(owner, leg, (values[0], values[1], values[2]))
                else:
                    joints.command(owner, dict(zip(ids, values, strict=True)))
            except JointOwnershipError:
                assert refused
                assert [joints.set_point(i) for i in ROBOT.servo_ids] == before
            else:
                assert not refused
                assert [joints.set_point(i) for i in targets] == values


def test_changed_and_mark_written_follow_the_rows() -> None:
    joints = JointTable(ROBOT)
    with joints.owned("x", joints.ids):
        joints.command("x", {7: 300, 2: 400, 1: 500})
        assert list(joints.changed().items()) == [(1, 500), (2, 400), (7, 300)]  # table order
        joints.mark_written({1: 500, 2: 400})
        assert joints.changed() == {7: 300}
        joints.command_leg("x", "lf", (500, 401, 0))
        assert joints.changed() == {2: 401, 3: 0, 7: 300}
        joints.forget_written()
        assert joints.changed() == {1: 500, 2: 401, 3: 0, 7: 300}


# -- motions ----------------------------------------------------------------------------------


def test_one_foot_move_commands_what_the_general_arithmetic_gives() -> None:
    """move_feet of one foot (its own loop) commands, tick by tick, the set points of
    ``BodyKinematics.set_points({leg: lerp(start, target, smooth(k / n))}, body)``."""
    robot = Robot.from_config(HexaConfig(), port="loopback")
    leg, lift = "lm", (0.01, -0.02, 0.03)

    async def main() -> tuple[list[tuple[int, int, int] | None], Vec3, Vec3, BodyPose]:
        async with robot:
            await robot.stand_up()
            ctx = robot.context
            start, body = ctx.odometry.foot(leg), ctx.odometry.body
            target = (start[0] + lift[0], start[1] + lift[1], start[2] + lift[2])
            seen: list[tuple[int, int, int] | None] = []
            remove = ctx.loop.add_listener(lambda tick: seen.append(
                ctx.joints.leg_set_points(leg)))
            with ctx.joints.owned("swing", ctx.joints.leg_ids(leg)):
                await move_feet(ctx, "swing", {leg: target}, 0.1)
            remove()
            return seen, start, target, body

    seen, start, target, body = run_virtual(main())
    n = round(0.1 / robot.context.t_con)
    expected = []
    for k in range(1, n + 1):
        points = BODY.set_points({leg: lerp(start, target, smooth(k / n))}, body)
        expected.append(tuple(points[i] for i in BODY.legs[leg].servo_ids))
    assert seen == expected
    assert robot.context.odometry.foot(leg) == lerp(start, target, smooth(1.0))


# -- odometry and owners ------------------------------------------------------------------


ticks_ = st.floats(200, 800)


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(list(STANCE)), ticks_, ticks_, ticks_, st.tuples(angle, angle, angle),
       st.tuples(small, small, small))
def test_foot_from_ticks_lands_where_to_world_puts_it(
    leg: str, a: float, b: float, c: float, rpy: tuple[float, float, float],
    xyz: tuple[float, float, float],
) -> None:
    odometry = Odometry(BODY, BodyPose(*xyz, *rpy))
    placed = odometry.set_foot_from_ticks(leg, (a, b, c))
    assert placed == odometry.body.to_world(BODY.legs[leg].foot_from_ticks((a, b, c)))
    assert odometry.foot(leg) == placed



def test_the_owners_version_moves_with_every_change_of_owner() -> None:
    joints = JointTable(ROBOT)
    seen = [joints.owners_version]
    joints.claim("swing:lf", joints.leg_ids("lf"))
    seen.append(joints.owners_version)
    with pytest.raises(JointOwnershipError):
        joints.claim("leveler", joints.ids)  # refused: nothing changed
    seen.append(joints.owners_version)
    joints.release("leveler")  # holds nothing: nothing changed
    seen.append(joints.owners_version)
    joints.release("swing:lf")
    seen.append(joints.owners_version)
    assert seen[1] > seen[0] and seen[2] == seen[3] == seen[1] and seen[4] > seen[3]


def test_a_body_move_passes_through_the_poses_of_lerp_pose() -> None:
    """move_body takes lerp_pose's differences once: the trunk poses it commands, tick by
    tick, are still ``lerp_pose(start, target, smooth(k / n))``, and so are the set points."""
    robot = Robot.from_config(HexaConfig(), port="loopback")

    async def main() -> tuple[list[BodyPose], list[dict[int, int | None]], BodyPose, BodyPose,
                              dict[str, Vec3]]:
        async with robot:
            await robot.stand_up()
            ctx = robot.context
            start, feet = ctx.odometry.body, dict(ctx.odometry.feet)
            target = BodyPose(start.x + 0.01, start.y - 0.005, start.z + 0.004,
                              0.02, -0.03, start.yaw + 6.2)  # the yaw goes the short way
            poses: list[BodyPose] = []
            points: list[dict[int, int | None]] = []

            def seen(tick: Tick) -> None:
                poses.append(ctx.odometry.body)
                points.append({i: ctx.joints.set_point(i) for i in ctx.joints.ids})

            remove = ctx.loop.add_listener(seen)
            with ctx.joints.owned("leveler", ctx.joints.ids):
                await move_body(ctx, "leveler", target, 0.1)
            remove()
            return poses, points, start, target, feet

    poses, points, start, target, feet = run_virtual(main())
    n = round(0.1 / robot.context.t_con)
    expected = [lerp_pose(start, target, smooth(k / n)) for k in range(1, n + 1)]
    assert poses == expected
    assert points == [dict(BODY.set_points(feet, pose)) for pose in expected]
