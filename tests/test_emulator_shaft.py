"""KinematicShaft: constant-speed motion toward the goal, exact in time."""

from __future__ import annotations

import pytest

from hexa.emulator import MAX_TICKS_PER_S, EmulatedServo, KinematicShaft
from hexa.emulator.shaft import DIRECTION_BIT


def driven(position: int = 512) -> tuple[EmulatedServo, KinematicShaft]:
    servo = EmulatedServo(1, position=position)
    shaft = KinematicShaft([servo])
    servo.set("TORQUE_ENABLE", 1)
    shaft.on_write(servo, 24, 1, 0.0)
    return servo, shaft


def command(servo: EmulatedServo, shaft: KinematicShaft, goal: int, now: float) -> None:
    servo.set("GOAL_POSITION", goal)
    shaft.on_write(servo, 30, 2, now)


def test_no_load_speed_is_59_rpm() -> None:
    assert pytest.approx(59 * 360 / 60 * 1023 / 300) == MAX_TICKS_PER_S
    assert 1200 < MAX_TICKS_PER_S < 1210


def test_moves_toward_goal_at_full_speed_then_stops() -> None:
    servo, shaft = driven(300)
    command(servo, shaft, 700, 1.0)
    shaft.refresh(1.1)
    assert servo.get("PRESENT_POSITION") == round(300 + 0.1 * MAX_TICKS_PER_S)
    assert servo.get("MOVING") == 1
    speed = servo.get("PRESENT_SPEED")
    assert speed & DIRECTION_BIT == 0  # counter-clockwise: position increasing
    assert speed == round(59 / 0.111)
    assert 0 < servo.get("PRESENT_LOAD") < DIRECTION_BIT
    shaft.refresh(1.0 + 400 / MAX_TICKS_PER_S + 1e-6)
    assert servo.get("PRESENT_POSITION") == 700
    assert (servo.get("MOVING"), servo.get("PRESENT_SPEED"), servo.get("PRESENT_LOAD")) == (0, 0, 0)


def test_clockwise_motion_sets_bit_10() -> None:
    servo, shaft = driven(700)
    command(servo, shaft, 300, 0.0)
    shaft.refresh(0.05)
    assert servo.get("PRESENT_POSITION") == round(700 - 0.05 * MAX_TICKS_PER_S)
    assert servo.get("PRESENT_SPEED") & DIRECTION_BIT
    assert servo.get("PRESENT_LOAD") & DIRECTION_BIT


def test_moving_speed_is_honoured() -> None:
    servo, shaft = driven(500)
    servo.set("MOVING_SPEED", 100)  # 11.1 rpm
    shaft.on_write(servo, 32, 2, 0.0)
    command(servo, shaft, 1000, 0.0)
    shaft.refresh(0.5)
    rate = 100 * 0.111 * 6 * 1023 / 300
    assert servo.get("PRESENT_POSITION") == round(500 + 0.5 * rate)
    assert servo.get("PRESENT_SPEED") == 100


def test_moving_speed_above_no_load_is_capped() -> None:
    servo, shaft = driven(0)
    servo.set("MOVING_SPEED", 1023)
    command(servo, shaft, 1023, 0.0)
    shaft.refresh(0.2)
    assert servo.get("PRESENT_POSITION") == round(0.2 * MAX_TICKS_PER_S)


def test_torque_off_stays_put() -> None:
    servo = EmulatedServo(1, position=400)
    shaft = KinematicShaft([servo])
    command(servo, shaft, 800, 0.0)
    shaft.refresh(5.0)
    assert servo.get("PRESENT_POSITION") == 400
    assert servo.get("MOVING") == 0


def test_torque_off_mid_move_freezes_where_it_was() -> None:
    servo, shaft = driven(100)
    command(servo, shaft, 900, 0.0)
    servo.set("TORQUE_ENABLE", 0)
    shaft.on_write(servo, 24, 1, 0.1)
    shaft.refresh(1.0)
    assert servo.get("PRESENT_POSITION") == round(100 + 0.1 * MAX_TICKS_PER_S)


def test_zero_torque_limit_stops_drive() -> None:
    servo, shaft = driven(100)
    servo.set("TORQUE_LIMIT", 0)
    command(servo, shaft, 900, 0.0)
    shaft.refresh(1.0)
    assert servo.get("PRESENT_POSITION") == 100


def test_retarget_mid_move_starts_from_present_position() -> None:
    servo, shaft = driven(500)
    command(servo, shaft, 1000, 0.0)
    command(servo, shaft, 0, 0.1)
    shaft.refresh(0.15)
    assert servo.get("PRESENT_POSITION") == round(500 + 0.05 * MAX_TICKS_PER_S)


def test_wheel_mode_turns_continuously() -> None:
    servo, shaft = driven(1000)
    servo.set("CCW_ANGLE_LIMIT", 0)
    servo.set("MOVING_SPEED", 200)
    shaft.on_write(servo, 8, 2, 0.0)
    shaft.refresh(1.0)
    rate = 200 * 0.111 * 6 * 1023 / 300
    assert servo.get("PRESENT_POSITION") == round(1000 + rate) % 1024
    assert servo.get("MOVING") == 1
