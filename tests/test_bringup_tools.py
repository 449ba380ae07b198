"""``hexa scan`` and ``hexa servo`` on both protocols, through the command line users run.

Protocol 2.0 servos come from two sources: ``hexa emulate --model xl430-w250``, and a small
independent peer written here from DynamixelSDK's packet format (its CRC and stuffing
functions), not hexa's codec, which also answers only at its own baud rate (it reads the
rate the master set on the pty).
"""

from __future__ import annotations

import contextlib
import json
import os
import pty
import select
import signal
import subprocess
import sys
import termios
import threading
import time
import tty
from collections.abc import Iterator
from pathlib import Path

import pytest

sdk = pytest.importorskip("dynamixel_sdk")

HEXA = [sys.executable, "-m", "hexa.cli.main"]
PATIENT = ["--timeout-ms", "100"]
"""Reply timeouts that survive a loaded test machine."""
SPEEDS = {getattr(termios, f"B{rate}"): rate for rate in (
    9600, 19200, 57600, 115200, 230400, 500000, 1000000, 2000000, 3000000, 4000000)}
X_BAUD_CODES = {0: 9600, 1: 57_600, 2: 115_200, 3: 1_000_000, 4: 2_000_000, 5: 3_000_000,
                6: 4_000_000}


class IndependentPeer:
    """XL430-like servos on a pty, speaking Protocol 2.0 as DynamixelSDK frames it: PING
    (model 1060, firmware 46), READ, WRITE (ID and Baud Rate take effect), REBOOT. Silent unless
    the master's baud rate is the servos' own."""

    def __init__(self, link: str, ids: list[int], baud: int) -> None:
        self.packets = sdk.PacketHandler(2.0)
        self.memory = {}
        for servo_id in ids:
            table = bytearray(147)
            table[0:2] = (1060).to_bytes(2, "little")
            table[6], table[7] = 46, servo_id
            table[8] = next(c for c, b in X_BAUD_CODES.items() if b == baud)
            table[9], table[68] = 0, 2
            table[132:136] = (2048).to_bytes(4, "little")
            self.memory[servo_id] = table
        self.master, slave = pty.openpty()
        tty.setraw(slave)
        self.device = os.ttyname(slave)
        os.close(slave)
        self.link = link
        os.symlink(self.device, link)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=5)
        os.close(self.master)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.link)

    def _line_baud(self) -> int:
        return SPEEDS.get(termios.tcgetattr(self.master)[5], 0)

    def _serve(self) -> None:
        buffer = bytearray()
        while not self.stop.is_set():
            ready, _, _ = select.select([self.master], [], [], 0.05)
            if not ready:
                continue
            try:
                buffer += os.read(self.master, 4096)
            except OSError:
                time.sleep(0.01)
                continue
            while True:
                start = buffer.find(b"\xff\xff\xfd\x00")
                if start < 0 or len(buffer) < start + 7:
                    break
                del buffer[:start]
                total = buffer[5] + (buffer[6] << 8) + 7
                if len(buffer) < total:
                    break
                packet = list(buffer[:total])
                del buffer[:total]
                crc = self.packets.updateCRC(0, packet, total - 2)
                if crc == packet[-2] + (packet[-1] << 8):
                    self._answer(self.packets.removeStuffing(packet))

    def _answer(self, packet: list[int]) -> None:
        servo_id, instruction = packet[4], packet[7]
        params = packet[8 : 8 + packet[5] + (packet[6] << 8) - 3]
        table = self.memory.get(servo_id)
        if table is None or X_BAUD_CODES[table[8]] != self._line_baud():
            return
        data: list[int] = []
        if instruction == 0x01:  # PING
            data = [*table[0:2], table[6]]
        elif instruction == 0x02:  # READ
            address, count = params[0] + (params[1] << 8), params[2] + (params[3] << 8)
            data = list(table[address : address + count])
        elif instruction == 0x03:  # WRITE
            address = params[0] + (params[1] << 8)
            table[address : address + len(params) - 2] = bytes(params[2:])
        elif instruction != 0x08:  # REBOOT answers; anything else is an instruction error
            data = []
        self._reply(servo_id, 0 if instruction in (1, 2, 3, 8) else 2, data)
        if table[7] != servo_id:  # a new id takes effect after the reply
            self.memory[table[7]] = self.memory.pop(servo_id)

    def _reply(self, servo_id: int, error: int, data: list[int]) -> None:
        length = len(data) + 4
        packet = [0xFF, 0xFF, 0xFD, 0x00, servo_id, length & 0xFF, length >> 8, 0x55, error,
                  *data, 0, 0]
        packet = self.packets.addStuffing(packet)
        total = packet[5] + (packet[6] << 8) + 7
        crc = self.packets.updateCRC(0, packet, total - 2)
        packet[total - 2], packet[total - 1] = crc & 0xFF, crc >> 8
        os.write(self.master, bytes(packet[:total]))


@pytest.fixture
def peer(tmp_path: Path) -> Iterator[IndependentPeer]:
    server = IndependentPeer(str(tmp_path / "ttyPEER"), [1, 2, 3, 4], 115_200)
    try:
        yield server
    finally:
        server.close()


def hexa(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*HEXA, *args], capture_output=True, text=True, timeout=timeout)


def scan(port: str, *args: str) -> list[dict[str, object]]:
    result = hexa("scan", "--port", port, "--json", *PATIENT, *args)
    assert result.returncode == 0, result.stdout + result.stderr
    found: list[dict[str, object]] = json.loads(result.stdout)
    return found


@contextlib.contextmanager
def emulated(tmp_path: Path, *args: str) -> Iterator[str]:
    link = str(tmp_path / "ttyEMU")
    proc = subprocess.Popen([*HEXA, "emulate", "--link", link, "--no-wire-timing", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert link in line, line + (proc.stderr.read() if proc.stderr else "")
        yield link
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=10)


def test_scan_protocol_2_finds_servos_on_a_peer_hexa_did_not_write(
    peer: IndependentPeer,
) -> None:
    found = scan(peer.link, "--protocol", "2", "--baud", "115200", "--ids", "0-6")
    assert [(s["id"], s["model_number"], s["name"], s["protocol"], s["baud"], s["firmware"])
            for s in found] == [(i, 1060, "xl430-w250", 2, 115_200, 46) for i in range(1, 5)]
    assert scan(peer.link, "--protocol", "2", "--baud", "57600", "--ids", "1-4") == []


def test_scan_baud_all_finds_servos_at_an_unknown_rate(peer: IndependentPeer) -> None:
    found = scan(peer.link, "--protocol", "auto", "--baud", "all", "--ids", "1-3")
    assert [(s["id"], s["protocol"], s["baud"]) for s in found] == [
        (i, 2, 115_200) for i in (1, 2, 3)]


def test_set_id_then_scan_on_the_independent_peer(peer: IndependentPeer) -> None:
    base = ["--port", peer.link, "--baud", "115200", *PATIENT]
    result = hexa("servo", "set-id", *base, "--id", "3", "--new-id", "9")
    assert result.returncode == 0, result.stdout + result.stderr
    assert [s["id"] for s in scan(peer.link, "--protocol", "2", "--baud", "115200",
                                  "--ids", "1-10")] == [1, 2, 4, 9]


@pytest.mark.parametrize("model", [[], ["--model", "xl430-w250"]], ids=["protocol1", "protocol2"])
def test_set_id_then_scan_shows_the_new_id(tmp_path: Path, model: list[str]) -> None:
    with emulated(tmp_path, "--ids", "1-4", *model) as link:
        base = ["--port", link, *PATIENT]
        taken = hexa("servo", "set-id", *base, "--id", "2", "--new-id", "3")
        assert taken.returncode == 2
        assert taken.stderr.count("\n") == 1 and "--new-id: id 3 is taken" in taken.stderr
        result = hexa("servo", "set-id", *base, "--id", "2", "--new-id", "7")
        assert result.returncode == 0, result.stdout + result.stderr
        assert "servo 2 is now servo 7" in result.stdout
        found = scan(link, "--ids", "0-10")
        assert [s["id"] for s in found] == [1, 3, 4, 7]
        assert {s["protocol"] for s in found} == {2 if model else 1}


def test_servo_info_reads_the_control_table_by_name(tmp_path: Path) -> None:
    with emulated(tmp_path, "--ids", "1-2", "--model", "xl430-w250") as link:
        result = hexa("servo", "info", "--port", link, "--id", "2", "--json", *PATIENT)
        assert result.returncode == 0, result.stderr
        info = json.loads(result.stdout)
        assert (info["model"], info["model_number"], info["protocol"]) == ("xl430-w250", 1060, 2)
        registers = info["registers"]
        assert registers["ID"] == 2 and registers["PRESENT_POSITION"] == 2048
        assert registers["OPERATING_MODE"] == 3 and registers["HARDWARE_ERROR_STATUS"] == 0
        text = hexa("servo", "info", "--port", link, "--id", "1", *PATIENT)
        assert text.returncode == 0
        assert "XL430-W250 (model number 1060), Protocol 2.0" in text.stdout
        assert "GOAL_POSITION" in text.stdout


def test_servo_info_over_the_pyserial_asyncio_transport(tmp_path: Path) -> None:
    with emulated(tmp_path, "--ids", "1-2", "--model", "xl430-w250") as link:
        result = hexa("servo", "info", "--port", link, "--id", "2", "--json",
                      "--transport", "pyserial-asyncio", *PATIENT)
        assert result.returncode == 0, result.stderr
        assert json.loads(result.stdout)["registers"]["ID"] == 2


def test_set_baud_then_the_servo_answers_at_the_new_rate(peer: IndependentPeer) -> None:
    result = hexa("servo", "set-baud", "--port", peer.link, "--id", "2", "--current-baud",
                  "115200", "--baud", "1000000", *PATIENT)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "now runs at 1000000 bit/s" in result.stdout
    at_1m = scan(peer.link, "--protocol", "2", "--baud", "1000000", "--ids", "1-4")
    assert [s["id"] for s in at_1m] == [2]


def test_reboot_on_each_protocol(tmp_path: Path, peer: IndependentPeer) -> None:
    result = hexa("servo", "reboot", "--port", peer.link, "--id", "1", "--baud", "115200",
                  *PATIENT)
    assert result.returncode == 0, result.stdout + result.stderr
    with emulated(tmp_path, "--ids", "1-2") as link:
        ax = hexa("servo", "reboot", "--port", link, "--id", "1", *PATIENT)
        assert ax.returncode == 2
        assert ax.stderr.count("\n") == 1 and "Protocol 1.0 has no reboot" in ax.stderr


@pytest.mark.parametrize(("args", "names"), [
    (["servo", "info", "--id", "300"], "--id: 300 must lie in 0..253"),
    (["servo", "set-id", "--id", "1", "--new-id", "x"], "--new-id: 'x' is not a servo id"),
    (["servo", "set-baud", "--id", "1", "--baud", "fast"], "--baud: 'fast' is not a baud"),
    (["scan", "--baud", "9000000"], "--baud: 9000000 is above every Dynamixel rate"),
    (["servo", "info", "--id", "1", "--protocol", "3"], "argument --protocol: invalid choice"),
    (["servo", "info", "--id", "1", "--transport", "carrier-pigeon"], "--transport"),
])
def test_bad_input_is_one_line_and_exit_2(
    peer: IndependentPeer, args: list[str], names: str
) -> None:
    before = {i: bytes(t) for i, t in peer.memory.items()}
    result = hexa(*args, "--port", peer.link)
    assert result.returncode == 2, result.stdout + result.stderr
    assert result.stderr.count("\n") == 1 and names in result.stderr, result.stderr
    assert {i: bytes(t) for i, t in peer.memory.items()} == before


def test_an_absent_servo_is_one_line_and_exit_1(peer: IndependentPeer) -> None:
    result = hexa("servo", "info", "--port", peer.link, "--id", "8", "--baud", "115200")
    assert result.returncode == 1
    assert result.stderr.count("\n") == 1
    assert "servo 8 does not answer" in result.stderr and "Protocol 1.0 or 2.0" in result.stderr
