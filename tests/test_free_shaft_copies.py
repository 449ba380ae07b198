"""The contact detector's shafts made cheaply: :func:`free_shaft` copies a shaft never stepped
(:meth:`FreeShaft.moved`) and a goal write takes only what changes (AX12Bank's goal path) —
each against the shaft built and loaded from scratch, to the bit, compiled and in Python."""

from __future__ import annotations

import pytest

from hexa.config.sim import ServoModelConfig
from hexa.protocol.control_table import AX12A
from hexa.servo import free_shaft as free_shaft_module
from hexa.servo.ax12 import AX12Bank
from hexa.servo.free_shaft import FreeShaft, free_shaft

GOALS = [max(300, 700 - 3 * k) for k in range(120)] + [700] * 40 + [650] * 80 + [1023, 0]


def _state(shaft: FreeShaft) -> tuple[float, ...]:
    bank = shaft.bank
    return (shaft.position, shaft.velocity, shaft.time, float(bank.setpoint[0]),
            float(bank.goal[0]), float(bank.duty[0]))


@pytest.mark.parametrize("pure", ["0", "1"])
@pytest.mark.parametrize("position", [0, 300, 511, 700, 1023])
def test_a_copied_shaft_swings_as_a_new_one(
    monkeypatch: pytest.MonkeyPatch, pure: str, position: int
) -> None:
    monkeypatch.setenv(free_shaft_module.PURE_PYTHON_ENV, pure)
    params = ServoModelConfig().model_copy(update={"nominal_load_inertia": 1.5e-3})
    start = 1.2345
    fresh = FreeShaft(position, params, dt=0.0005, start=start)
    copies = [free_shaft(None, position, params, dt=0.0005, start=start) for _ in range(2)]
    assert all(c.compiled == fresh.compiled for c in copies)
    assert _state(copies[0]) == _state(fresh)
    moved = set()
    for k, goal in enumerate(GOALS):
        at = start + (k + 1) * 0.004 + 0.00031
        for shaft in (fresh, copies[0]):
            shaft.command(goal, at)
            shaft.position_at(at + 0.0017)
        assert _state(copies[0]) == _state(fresh)
        moved.add(fresh.position)
    assert len(moved) > 100
    # the other copy has a bank of its own: it never moved
    assert copies[1].position_at(start + 2.0) == float(position)


def _bank_state(bank: AX12Bank) -> tuple[object, ...]:
    return (bank.goal.tolist(), bank.setpoint.tolist(), bank.speed_cap.tolist(),
            bank._step_hi.tolist(), bank._step_lo.tolist(), bank._profiled,
            bank._goal_word, bank._speed_word)


@pytest.mark.parametrize("speed", [0, 60])
def test_a_goal_write_leaves_the_bank_as_a_whole_load(speed: int) -> None:
    image = AX12A.defaults()
    image[AX12A["TORQUE_ENABLE"].address] = 1
    image[AX12A["CW_ANGLE_LIMIT"].address : AX12A["CW_ANGLE_LIMIT"].address + 2] = (
        (200).to_bytes(2, "little"))
    moving = AX12A["MOVING_SPEED"].address
    image[moving : moving + 2] = speed.to_bytes(2, "little")
    written, loaded = AX12Bank(2, 0.0005), AX12Bank(2, 0.0005)
    goal = AX12A["GOAL_POSITION"].address
    for bank in (written, loaded):
        bank.load(1, image)
    for value in (512, 512, 100, 900, 1023, 200, 0):  # repeats, clamps at both limits
        image[goal : goal + 2] = value.to_bytes(2, "little")
        written.on_write(1, image, goal, 2)
        loaded.load(1, image)
        state = _bank_state(written)
        assert state[:6] == _bank_state(loaded)[:6], value
        assert state[6][1] == value
