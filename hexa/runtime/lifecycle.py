"""Lifecycle of the robot's servos and posture: configure, torque, stand up, stand down.

ros2_control's lifecycle in hexa's terms: the servos are *configured* (every one answers PING,
the model its joint names, its return delay and status return level as configured — written
only where they differ), *activated* (goal = present position, then
torque on — nothing jumps), the robot *stands up* (legs to a sitting pose in joint space, then
the trunk raised over fixed feet), walks, *stands down* (lifted feet lowered, trunk lowered) and
is *deactivated* (torque off). All motions go through the control loop at t_con; the few other
bus writes run inside a tick (:meth:`~hexa.runtime.control_loop.ControlLoop.on_bus`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from hexa.bus.client import BusOperations
from hexa.errors import KinematicsError, SafeStop
from hexa.gaits.motion import move_body, move_feet, move_joints
from hexa.gaits.sway import sway
from hexa.kinematics import BodyPose, Vec3
from hexa.runtime.configure import ServoConfigurator

if TYPE_CHECKING:
    from hexa.config.models import HexaConfig
    from hexa.gaits.context import GaitContext
    from hexa.runtime.joints import JointTable

OWNER = "lifecycle"
STANDING_TOLERANCE_TICKS = 25
"""Every joint this close to its stance set point: the robot is standing already."""
SIT_CLEARANCE_M = 0.01
"""Trunk underside above the ground when sitting."""
POSTURE_S = 1.0
"""Duration of each posture motion (legs to sitting pose, trunk up or down) [s]."""


async def configure_servos(bus: BusOperations, joints: JointTable, config: HexaConfig) -> None:
    """Check every servo answers and is the model its joint names, then bring its Return
    Delay Time and Status Return Level to the configured values, writing only those that
    differ (:mod:`hexa.runtime.configure`). Raises :class:`TransportError` naming the first
    missing servo and its joint, :class:`ServoModelMismatch` naming a servo of another model.
    """
    configurator = ServoConfigurator(
        bus,
        config.robot.servo_models(),
        {sid: f"{joints.row(sid).leg}.{joints.row(sid).joint}" for sid in joints.ids},
        {"RETURN_DELAY_TIME": config.bus.return_delay_us // 2,
         "STATUS_RETURN_LEVEL": config.bus.status_return_level},
    )
    for sid in joints.ids:
        await configurator.configure(sid)


async def read_all(ctx: GaitContext) -> dict[int, int]:
    """Present position of every joint, read in one tick; SafeStop if one cannot be read."""
    tick = await ctx.tick(read=ctx.joints.ids)
    missing = [sid for sid in ctx.joints.ids if sid not in tick.positions]
    if missing:
        raise SafeStop(f"could not read the position of servo(s) {missing}", servo_id=missing[0])
    return dict(tick.positions)


async def torque_on(ctx: GaitContext) -> None:
    """Set every goal to the present position, then enable torque (no joint jumps)."""
    present = await read_all(ctx)
    with ctx.joints.owned(OWNER, ctx.joints.ids):
        ctx.joints.command(OWNER, present)
        await ctx.tick()
    ids = ctx.joints.ids
    await ctx.loop.on_bus(lambda bus: bus.sync_write("TORQUE_ENABLE", dict.fromkeys(ids, 1)))


async def torque_off(ctx: GaitContext) -> None:
    """Disable torque on every servo (the robot goes limp: stand it down first)."""
    ids = ctx.joints.ids
    await ctx.loop.on_bus(lambda bus: bus.sync_write("TORQUE_ENABLE", dict.fromkeys(ids, 0)))


def _stance_trunk(ctx: GaitContext, height: float) -> dict[str, Vec3]:
    return {leg: (p[0], p[1], -height) for leg, p in ctx.odometry.stance_trunk.items()}


def sit_height(ctx: GaitContext) -> float:
    """Trunk height when sitting: its underside just clear of the ground."""
    return min(ctx.body_height, ctx.robot.trunk.size[2] / 2 + SIT_CLEARANCE_M)


async def stand_up(ctx: GaitContext) -> None:
    """Stand in the nominal stance at the body height; resets the odometry there.

    Already (nearly) standing: a short joint-space move into the exact stance. Otherwise the
    legs first move in joint space into the sitting pose (feet under their stance points),
    then the trunk rises over the fixed feet.
    """
    present = await read_all(ctx)
    stance = ctx.kinematics.set_points_trunk(_stance_trunk(ctx, ctx.body_height))
    start = {sid: float(v) for sid, v in present.items()}
    standing = all(abs(present[sid] - t) <= STANDING_TOLERANCE_TICKS for sid, t in stance.items())
    with ctx.joints.owned(OWNER, ctx.joints.ids):
        if standing:
            await move_joints(ctx, OWNER, start, stance, POSTURE_S / 2)
        else:
            h = sit_height(ctx)
            sit = ctx.kinematics.set_points_trunk(_stance_trunk(ctx, h))
            await move_joints(ctx, OWNER, start, sit, POSTURE_S)
            _reset_on_ground(ctx, h)
            await move_body(ctx, OWNER, BodyPose(z=ctx.body_height), POSTURE_S)
    _reset_on_ground(ctx, ctx.body_height)


def _reset_on_ground(ctx: GaitContext, height: float) -> None:
    """Odometry: trunk ``height`` over the origin, feet under their stance points on the
    ground (z = 0) — not at the description's stance height, which differs from ``height``
    when sitting or when ``gait.body_height_m`` overrides it."""
    ctx.odometry.reset(BodyPose(z=height))
    ctx.odometry.feet = ctx.kinematics.feet_in_world(_stance_trunk(ctx, height), ctx.odometry.body)


async def settle_feet(
    ctx: GaitContext, groups: Sequence[Sequence[str]], *, lift_m: float, tolerance_m: float = 0.005
) -> None:
    """Bring every foot back under its nominal stance point, group after group (lift, over,
    down), so a robot stopped mid-stride stands square. Lifted feet are lowered first.

    Heights are taken in the trunk's frame, the body height below it: a trunk left parallel
    to a sloping support plane (the ``support-plane`` leveler) squares its feet on that plane,
    each at the very point it stood on in the nominal stance — which it reached standing up —
    rather than on a world-level plane a tilt can put beyond the leg's reach."""
    body = ctx.odometry.body
    height = ctx.body_height

    def at(x: float, y: float, above_m: float = 0.0) -> Vec3:
        """The world point at (x, y) in the trunk frame, ``above_m`` over the foot plane."""
        return body.to_world((x, y, above_m - height))

    with ctx.joints.owned(OWNER, ctx.joints.ids):
        feet = {leg: body.to_trunk(p) for leg, p in ctx.odometry.feet.items()}
        lifted = {}
        for leg, p in feet.items():
            if p[2] > 1e-3 - height:
                down = at(p[0], p[1])
                try:
                    ctx.kinematics.set_points({leg: down}, body)
                except KinematicsError:
                    continue  # beyond its reach there (a foot left far back on a higher block):
                    # its group's lift, over and down below brings it to its stance point
                lifted[leg] = down
        if lifted:
            await move_feet(ctx, OWNER, lifted, POSTURE_S / 2)
    for group in groups:
        stance: dict[str, tuple[float, float]] = {}
        for leg in group:
            sx, sy, _ = ctx.odometry.stance_trunk[leg]
            x, y, _ = at(sx, sy)
            fx, fy, _ = ctx.odometry.foot(leg)
            if (x - fx) ** 2 + (y - fy) ** 2 > tolerance_m**2:
                stance[leg] = (sx, sy)
        if not stance:
            continue
        await sway(ctx, list(stance))  # over the other feet first, if they need it
        with ctx.joints.owned(OWNER, ctx.joints.ids):
            up = {}
            for leg in stance:
                fx, fy, _ = body.to_trunk(ctx.odometry.foot(leg))
                up[leg] = at(fx, fy, lift_m)
            await move_feet(ctx, OWNER, up, POSTURE_S / 4)
            await move_feet(ctx, OWNER, {leg: at(*xy, lift_m) for leg, xy in stance.items()},
                            POSTURE_S / 4)
            await move_feet(ctx, OWNER, {leg: at(*xy) for leg, xy in stance.items()},
                            POSTURE_S / 4)
    if ctx.odometry.body != body:  # swayed: back over the squared feet
        with ctx.joints.owned(OWNER, ctx.joints.ids):
            await move_body(ctx, OWNER, body, POSTURE_S / 2)


async def stand_down(ctx: GaitContext, groups: Sequence[Sequence[str]] | None = None) -> None:
    """Square the feet under their stance points (:func:`settle_feet`, in ``groups``, by
    default one leg at a time), then lower the trunk to the sitting height."""
    groups = groups or [(leg,) for leg in ctx.odometry.legs]
    await settle_feet(ctx, groups, lift_m=ctx.config.gait.swing_height_m)
    body = ctx.odometry.body
    ground = body.z - ctx.body_height
    with ctx.joints.owned(OWNER, ctx.joints.ids):
        seated = BodyPose(body.x, body.y, ground + sit_height(ctx), 0.0, 0.0, body.yaw)
        await move_body(ctx, OWNER, seated, POSTURE_S)
