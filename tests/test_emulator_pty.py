"""The emulator on a real pty, driven by pyserial as any master would."""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import serial

from hexa.emulator import ServoChain
from hexa.emulator.pty import PtyEmulator, WireLine, _frames
from hexa.errors import TransportError
from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import BROADCAST_ID, PacketParser, encode_instruction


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


# -- the line model -------------------------------------------------------------------------


def test_wire_line_queues_a_request_behind_the_bytes_still_on_the_line() -> None:
    line = WireLine(1e-5)
    sync_end = line.request(35, arrived=1.0)  # a tripod SYNC WRITE: 350 µs on the wire
    assert sync_end == pytest.approx(1.00035)
    read_end = line.request(8, arrived=1.00002)  # written 20 µs later: waits for the SYNC
    assert read_end == pytest.approx(1.00035 + 8e-5)
    assert line.reply(read_end, 0.0, 8) == pytest.approx(1.00035 + 16e-5)


def test_wire_line_starts_a_request_on_a_free_line_when_it_arrives() -> None:
    line = WireLine(1e-5)
    line.request(8, arrived=1.0)
    assert line.request(8, arrived=2.0) == pytest.approx(2.00008)


def test_wire_line_replies_wait_their_return_delay_and_never_overlap() -> None:
    line = WireLine(1e-5)
    end = line.request(6, arrived=0.0)  # a broadcast PING
    first = line.reply(end, 5e-4, 6)
    second = line.reply(end, 5e-4, 6)  # the same delay: it follows the first on the line
    assert first == pytest.approx(6e-5 + 5e-4 + 6e-5)
    assert second == pytest.approx(first + 6e-5)
    # a request written while the replies still cross the line lands after them
    assert line.request(8, arrived=first) == pytest.approx(second + 8e-5)


def test_a_read_right_behind_a_sync_write_is_answered_after_both_crossed_the_line(
    tmp_path: Path,
) -> None:
    """At 9600 baud (1.04 ms a byte) the SYNC WRITE takes 17.7 ms on the wire; the READ
    written 3 ms after it must wait for it, so its reply comes no earlier than SYNC WRITE +
    READ + return delay + reply after the SYNC WRITE was written. (A lower bound: a loaded
    machine only makes the reply later.)"""
    path = str(tmp_path / "ttyAX")
    chain = ServoChain.kinematic([1, 2, 3], 9600)
    byte_time = chain.byte_time_s
    sync = encode_instruction(
        BROADCAST_ID, Instruction.SYNC_WRITE, bytes([30, 2, 1, 0, 2, 2, 0, 2, 3, 0, 2])
    )
    read = encode_instruction(2, Instruction.READ, bytes([36, 2]))
    delay = chain.servo(2).return_delay_s
    with PtyEmulator(chain, path), serial.Serial(path, 9600, timeout=1.0) as port:
        written = time.perf_counter()
        port.write(sync)
        time.sleep(0.003)
        port.write(read)
        reply = port.read(8)
        answered = time.perf_counter()
    (status,) = PacketParser().feed(reply)
    assert status.servo_id == 2
    assert answered - written >= (len(sync) + len(read) + len(reply)) * byte_time + delay


def test_instructions_written_in_one_go_are_each_answered_after_their_own_bytes(
    tmp_path: Path,
) -> None:
    path = str(tmp_path / "ttyAX")
    chain = ServoChain.kinematic([1, 2], 9600)
    first = encode_instruction(1, Instruction.PING)
    second = encode_instruction(2, Instruction.PING)
    with PtyEmulator(chain, path), serial.Serial(path, 9600, timeout=1.0) as port:
        written = time.perf_counter()
        port.write(first + second)
        one = port.read(6)
        answered_one = time.perf_counter()
        two = port.read(6)
        answered_two = time.perf_counter()
    assert [s.servo_id for s in PacketParser().feed(one + two)] == [1, 2]
    byte_time, delay = chain.byte_time_s, chain.servo(1).return_delay_s
    # the first reply needs only the first PING on the wire, the second both PINGs, the
    # first reply and its own bytes
    assert answered_one - written >= (6 + 6) * byte_time + delay
    assert answered_two - written >= (6 + 6 + 6 + 6) * byte_time + delay
    assert answered_one < answered_two


def test_frames_cuts_after_each_whole_packet_and_keeps_the_rest() -> None:
    ping, read = encode_instruction(1, Instruction.PING), encode_instruction(2, Instruction.READ,
                                                                             bytes([36, 2]))
    assert _frames(ping + read) == [ping, read]
    assert _frames(ping + read[:5]) == [ping, read[:5]]
    assert _frames(b"\x00" + ping) == [b"\x00" + ping]  # noise first: one piece for the chain
