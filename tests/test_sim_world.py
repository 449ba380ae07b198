from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hexa.config.robot import RobotDescription
from hexa.config.sim import SimConfig, TerrainConfig
from hexa.sim.world import World

ROBOT = RobotDescription()


def _standing(terrain: str = "flat", seed: int = 0, **params: object) -> World:
    sim = SimConfig(seed=seed, terrain=TerrainConfig(name=terrain, params=params))
    world = World(ROBOT, sim)
    world.hold(world.stance_ticks, torque=True)
    return world


def _heights(world: World, until: float) -> list[float]:
    heights = []
    for t in np.arange(0.25, until + 1e-9, 0.25):
        world.advance_to(float(t))
        heights.append(world.trunk_height())
    return heights


def test_stands_on_flat_ground() -> None:
    world = _standing()
    heights = _heights(world, 2.0)
    assert not world.fell
    assert all(world.foot_contacts().values())
    assert np.ptp(heights[2:]) < 0.002  # steady once settled
    assert heights[-1] == pytest.approx(ROBOT.stance.height, abs=0.006)
    femur = world.positions()[1]
    assert 0 < femur - world.stance_ticks[1] < 10  # the load bends the femur up a little


def test_stands_on_the_mockup() -> None:
    world = _standing("mockup", spawn_at=1.0)
    start = world.trunk_position()[2]
    heights = _heights(world, 2.0)
    assert not world.fell
    assert np.ptp(heights[2:]) < 0.003
    assert world.tilt() < np.radians(15)
    assert abs(world.trunk_position()[2] - start) < 0.05


def test_torque_off_lets_the_trunk_sink_onto_the_ground() -> None:
    world = _standing()
    world.advance_to(0.5)
    world.hold(world.stance_ticks, torque=False)
    world.advance_to(2.0)
    assert world.trunk_height() < ROBOT.trunk.size[2] / 2 + 0.005
    assert world.fell


def test_imu_samples_at_exact_400_hz_instants() -> None:
    world = _standing()
    world.advance_to(1.0)
    samples = world.imu.drain()
    assert len(samples) == 400
    assert np.array_equal(samples.t, np.arange(400) * 0.0025)
    assert np.abs(samples.roll[100:]).max() < np.radians(1)
    assert np.abs(samples.pitch[100:]).max() < np.radians(1)
    assert samples.acc[-1][2] == pytest.approx(9.81, abs=0.05)  # specific force at rest
    assert len(world.imu) == 0


def _record(seed: int) -> np.ndarray:
    world = _standing("mockup", seed=seed, spawn_at=0.5)
    goals = world.stance_ticks.copy()
    trace = []
    for k in range(1, 101):
        goals[1] = world.stance_ticks[1] + 40 * np.sin(k / 10)
        world.hold(goals)
        world.advance_to(k * 0.01)
        trace.append(np.concatenate([world.data.qpos, world.positions()]))
    trace.append(world.imu.drain().acc.ravel())
    return np.concatenate(trace)


def test_same_config_and_seed_give_identical_data() -> None:
    first, second = _record(seed=4), _record(seed=4)
    assert np.array_equal(first, second)
    assert not np.array_equal(first, _record(seed=5))


def test_a_foots_distance_to_the_ground_includes_a_blocks_side() -> None:
    """Standing on flat ground a foot's distance to the ground is its clearance; lifted beside
    a block's side (the trunk moved so that the foot hangs a few mm from the side, over the
    lower floor) the distance is that gap while the clearance is the height above the floor."""
    world = _standing()
    world.advance_to(1.0)
    for leg in world.rm.legs:
        touching, clearance, _ = world.foot_truth(leg)
        assert touching
        assert world.foot_distance(leg) == pytest.approx(min(clearance, 0.0), abs=1e-3)
    sim = SimConfig(terrain=TerrainConfig(name="mockup"))
    world = World(ROBOT, sim)
    world.hold(world.stance_ticks, torque=True)
    world.advance_to(0.5)
    terrain = world.terrain
    leg = world.rm.legs[0]
    foot = world.rm.foot_geoms[0]
    radius = float(world.model.geom_size[foot][0])
    # put the trunk so the first foot hangs 2 mm before the first row of blocks, 3 cm up
    x, y, z = world.data.geom_xpos[foot].tolist()
    block_x = terrain.start - radius - 0.002
    world.data.qpos[0] += block_x - x
    world.data.qpos[2] += 0.03 + terrain.height_at(block_x, y) + radius - z
    mujoco.mj_forward(world.model, world.data)
    _, clearance, _ = world.foot_truth(leg)
    assert clearance == pytest.approx(0.03, abs=1e-3)
    j = int((y + terrain.ny * terrain.block / 2) / terrain.block)
    assert terrain.heights[0, j] > 0.04  # seed 0: the block's side rises past the foot
    assert world.foot_distance(leg) == pytest.approx(0.002, abs=1e-3)
