"""The AX-12A winding's heating (AX12Bank.heat, in the bank's own buffers) against the
formula written out in whole arrays: the same temperatures to the bit."""

from __future__ import annotations

import numpy as np

from hexa.config.sim import ServoModelConfig
from hexa.servo.ax12 import AX12Bank


def _formula(bank: AX12Bank, temperature: np.ndarray, speed: np.ndarray,
             dt: float) -> np.ndarray:
    p = bank.params
    resistance = 12.0 / p.stall_current
    current = p.stall_current * p.supply_voltage / 12.0 * bank.load_fraction(speed)
    power = current * current * resistance
    rise = temperature - p.ambient_temperature
    return temperature + dt * (power - rise / p.thermal_resistance) / p.thermal_capacity


def test_heating_in_place_is_the_formula_to_the_bit() -> None:
    rng = np.random.default_rng(7)
    params = ServoModelConfig().model_copy(update={"supply_voltage": 11.1})
    bank = AX12Bank(18, 0.0025, params)
    bank.duty[:] = rng.uniform(-1.0, 1.0, 18)
    bank._driven[:] = rng.integers(0, 2, 18)
    expected = bank.temperature.copy()
    epoch = bank.thermal_epoch
    for _ in range(200):
        speed = rng.uniform(-400.0, 400.0, 18)
        expected = _formula(bank, expected, speed, 0.025)
        bank.heat(speed, 0.025)
        assert bank.temperature.tobytes() == expected.tobytes()
    assert bank.thermal_epoch == epoch + 200
    assert not np.array_equal(expected, np.full(18, params.ambient_temperature + 7.0))
