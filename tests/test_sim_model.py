from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from hexa.config.robot import RobotDescription
from hexa.config.sim import SimConfig, TerrainConfig
from hexa.errors import ConfigError
from hexa.sim.model import compile_model
from hexa.sim.terrain import load_terrain

ROBOT = RobotDescription()


def test_model_compiles_and_steps() -> None:
    rm = compile_model(ROBOT, SimConfig(), load_terrain("flat"))
    data = mujoco.MjData(rm.model)
    for _ in range(100):
        mujoco.mj_step(rm.model, data)
    assert np.all(np.isfinite(data.qpos))
    assert data.time == pytest.approx(100 * SimConfig().physics_dt)


def test_model_mass_joints_and_names_follow_the_description() -> None:
    rm = compile_model(ROBOT, SimConfig(), load_terrain("flat"))
    m = rm.model
    assert m.body_subtreemass[rm.trunk_body] == pytest.approx(ROBOT.total_mass)
    assert 1.9 < ROBOT.total_mass < 2.1
    assert rm.joint_names[:3] == ("lf_coxa", "lf_femur", "lf_tibia")
    assert rm.servo_ids == tuple(ROBOT.servo_ids)
    assert m.nu == 18 and rm.qpos == slice(7, 25)
    femur = ROBOT.leg("rm").femur
    lo, hi = m.jnt_range[m.joint("rm_femur").id]
    assert sorted((lo, hi)) == pytest.approx(
        sorted((femur.angle(femur.min_tick), femur.angle(femur.max_tick)))
    )
    foot = m.geom("lf_foot")
    assert foot.size[0] == ROBOT.links.foot_radius and foot.friction[0] == 0.9
    assert [int(m.sensor(n).type[0]) for n in ("imu_quat", "imu_gyro", "imu_acc")] == [
        mujoco.mjtSensor.mjSENS_FRAMEQUAT, mujoco.mjtSensor.mjSENS_GYRO,
        mujoco.mjtSensor.mjSENS_ACCELEROMETER,
    ]


def test_ticks_round_trip_through_joint_angles() -> None:
    rm = compile_model(ROBOT, SimConfig(), load_terrain("flat"))
    ticks = np.linspace(300, 700, 18)
    qpos = np.zeros(rm.model.nq)
    qpos[rm.qpos] = rm.angles(ticks)
    assert rm.ticks(qpos) == pytest.approx(ticks)


def test_femur_positive_angle_raises_the_foot() -> None:
    rm = compile_model(ROBOT, SimConfig(), load_terrain("flat"))
    m, d = rm.model, mujoco.MjData(rm.model)
    foot = m.geom("lm_foot").id
    mujoco.mj_forward(m, d)
    z0 = d.geom_xpos[foot][2]
    d.qpos[m.joint("lm_femur").qposadr[0]] = 0.3
    mujoco.mj_forward(m, d)
    assert d.geom_xpos[foot][2] > z0 + 0.02


def test_rig_holds_the_trunk_and_mockup_adds_blocks() -> None:
    rig = compile_model(ROBOT, SimConfig(), load_terrain("rig"))
    assert rig.fixed_trunk and rig.qpos == slice(0, 18)
    mock = compile_model(ROBOT, SimConfig(), load_terrain("mockup"))
    blocks = [mock.model.geom(g).name for g in range(mock.model.ngeom)]
    assert sum(name.startswith("block_") for name in blocks) == 21 * 8


def test_physics_dt_must_divide_the_imu_period() -> None:
    with pytest.raises(ValueError, match="must divide the IMU period"):
        SimConfig(physics_dt=0.001)
    assert SimConfig(physics_dt=0.0005).imu_decimation == 5


def test_unknown_terrain_and_bad_params_name_the_field() -> None:
    with pytest.raises(ConfigError, match=r"sim\.terrain\.name.*unknown terrain 'moon'"):
        load_terrain("moon")
    with pytest.raises(ConfigError, match=r"sim\.terrain\.params"):
        load_terrain("mockup", {"max_slope_deg": 80})
    with pytest.raises(ConfigError, match=r"sim\.terrain\.params"):
        load_terrain("flat", {"bumpiness": 1})
    assert TerrainConfig().name == "flat"


def test_mockup_height_at_matches_the_geometry() -> None:
    terrain = load_terrain("mockup", {"max_height": 0.05, "max_slope_deg": 12})
    rm = compile_model(ROBOT, SimConfig(seed=3), terrain)
    m, d = rm.model, mujoco.MjData(rm.model)
    mujoco.mj_forward(m, d)
    rng = np.random.default_rng(0)
    geomid = np.zeros(1, dtype=np.int32)
    for _ in range(40):
        x, y = rng.uniform(0.32, 2.38), rng.uniform(-0.38, 0.38)
        cell = ((x - 0.30) / 0.1) % 1, ((y + 0.4) / 0.1) % 1
        if min(*cell, *(1 - c for c in cell)) < 0.15:
            continue  # tilted neighbours overlap near block edges
        hit = mujoco.mj_ray(m, d, np.array([x, y, 1.0]), np.array([0, 0, -1.0]), None, 1, -1,
                            geomid)
        assert 1.0 - hit == pytest.approx(terrain.height_at(x, y), abs=1e-3)
    heights = terrain.heights  # type: ignore[attr-defined]
    assert heights.min() >= 0.0 and heights.max() <= 0.05
    normals = terrain.normals  # type: ignore[attr-defined]
    assert np.degrees(np.arccos(normals[..., 2])).max() <= 12 + 1e-9
    assert not math.isclose(heights.std(), 0.0)


def test_contact_options_reach_the_compiled_model() -> None:
    default = compile_model(ROBOT, SimConfig(), load_terrain("flat")).model.opt
    assert (default.cone, default.impratio, default.noslip_iterations) == (
        mujoco.mjtCone.mjCONE_PYRAMIDAL, 1.0, 0)
    sim = SimConfig.model_validate(
        {"contact": {"cone": "elliptic", "impratio": 10, "noslip_iterations": 3}})
    opt = compile_model(ROBOT, sim, load_terrain("flat")).model.opt
    assert (opt.cone, opt.impratio, opt.noslip_iterations) == (
        mujoco.mjtCone.mjCONE_ELLIPTIC, 10.0, 3)
    with pytest.raises(ValueError, match="cone"):
        SimConfig.model_validate({"contact": {"cone": "round"}})
