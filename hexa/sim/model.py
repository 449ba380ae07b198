"""The robot's MuJoCo model, built in code (``mujoco.MjSpec``) from a RobotDescription.

A box trunk carries the description's legs, each of its own kind (yaw–pitch–pitch, yaw–pitch,
pitch–pitch). Body frames follow the description: a leg's first body sits at its mount turned
by ``mount_yaw_deg`` (a pitch–pitch leg's femur at the end of a fixed bracket); at joint angle
0 every link points along its body's +x; the coxa turns about +z, femur and tibia about −y so
that positive angles raise the foot; the last link ends in the foot. Joint ranges come from the
servos' tick limits. The servos are boxes at their joints (the first on the trunk, each next one
at the end of the link before it).
Each joint has a motor actuator (torque = ctrl) plus the gearbox's armature and friction; the
back-EMF damping is set per joint by the world when torque is on.

Names: body/joint/actuator ``{leg}_{coxa|femur|tibia}`` (the leg's joints), foot geom
``{leg}_foot``, trunk body and geom ``trunk``, site ``imu`` with sensors ``imu_quat``,
``imu_gyro``, ``imu_acc``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from hexa.config.robot import LegDescription, LinkDescription, RobotDescription
from hexa.config.sim import SimConfig
from hexa.kinematics import BodyKinematics
from hexa.sim.terrain import ROBOT_CONAFFINITY, ROBOT_CONTYPE, Spawn, Terrain, yaw_quat

JOINTS = ("coxa", "femur", "tibia")
SERVO_BOX = (0.016, 0.025, 0.020)
"""Half sizes of an AX-12A case [m] (32 × 50 × 40 mm)."""
FOOT_MASS = 0.005
"""Part of the tibia's mass in its foot sphere [kg]."""
CONTACT_SOLREF = (0.004, 1.0)
"""Stiff foot contacts: a 4 ms time constant (MuJoCo's default 20 ms lets the feet sink)."""
SPAWN_CLEARANCE = 0.002
"""Feet start this far above the highest ground under them [m]."""
LINK_RGBA = (0.2, 0.2, 0.22, 1.0)
SERVO_RGBA = (0.1, 0.1, 0.1, 1.0)
FOOT_RGBA = (0.15, 0.15, 0.6, 1.0)


@dataclass(frozen=True, slots=True)
class RobotModel:
    """A compiled model and where its parts are (indices into MjModel/MjData arrays)."""

    model: mujoco.MjModel
    joint_names: tuple[str, ...]
    """Joints in servo order: legs in description order, coxa, femur, tibia."""
    servo_ids: tuple[int, ...]
    legs: tuple[str, ...]
    qpos: slice
    """Every hinge joint's qpos entry (contiguous, servo order)."""
    dof: slice
    tick_zero: NDArray[np.float64]
    """Tick at joint angle 0 (the model's centre + offset), per servo."""
    tick_sign: NDArray[np.float64]
    """Servo direction (+1 / −1) per servo: tick = zero + sign · angle / tick_rad."""
    tick_rad: NDArray[np.float64]
    """Radians per tick of each servo's model."""
    ticks_per_rad: NDArray[np.float64]
    """Ticks per radian of each servo's model."""
    foot_geoms: tuple[int, ...]
    robot_geoms: NDArray[np.bool_]
    """Per geom: True when it belongs to the robot."""
    trunk_body: int
    trunk_geom: int
    fixed_trunk: bool
    imu_quat: slice
    imu_gyro: slice
    imu_acc: slice

    def ticks(self, qpos: NDArray[np.float64]) -> NDArray[np.float64]:
        """Servo positions [ticks] for the joint angles in ``qpos[self.qpos]``."""
        return self.tick_zero + self.tick_sign * qpos[self.qpos] / self.tick_rad

    def angles(self, ticks: NDArray[np.float64]) -> NDArray[np.float64]:
        """Joint angles [rad] for servo positions [ticks]."""
        return ((np.asarray(ticks, dtype=np.float64) - self.tick_zero) * self.tick_sign
                * self.tick_rad)


def _robot_geom(body: mujoco.MjsBody, collide: bool, **kwargs: object) -> mujoco.MjsGeom:
    geom = body.add_geom(**kwargs)
    if collide:
        geom.contype, geom.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFFINITY
        geom.solref = list(CONTACT_SOLREF)
    else:
        geom.contype = geom.conaffinity = 0
    return geom


def _servo_box(
    body: mujoco.MjsBody, name: str, pos: tuple[float, float, float], mass: float
) -> None:
    _robot_geom(
        body, False, name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(SERVO_BOX),
        pos=list(pos), mass=mass, rgba=list(SERVO_RGBA),
    )


def _segments(
    leg: LegDescription, links: LinkDescription
) -> list[tuple[str, float, float, float]]:
    """(joint, link length, link mass, capsule radius) of each of ``leg``'s joints, from the
    mount out; the last link ends at the foot."""
    foot = links.tibia_mass - FOOT_MASS
    if leg.kind == "yaw-pitch":  # the femur link ends at the foot, carrying the tibia's mass
        return [("coxa", links.coxa_length, links.coxa_mass, 0.012),
                ("femur", links.femur_length, links.femur_mass + foot, 0.010)]
    chain = [("femur", links.femur_length, links.femur_mass, 0.010),
             ("tibia", links.tibia_length, foot, 0.006)]
    if leg.kind == "pitch-pitch":
        return chain
    return [("coxa", links.coxa_length, links.coxa_mass, 0.012), *chain]


def _add_leg(trunk: mujoco.MjsBody, robot: RobotDescription, index: int, sim: SimConfig) -> None:
    leg = robot.legs[index]
    links = robot.leg_links(leg.name)
    servo = sim.servo
    body = trunk
    segments = _segments(leg, links)
    pos: tuple[float, float, float] = leg.mount
    quat = yaw_quat(math.radians(leg.mount_yaw_deg))
    first = segments[0][0]
    if first != "coxa":  # pitch–pitch: a fixed bracket from the mount to the femur axis
        body = body.add_body(name=f"{leg.name}_bracket", pos=list(pos), quat=list(quat))
        _robot_geom(
            body, False, name=f"{leg.name}_bracket_link", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[0.0, 0.0, 0.0, links.coxa_length, 0.0, 0.0], size=[0.012, 0, 0],
            mass=links.coxa_mass, rgba=list(LINK_RGBA),
        )
        pos, quat = (links.coxa_length, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)
        _servo_box(body, f"{leg.name}_{first}_servo", pos, robot.servo_mass)
    else:
        _servo_box(trunk, f"{leg.name}_{first}_servo", leg.mount, robot.servo_mass)
    last = len(segments) - 1
    for j, (joint, length, mass, radius) in enumerate(segments):
        name = f"{leg.name}_{joint}"
        body = body.add_body(name=name, pos=list(pos), quat=list(quat))
        js = leg.joint(joint)
        lo, hi = sorted((js.angle(js.min_tick), js.angle(js.max_tick)))
        body.add_joint(
            name=name, type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[0.0, 0.0, 1.0] if joint == "coxa" else [0.0, -1.0, 0.0],
            range=[lo, hi], limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            armature=servo.armature, frictionloss=servo.coulomb_friction,
            damping=servo.viscous_friction,
        )
        end = length - (links.foot_radius if j == last else 0.0)
        _robot_geom(
            body, j == last, name=f"{name}_link", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[0.0, 0.0, 0.0, end, 0.0, 0.0], size=[radius, 0, 0], mass=mass,
            rgba=list(LINK_RGBA),
        )
        if j != last:
            _servo_box(body, f"{leg.name}_{segments[j + 1][0]}_servo", (length, 0, 0),
                       robot.servo_mass)
        pos, quat = (length, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)
    foot = _robot_geom(
        body, True, name=f"{leg.name}_foot", type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[links.foot_radius, 0, 0], pos=[segments[last][1] - links.foot_radius, 0, 0],
        mass=FOOT_MASS, rgba=list(FOOT_RGBA),
    )
    foot.friction = [links.foot_friction, 0.005, 0.0001]


def _add_trunk(spec: mujoco.MjSpec, robot: RobotDescription, spawn: Spawn, z: float,
               fixed: bool) -> mujoco.MjsBody:
    trunk = spec.worldbody.add_body(
        name="trunk", pos=[spawn.x, spawn.y, z], quat=list(yaw_quat(spawn.yaw))
    )
    if not fixed:
        trunk.add_freejoint(name="trunk")
    sx, sy, sz = robot.trunk.size
    _robot_geom(
        trunk, True, name="trunk", type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[sx / 2, sy / 2, sz / 2], mass=robot.trunk.mass, rgba=[0.3, 0.35, 0.4, 1.0],
    )
    trunk.add_site(name="imu", pos=[0.0, 0.0, sz / 2], size=[0.01, 0, 0])
    return trunk


def _add_sensors(spec: mujoco.MjSpec) -> None:
    site = mujoco.mjtObj.mjOBJ_SITE
    for name, kind in (
        ("imu_quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT),
        ("imu_gyro", mujoco.mjtSensor.mjSENS_GYRO),
        ("imu_acc", mujoco.mjtSensor.mjSENS_ACCELEROMETER),
    ):
        spec.add_sensor(name=name, type=kind, objtype=site, objname="imu")


def spawn_height(robot: RobotDescription, terrain: Terrain) -> float:
    """Trunk centre height at the spawn: the terrain's, or the stance height above the highest
    ground under the stance feet (plus a small clearance). Call after ``terrain.build``."""
    spawn = terrain.spawn(robot)
    if spawn.z is not None:
        return spawn.z
    c, s = math.cos(spawn.yaw), math.sin(spawn.yaw)
    ground = 0.0
    for fx, fy, _ in BodyKinematics(robot).stance_feet().values():
        x, y = spawn.x + c * fx - s * fy, spawn.y + s * fx + c * fy
        ground = max(ground, terrain.height_at(x, y))
    return ground + robot.stance.height + SPAWN_CLEARANCE


def build_spec(robot: RobotDescription, sim: SimConfig, terrain: Terrain) -> mujoco.MjSpec:
    """The robot on ``terrain`` (built with an rng seeded from ``sim.seed``) as an editable
    spec, the trunk at the terrain's spawn pose (:func:`spawn_height`)."""
    spec = mujoco.MjSpec()
    spec.modelname = robot.name
    spec.compiler.degree = False
    spec.option.timestep = sim.physics_dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    _contact_options(spec, sim)
    # One robot is one constraint island: discovering it every step costs ~4 % of mj_step
    # (instruction counts, flat and mock-up) and solving without it gives the same bits.
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_ISLAND
    terrain.build(spec, robot, np.random.default_rng(sim.seed))
    spawn = terrain.spawn(robot)
    z = spawn_height(robot, terrain)
    trunk = _add_trunk(spec, robot, spawn, z, terrain.fixed_trunk)
    for index, leg in enumerate(robot.legs):
        _add_leg(trunk, robot, index, sim)
        for joint in leg.joint_names:
            name = f"{leg.name}_{joint}"
            spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    _add_sensors(spec)
    return spec


CONES = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}


def _contact_options(spec: mujoco.MjSpec, sim: SimConfig) -> None:
    """The friction model of ``sim.contact`` (see docs/simulation.md, *Contacts*)."""
    contact = sim.contact
    spec.option.cone = CONES[contact.cone]
    spec.option.impratio = contact.impratio
    spec.option.noslip_iterations = contact.noslip_iterations


def _sensor_slice(model: mujoco.MjModel, name: str) -> slice:
    sensor = model.sensor(name)
    start = int(sensor.adr[0])
    return slice(start, start + int(sensor.dim[0]))


def compile_model(robot: RobotDescription, sim: SimConfig, terrain: Terrain) -> RobotModel:
    """Build and compile the model; see :func:`build_spec`."""
    model = build_spec(robot, sim, terrain).compile()
    names = tuple(f"{leg.name}_{j}" for leg in robot.legs for j in leg.joint_names)
    qadr = [int(model.joint(n).qposadr[0]) for n in names]
    dadr = [int(model.joint(n).dofadr[0]) for n in names]
    if qadr != list(range(qadr[0], qadr[0] + len(qadr))) or dadr != list(
        range(dadr[0], dadr[0] + len(dadr))
    ):
        raise AssertionError("hinge joints are not contiguous in qpos/dof")
    servos = [s for leg in robot.legs for s in leg.servos]
    trunk_body = int(model.body("trunk").id)
    robot_geoms = np.array(
        [_descends(model, int(model.geom_bodyid[g]), trunk_body) for g in range(model.ngeom)],
        dtype=bool,
    )
    return RobotModel(
        model=model,
        joint_names=names,
        servo_ids=tuple(s.id for s in servos),
        legs=tuple(leg.name for leg in robot.legs),
        qpos=slice(qadr[0], qadr[0] + len(qadr)),
        dof=slice(dadr[0], dadr[0] + len(dadr)),
        tick_zero=np.array([s.servo_model.center_tick + s.offset for s in servos],
                           dtype=np.float64),
        tick_sign=np.array([float(s.direction) for s in servos]),
        tick_rad=np.array([s.servo_model.rad_per_tick for s in servos]),
        ticks_per_rad=np.array([s.servo_model.ticks_per_rad for s in servos]),
        foot_geoms=tuple(int(model.geom(f"{leg.name}_foot").id) for leg in robot.legs),
        robot_geoms=robot_geoms,
        trunk_body=trunk_body,
        trunk_geom=int(model.geom("trunk").id),
        fixed_trunk=terrain.fixed_trunk,
        imu_quat=_sensor_slice(model, "imu_quat"),
        imu_gyro=_sensor_slice(model, "imu_gyro"),
        imu_acc=_sensor_slice(model, "imu_acc"),
    )


def _descends(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    while body > 0:
        if body == ancestor:
            return True
        body = int(model.body_parentid[body])
    return False
