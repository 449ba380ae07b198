"""One emulated AX-12A: every instruction, error bits, status return levels."""

from __future__ import annotations

import pytest

from hexa.emulator import EmulatedServo, Frame, InstructionParser
from hexa.protocol.errors import ErrorFlag
from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import BROADCAST_ID, Packet, PacketParser, encode_instruction

INSTRUCTION, RANGE, ANGLE = ErrorFlag.INSTRUCTION, ErrorFlag.RANGE, ErrorFlag.ANGLE_LIMIT


def frame(servo_id: int, code: int, params: bytes = b"") -> Frame:
    (f,) = InstructionParser().feed(encode_instruction(servo_id, code, params))
    return f


def ask(servo: EmulatedServo, servo_id: int, code: int, params: bytes = b"") -> Packet | None:
    reply = servo.handle(frame(servo_id, code, params), 0.0)
    if reply is None:
        return None
    (packet,) = PacketParser().feed(reply)
    return packet


def write(servo: EmulatedServo, address: int, value: int, size: int = 1) -> int:
    params = bytes([address]) + value.to_bytes(size, "little")
    reply = ask(servo, servo.id, Instruction.WRITE, params)
    assert reply is not None
    return reply.error


def read(servo: EmulatedServo, address: int, count: int = 1) -> Packet:
    reply = ask(servo, servo.id, Instruction.READ, bytes([address, count]))
    assert reply is not None
    return reply


def test_power_up_state() -> None:
    servo = EmulatedServo(7, firmware=30, position=300)
    assert servo.id == 7
    assert servo.get("MODEL_NUMBER") == 12
    assert servo.get("FIRMWARE_VERSION") == 30
    assert servo.get("GOAL_POSITION") == 300 == servo.get("PRESENT_POSITION")
    assert servo.get("TORQUE_LIMIT") == servo.get("MAX_TORQUE") == 1023
    assert servo.return_delay_s == pytest.approx(500e-6)
    assert servo.baudrate == 1_000_000


def test_ping_matches_the_manual_example() -> None:
    servo = EmulatedServo(1)
    reply = servo.handle(frame(1, Instruction.PING), 0.0)
    assert reply == bytes.fromhex("FFFF010200FC")


def test_read_matches_the_manual_example() -> None:
    servo = EmulatedServo(1)
    servo.set("PRESENT_TEMPERATURE", 32)
    assert servo.handle(frame(1, Instruction.READ, bytes([0x2B, 1])), 0.0) == bytes.fromhex(
        "FFFF01030020DB"
    )


def test_read_model_and_firmware_in_one_go() -> None:
    assert read(EmulatedServo(3), 0, 3).params == bytes([12, 0, 24])


@pytest.mark.parametrize(("address", "count"), [(49, 2), (0, 0), (60, 1)])
def test_read_outside_the_table_is_a_range_error(address: int, count: int) -> None:
    reply = read(EmulatedServo(1), address, count)
    assert reply.error == RANGE
    assert reply.params == b""


def test_other_ids_are_ignored() -> None:
    assert ask(EmulatedServo(1), 2, Instruction.PING) is None


def test_write_applies_and_reads_back() -> None:
    servo = EmulatedServo(1)
    assert write(servo, 30, 700, 2) == 0
    assert read(servo, 30, 2).params == (700).to_bytes(2, "little")
    assert write(servo, 25, 1) == 0
    assert servo.get("LED") == 1


@pytest.mark.parametrize(
    ("address", "value", "size"),
    [
        (30, 1024, 2),  # goal beyond 1023
        (24, 2, 1),  # torque enable is 0/1
        (16, 3, 1),  # status return level 0..2
        (36, 100, 2),  # present position is read only
        (0, 13, 2),  # model number is read only
        (10, 0, 1),  # reserved
        (49, 1, 2),  # runs off the end of the table
    ],
)
def test_bad_writes_are_range_errors_and_change_nothing(
    address: int, value: int, size: int
) -> None:
    servo = EmulatedServo(1)
    before = bytes(servo.memory)
    assert write(servo, address, value, size) == RANGE
    assert bytes(servo.memory) == before


def test_goal_outside_angle_limits_is_an_angle_limit_error() -> None:
    servo = EmulatedServo(1)
    assert write(servo, 6, 200, 2) == 0
    assert write(servo, 8, 800, 2) == 0
    assert write(servo, 30, 100, 2) == ANGLE
    assert write(servo, 30, 900, 2) == ANGLE
    assert servo.get("GOAL_POSITION") == 512
    assert write(servo, 30, 600, 2) == 0


def test_wheel_mode_accepts_directional_speed_and_any_goal() -> None:
    servo = EmulatedServo(1)
    assert write(servo, 32, 1500, 2) == RANGE
    assert write(servo, 8, 0, 2) == 0
    assert write(servo, 32, 1500, 2) == 0
    assert write(servo, 30, 900, 2) == 0


@pytest.mark.parametrize("code", [0x08, 0x00, 0x07, 0x92])
def test_unknown_instructions_set_the_instruction_bit(code: int) -> None:
    reply = ask(EmulatedServo(1), 1, code)
    assert reply is not None
    assert reply.error == INSTRUCTION


def test_malformed_parameters_set_the_instruction_bit() -> None:
    servo = EmulatedServo(1)
    reply = ask(servo, 1, Instruction.READ, bytes([36]))
    assert reply is not None and reply.error == INSTRUCTION
    reply = ask(servo, 1, Instruction.WRITE, bytes([25]))
    assert reply is not None and reply.error == INSTRUCTION


def test_bad_checksum_is_answered_with_the_checksum_bit() -> None:
    servo = EmulatedServo(1)
    packet = bytearray(encode_instruction(1, Instruction.WRITE, bytes([25, 1])))
    packet[-1] ^= 0xFF
    (bad,) = InstructionParser().feed(packet)
    assert not bad.valid
    reply = servo.handle(bad, 0.0)
    assert reply is not None
    (status,) = PacketParser().feed(reply)
    assert (status.servo_id, status.error) == (1, ErrorFlag.CHECKSUM)
    assert servo.get("LED") == 0


def test_status_return_level_zero_answers_ping_only() -> None:
    servo = EmulatedServo(1)
    assert write(servo, 16, 0) == 0
    assert ask(servo, 1, Instruction.PING) is not None
    assert ask(servo, 1, Instruction.READ, bytes([0, 2])) is None
    assert ask(servo, 1, Instruction.WRITE, bytes([25, 1])) is None
    assert servo.get("LED") == 1


def test_status_return_level_one_answers_ping_and_read() -> None:
    servo = EmulatedServo(1)
    assert write(servo, 16, 1) == 0
    assert ask(servo, 1, Instruction.PING) is not None
    assert ask(servo, 1, Instruction.READ, bytes([0, 2])) is not None
    assert ask(servo, 1, Instruction.WRITE, bytes([25, 1])) is None
    assert ask(servo, 1, 0x08) is None


@pytest.mark.parametrize(
    ("code", "params"),
    [
        (Instruction.PING, b""),
        (Instruction.READ, bytes([0, 2])),
        (Instruction.WRITE, bytes([25, 1])),
        (Instruction.ACTION, b""),
        (0x08, b""),
    ],
)
def test_broadcast_is_never_answered(code: int, params: bytes) -> None:
    servo = EmulatedServo(1)
    assert ask(servo, BROADCAST_ID, code, params) is None


def test_broadcast_write_is_applied() -> None:
    servo = EmulatedServo(1)
    ask(servo, BROADCAST_ID, Instruction.WRITE, bytes([25, 1]))
    assert servo.get("LED") == 1


def test_reg_write_waits_for_action() -> None:
    servo = EmulatedServo(1)
    reply = ask(servo, 1, Instruction.REG_WRITE, bytes([30]) + (800).to_bytes(2, "little"))
    assert reply is not None and reply.error == 0
    assert servo.get("GOAL_POSITION") == 512
    assert read(servo, 44).params == b"\x01"
    assert ask(servo, BROADCAST_ID, Instruction.ACTION) is None
    assert servo.get("GOAL_POSITION") == 800
    assert servo.get("REGISTERED") == 0


def test_action_with_nothing_registered_is_an_instruction_error() -> None:
    reply = ask(EmulatedServo(1), 1, Instruction.ACTION)
    assert reply is not None and reply.error == INSTRUCTION


def test_reg_write_with_bad_value_is_refused_at_once() -> None:
    servo = EmulatedServo(1)
    reply = ask(servo, 1, Instruction.REG_WRITE, bytes([24, 5]))
    assert reply is not None and reply.error == RANGE
    assert servo.get("REGISTERED") == 0


def sync_write(address: int, blocks: dict[int, bytes]) -> Frame:
    size = len(next(iter(blocks.values())))
    params = bytes([address, size]) + b"".join(bytes([i]) + d for i, d in blocks.items())
    return frame(BROADCAST_ID, Instruction.SYNC_WRITE, params)


def test_sync_write_applies_only_this_servos_slice() -> None:
    a, b = EmulatedServo(1), EmulatedServo(2)
    f = sync_write(30, {1: bytes([0x10, 0x00, 0x50, 0x01]), 2: bytes([0x20, 0x02, 0x60, 0x03])})
    assert a.handle(f, 0.0) is None
    assert b.handle(f, 0.0) is None
    assert (a.get("GOAL_POSITION"), a.get("MOVING_SPEED")) == (0x010, 0x150)
    assert (b.get("GOAL_POSITION"), b.get("MOVING_SPEED")) == (0x220, 0x360)


def test_manual_sync_write_example_parses() -> None:
    servo = EmulatedServo(0)
    data = bytes.fromhex("FFFFFE0E831E040010005001012002600367")
    (f,) = InstructionParser().feed(data)
    assert f.valid
    servo.handle(f, 0.0)
    assert servo.get("GOAL_POSITION") == 0x010


def test_sync_write_addressed_to_one_servo_is_an_instruction_error() -> None:
    servo = EmulatedServo(1)
    reply = ask(servo, 1, Instruction.SYNC_WRITE, bytes([25, 1, 1, 1]))
    assert reply is not None and reply.error == INSTRUCTION
    assert servo.get("LED") == 0


def test_factory_reset_restores_defaults_and_answers_from_the_old_id() -> None:
    servo = EmulatedServo(5)
    assert write(servo, 5, 0) == 0
    assert write(servo, 24, 1) == 0
    reply = ask(servo, 5, Instruction.FACTORY_RESET)
    assert reply is not None and (reply.servo_id, reply.error) == (5, 0)
    assert servo.id == 1
    assert servo.get("RETURN_DELAY_TIME") == 250
    assert servo.get("TORQUE_ENABLE") == 0
    assert servo.get("FIRMWARE_VERSION") == 24


def test_id_change_takes_effect_after_the_reply() -> None:
    servo = EmulatedServo(1)
    reply = ask(servo, 1, Instruction.WRITE, bytes([3, 9]))
    assert reply is not None and reply.servo_id == 1
    assert servo.id == 9
    assert ask(servo, 1, Instruction.PING) is None
    assert ask(servo, 9, Instruction.PING) is not None


def test_baud_change_takes_effect() -> None:
    servo = EmulatedServo(1)
    assert write(servo, 4, 34) == 0
    assert servo.baudrate == 57143


def test_lock_freezes_eeprom_until_power_cycle() -> None:
    servo = EmulatedServo(1)
    assert write(servo, 47, 1) == 0
    assert write(servo, 3, 2) == RANGE
    assert write(servo, 47, 0) == RANGE
    assert write(servo, 30, 600, 2) == 0
    assert servo.id == 1
    reply = ask(servo, 1, Instruction.FACTORY_RESET)
    assert reply is not None and reply.error == RANGE


def test_overload_reported_and_shutdown_zeroes_torque_limit() -> None:
    servo = EmulatedServo(1)
    servo.set_alarm(ErrorFlag.OVERLOAD)
    assert read(servo, 0).error == ErrorFlag.OVERLOAD
    assert servo.get("TORQUE_LIMIT") == 0
    assert write(servo, 34, 1023, 2) == ErrorFlag.OVERLOAD
    assert servo.get("TORQUE_LIMIT") == 1023
    servo.set_alarm(0)
    assert read(servo, 0).error == 0


def test_alarm_outside_the_shutdown_mask_keeps_torque() -> None:
    servo = EmulatedServo(1)
    assert write(servo, 18, 0) == 0
    servo.set_alarm(ErrorFlag.OVERLOAD)
    assert servo.get("TORQUE_LIMIT") == 1023


def test_overheating_and_voltage_judged_against_limits() -> None:
    servo = EmulatedServo(1)
    servo.set("PRESENT_TEMPERATURE", 75)
    assert read(servo, 0).error == ErrorFlag.OVERHEATING
    assert servo.get("TORQUE_LIMIT") == 0  # overheating is in the default shutdown mask (36)
    servo.set("PRESENT_TEMPERATURE", 40)
    servo.set("PRESENT_VOLTAGE", 50)
    assert read(servo, 0).error == ErrorFlag.INPUT_VOLTAGE


def test_invalid_construction() -> None:
    with pytest.raises(ValueError, match="254"):
        EmulatedServo(254)
