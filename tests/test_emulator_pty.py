"""The emulator on a real pty, driven by pyserial as any master would."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest
import serial

from hexa.emulator import ServoChain
from hexa.emulator.pty import PtyEmulator
from hexa.errors import TransportError
from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import PacketParser, encode_instruction


@pytest.fixture
def link(tmp_path: Path) -> Iterator[str]:
    path = str(tmp_path / "ttyAX")
    with PtyEmulator(ServoChain.kinematic(range(1, 6)), path, wire_timing=False):
        yield path


def open_port(path: str) -> serial.Serial:
    return serial.Serial(path, 1_000_000, timeout=0.5)


def test_link_points_at_the_slave_and_is_removed_on_stop(tmp_path: Path) -> None:
    path = str(tmp_path / "ttyAX")
    emulator = PtyEmulator(ServoChain.kinematic([1]), path)
    emulator.start()
    assert os.path.islink(path)
    assert os.readlink(path) == emulator.device
    emulator.stop()
    emulator.stop()
    assert not os.path.lexists(path)


def test_master_sees_exactly_the_reply_bytes(link: str) -> None:
    with open_port(link) as port:
        port.write(encode_instruction(1, Instruction.PING))
        assert port.read(6) == bytes.fromhex("FFFF010200FC")
        port.write(encode_instruction(3, Instruction.READ, bytes([0, 3])))
        (status,) = PacketParser().feed(port.read(9))
        assert (status.servo_id, status.error, status.params) == (3, 0, bytes([12, 0, 24]))
        port.timeout = 0.05
        assert port.read(1) == b""


def test_write_then_read_back(link: str) -> None:
    with open_port(link) as port:
        port.write(encode_instruction(2, Instruction.WRITE, bytes([30, 0x2C, 0x01])))
        assert PacketParser().feed(port.read(6))[0].error == 0
        port.write(encode_instruction(2, Instruction.READ, bytes([30, 2])))
        assert PacketParser().feed(port.read(8))[0].params == bytes([0x2C, 0x01])


def test_survives_the_master_closing_and_reopening(link: str) -> None:
    for _ in range(3):
        with open_port(link) as port:
            port.write(encode_instruction(4, Instruction.PING))
            assert port.read(6) == bytes.fromhex("FFFF040200F9")


def test_with_wire_timing_the_reply_still_arrives_whole(tmp_path: Path) -> None:
    path = str(tmp_path / "ttyAX")
    with PtyEmulator(ServoChain.kinematic([1]), path), open_port(path) as port:
        port.write(encode_instruction(1, Instruction.READ, bytes([36, 2])))
        (status,) = PacketParser().feed(port.read(8))
        assert int.from_bytes(status.params, "little") == 512


def test_refuses_to_replace_a_regular_file(tmp_path: Path) -> None:
    path = tmp_path / "ttyAX"
    path.write_text("keep me")
    with pytest.raises(TransportError, match="ttyAX"):
        PtyEmulator(ServoChain.kinematic([1]), str(path)).start()
    assert path.read_text() == "keep me"


def test_replaces_a_stale_symlink(tmp_path: Path) -> None:
    path = tmp_path / "ttyAX"
    path.symlink_to("/dev/nonexistent")
    with PtyEmulator(ServoChain.kinematic([1]), str(path), wire_timing=False) as emulator:
        assert os.readlink(path) == emulator.device
