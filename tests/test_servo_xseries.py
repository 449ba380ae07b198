"""The X-series position law (hexa.servo.xseries) driving a 1-DOF shaft: the profile's speed
cap, the PID's steady error under load, the torque limit, what the servo reports."""

from __future__ import annotations

import numpy as np
import pytest

from hexa.servo.models import XL430_W250, XM430_W350
from hexa.servo.xseries import PWM_FULL, XSeriesBank

DT = 0.001
INERTIA = 2e-3
"""Rotor reflected through the gearbox plus a light link [kg·m²]."""


class Shaft:
    """One X-series servo on a rigid link: torque = drive·duty − damping·ω − load."""

    def __init__(self, model=XL430_W250, **registers: int) -> None:  # type: ignore[no-untyped-def]
        self.memory = model.table.defaults()
        self.model = model
        self.bank = XSeriesBank(1, DT, model)
        self.position = float(model.center_tick)
        self.velocity = 0.0  # rad/s
        self.load = 0.0  # external torque [N·m], + toward larger ticks
        self.set(TORQUE_ENABLE=1, GOAL_POSITION=model.center_tick, **registers)
        self.bank.hold(0, self.position)
        self.peak_speed = 0.0

    def set(self, **registers: int) -> None:
        for name, value in registers.items():
            reg = self.model.table[name]
            raw = reg.encode(value).to_bytes(reg.size, "little")
            self.memory[reg.address : reg.address + reg.size] = raw
        self.bank.load(0, self.memory)

    def run(self, seconds: float) -> None:
        b = self.bank
        for _ in range(round(seconds / DT)):
            duty = b.control(np.array([self.position]))[0]
            torque = b.drive_torque * duty - b.damping * self.velocity * b.enabled[0] + self.load
            self.velocity += torque / INERTIA * DT
            self.position += self.velocity * DT * self.model.ticks_per_rad
            self.peak_speed = max(self.peak_speed, abs(self.velocity))

    def present(self, name: str) -> int:
        speed = np.array([self.velocity * self.model.ticks_per_rad])
        raw = int(self.bank.present(np.array([self.position]), speed)[name][0])
        return raw


def test_a_step_settles_on_the_goal() -> None:
    shaft = Shaft()
    shaft.set(GOAL_POSITION=2548)
    shaft.run(1.0)
    assert shaft.position == pytest.approx(2548, abs=3)
    assert shaft.present("MOVING") == 0


def test_profile_velocity_caps_the_speed() -> None:
    unit = 0.229 * np.pi * 2 / 60  # rad/s per unit
    shaft = Shaft(PROFILE_VELOCITY=50)  # 11.45 rpm
    shaft.set(GOAL_POSITION=3048)
    shaft.run(0.5)
    assert shaft.position < 3048 - 100  # still travelling: 1000 ticks take 1.3 s
    assert shaft.peak_speed == pytest.approx(50 * unit, rel=0.15)
    shaft.run(2.0)
    assert shaft.position == pytest.approx(3048, abs=3)


def test_a_steady_load_gives_a_position_error_in_proportion() -> None:
    errors = []
    for load in (0.2, 0.4):
        shaft = Shaft(POSITION_D_GAIN=0)
        shaft.load = -load  # pushing toward smaller ticks
        shaft.run(2.0)
        errors.append(shaft.model.center_tick - shaft.position)
    kp = 640 / 128
    for load, error in zip((0.2, 0.4), errors, strict=True):
        assert error == pytest.approx(load / shaft.bank.drive_torque * PWM_FULL / kp, rel=0.05)
    assert shaft.present("PRESENT_LOAD") == pytest.approx(0.4 / 1.5 * 1000, abs=15)  # pushing back


def test_the_integral_gain_removes_the_error_and_the_current_keeps_the_load() -> None:
    shaft = Shaft(XM430_W350, POSITION_I_GAIN=2000)
    shaft.load = -1.0
    shaft.run(4.0)
    assert abs(shaft.position - 2048) < 3
    amps = shaft.present("PRESENT_CURRENT") * 0.00269
    assert amps == pytest.approx(1.0 / 4.1 * 2.3, rel=0.05)


def test_above_the_stall_torque_the_shaft_is_driven_back() -> None:
    shaft = Shaft()
    shaft.load = -2.0  # above the XL430's 1.5 N·m
    shaft.run(1.0)
    assert shaft.position < 2048 - 400
    assert shaft.bank.duty[0] == pytest.approx(1.0)


def test_torque_off_leaves_the_shaft_free() -> None:
    shaft = Shaft()
    shaft.set(TORQUE_ENABLE=0)
    shaft.load = -0.1
    shaft.run(0.2)
    assert shaft.bank.duty[0] == 0.0 and shaft.position < 2048 - 50


def test_a_persistent_overload_is_flagged_after_a_second() -> None:
    shaft = Shaft()
    shaft.load = -3.0  # twice the stall torque: the output saturates at once
    shaft.run(0.9)
    assert not shaft.bank.overloaded()[0]
    shaft.run(0.2)
    assert shaft.bank.overloaded()[0]
    shaft.load = 0.0  # the load goes: the output comes off its limit, the count restarts
    shaft.run(1.5)
    assert not shaft.bank.overloaded()[0] and shaft.bank.saturated_s[0] == 0.0


def test_the_free_shaft_predicts_the_x_series_law_it_models() -> None:
    """What the predictive detector expects of an XL430 femur (hexa.servo.free_shaft) is this
    law on a free link: a set point staircase at 1 tick/ms leaves both 90-odd ticks behind
    (the D gain's damping), within a tick of each other."""
    from hexa.config.sim import ServoModelConfig
    from hexa.servo.free_shaft import FreeShaft, XFreeShaft, free_shaft

    base = ServoModelConfig(coulomb_friction=0.0, viscous_friction=0.0, supply_voltage=12.0)
    params = base.model_copy(update={"nominal_load_inertia": INERTIA - base.armature})
    free = free_shaft(XL430_W250, XL430_W250.center_tick, params, dt=DT)
    assert isinstance(free, XFreeShaft)
    assert isinstance(free_shaft(None, 512), FreeShaft)
    shaft = Shaft()
    goal, lags = float(XL430_W250.center_tick), []
    for k in range(1, 151):
        goal += 4.0
        shaft.set(GOAL_POSITION=round(goal))
        free.command(round(goal), (k - 1) * 0.004)
        shaft.run(0.004)
        assert free.position_at(k * 0.004) == pytest.approx(shaft.position, abs=1.0)
        lags.append(goal - shaft.position)
    assert 80 < float(np.median(lags[50:])) < 100
