"""The compiled physics loop (hexa.sim._stepper) against the Python step, to the bit."""

from __future__ import annotations

import numpy as np
import pytest

from hexa.config.robot import RobotDescription
from hexa.config.sim import SimConfig, TerrainConfig
from hexa.protocol.control_table import AX12A
from hexa.sim import stepper
from hexa.sim.world import World

ROBOT = RobotDescription()

needs_compiled = pytest.mark.skipif(
    not stepper.available(), reason="hexa.sim._stepper not built (no compiler at install)"
)


def _pair(*, compiled: bool = True) -> tuple[World, World]:
    """Two worlds of one config, the first stepping compiled (unless ``compiled`` is false)."""
    config = SimConfig(
        seed=3, imu_buffer=16, terrain=TerrainConfig(name="mockup", params={"spawn_at": 1.0})
    )
    first, python = World(ROBOT, config, compiled=compiled), World(ROBOT, config, compiled=False)
    assert first.compiled == compiled and not python.compiled
    for world in (first, python):
        world.hold(world.stance_ticks, torque=True)
    return first, python


def _configure(world: World, i: int, **registers: int) -> None:
    """Load servo ``i`` with the datasheet defaults, its stance goal and ``registers``."""
    image = AX12A.defaults()
    image[30:32] = round(float(world.stance_ticks[i])).to_bytes(2, "little")
    image[24] = 1
    for name, value in registers.items():
        reg = AX12A[name]
        image[reg.address : reg.address + reg.size] = value.to_bytes(reg.size, "little")
    world.bank.load(i, image)
    world.bank.hold(i, float(world.positions()[i]))
    world.update_damping()


def _state(world: World) -> list[bytes]:
    b, d = world.bank, world.data
    arrays = (d.qpos, d.qvel, d.ctrl, b.setpoint, b.duty, b.temperature, world.imu._rows)
    return [a.tobytes() for a in arrays] + [
        repr((world.steps, float(d.time), len(world.imu), world.imu.dropped)).encode()
    ]


def _advance_both(pair: tuple[World, World], t: float) -> None:
    for world in pair:
        world.advance_to(t)
    assert _state(pair[0]) == _state(pair[1])


@needs_compiled
def test_standing_matches_the_python_step_to_the_bit() -> None:
    pair = _pair()
    for t in (0.0025, 0.0301, 0.25, 0.5):  # heat boundaries fall inside and between calls
        _advance_both(pair, t)
    assert pair[0].imu.dropped > 0  # the 16-row ring wrapped the same way


@needs_compiled
def test_every_branch_of_the_servo_law_matches() -> None:
    """Torque off, a Moving Speed cap (set-point profiling), asymmetric compliance, a wheel,
    a zero torque limit and a goal far from the stance: the law's every branch, both ways."""
    pair = _pair()
    _advance_both(pair, 0.1)
    for world in pair:
        far = round(float(world.stance_ticks[4])) + 120
        _configure(world, 0, TORQUE_ENABLE=0)
        _configure(world, 1, MOVING_SPEED=40, GOAL_POSITION=round(world.stance_ticks[1]) - 80)
        _configure(world, 2, CW_COMPLIANCE_MARGIN=6, CCW_COMPLIANCE_MARGIN=0,
                   CW_COMPLIANCE_SLOPE=8, CCW_COMPLIANCE_SLOPE=120)
        _configure(world, 3, CW_ANGLE_LIMIT=0, CCW_ANGLE_LIMIT=0, MOVING_SPEED=0x400 | 300)
        _configure(world, 4, GOAL_POSITION=far, PUNCH=100)
        _configure(world, 5, TORQUE_LIMIT=0)
    assert pair[0].bank._profiled and pair[0].bank._any_wheel
    assert not pair[0].bank._symmetric
    for t in (0.1137, 0.2, 0.4413):
        _advance_both(pair, t)


@needs_compiled
def test_the_environment_switch_selects_the_python_step(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv(stepper.PURE_PYTHON_ENV, "1")
    assert not stepper.available()
    assert not World(ROBOT, SimConfig()).compiled


@needs_compiled
def test_arrays_of_the_wrong_kind_are_refused() -> None:
    world = World(ROBOT, SimConfig(), compiled=False)
    factory = stepper._FACTORY
    assert factory is not None
    arrays: list[object] = [
        world._q, world._scale, world._zero, world._pos, world._gain, world.data.ctrl,
        *(np.zeros(18) for _ in range(4)), np.zeros(18, dtype=bool),
        *(np.zeros(18) for _ in range(6)), np.zeros(18, dtype=bool),
        *(np.zeros(18) for _ in range(3)),
        np.zeros(10), np.zeros((4, 11)), np.zeros(3, dtype=np.int64),
    ]
    address = stepper._mj_step_address()
    args = (address, world.model._address, world.data._address, 0.0025, 1, 10)
    factory(*args, tuple(arrays))  # the right kinds are taken
    wrong = list(arrays)
    wrong[10] = np.zeros(18)  # idle must be bool
    with pytest.raises(ValueError, match="idle"):
        factory(*args, tuple(wrong))
    wrong = list(arrays)
    wrong[6] = np.zeros(17)  # goal: one servo short
    with pytest.raises(ValueError, match="goal"):
        factory(*args, tuple(wrong))


def test_island_discovery_off_gives_the_same_bits() -> None:
    """The model disables constraint-island discovery (one robot is one island): stepping with
    it switched back on gives the same state to the bit, on the mock-up's blocks."""
    import mujoco

    pair = _pair(compiled=False)
    assert pair[0].model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_ISLAND
    pair[1].model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_ISLAND)
    for world in pair:
        _configure(world, 1, GOAL_POSITION=round(world.stance_ticks[1]) + 150)  # a leg lifts
    for t in (0.2, 0.6):
        _advance_both(pair, t)
