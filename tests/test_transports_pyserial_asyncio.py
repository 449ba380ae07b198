"""The pyserial-asyncio transport: ``hexa scan --transport pyserial-asyncio`` finds the
servos of a peer hexa did not write (tests/peers/sdk_style_peer.py, its own packets on a
pty); ``serial`` picks the lean POSIX path for a device and pyserial-asyncio for a URL; the
transports' loopback tests run under both (tests/test_transports_serial.py, HEXA_SERIAL)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from hexa.cli.main import main
from hexa.transports.serial import SerialTransport
from hexa.transports.serial_asyncio import PyserialAsyncioTransport, choose

PEER = Path(__file__).parent / "peers" / "sdk_style_peer.py"


@pytest.mark.skipif(sys.platform == "win32", reason="the peer serves a POSIX pty")
def test_scan_over_pyserial_asyncio_finds_a_foreign_peers_servos(tmp_path: Path) -> None:
    link = tmp_path / "ttyPEER"
    peer = subprocess.Popen([sys.executable, str(PEER), str(link), "3"],
                            stdout=subprocess.PIPE, text=True)
    try:
        assert peer.stdout is not None and peer.stdout.readline().strip() == str(link)
        for _attempt in range(5):  # a loaded machine may miss a 3 ms reply; try again
            proc = subprocess.run(
                [sys.executable, "-m", "hexa.cli.main", "scan", "--transport",
                 "pyserial-asyncio", "--port", str(link), "--ids", "1-5", "--json"],
                capture_output=True, text=True, timeout=60,
            )
            found = json.loads(proc.stdout)
            if proc.returncode == 0 and len(found) == 3:
                break
        assert proc.returncode == 0, proc.stderr
        assert [{k: e[k] for k in ("id", "model", "firmware", "protocol")} for e in found] == [
            {"id": i, "model": 12, "firmware": 24, "protocol": 1} for i in (1, 2, 3)]
    finally:
        peer.kill()
        peer.wait()


def test_serial_picks_the_lean_path_for_a_device_and_pyserial_asyncio_for_a_url() -> None:
    lean = choose("/dev/ttyUSB0")
    assert type(lean) is (SerialTransport if sys.platform != "win32"
                          else PyserialAsyncioTransport)
    assert type(choose("socket://127.0.0.1:9")) is PyserialAsyncioTransport
    assert type(choose("serial:/dev/ttyUSB0")) is type(lean)


def test_an_unknown_transport_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["scan", "--transport", "carrier-pigeon", "--port", "/dev/null"]) == 2
    err = capsys.readouterr().err
    assert "--transport" in err and "pyserial-asyncio" in err


def test_the_real_time_loop_falls_back_without_epoll(monkeypatch: pytest.MonkeyPatch) -> None:
    import asyncio
    import selectors

    from hexa.runtime.realtime import realtime_loop, run_realtime

    monkeypatch.delattr(selectors, "EpollSelector", raising=False)
    loop = realtime_loop()
    try:
        assert loop.run_until_complete(asyncio.sleep(0.001, result=7)) == 7
    finally:
        loop.close()
    assert run_realtime(asyncio.sleep(0, result="ok")) == "ok"


@pytest.mark.parametrize(("name", "cls"), [("pyserial-asyncio", PyserialAsyncioTransport),
                                           ("serial-posix", SerialTransport)])
def test_hexa_run_transport_picks_the_robots_transport(name: str, cls: type) -> None:
    import argparse

    from hexa.cli.common import transport_overrides
    from hexa.runtime.robot import Robot

    overrides = transport_overrides(argparse.Namespace(transport=name))
    robot = Robot.from_config("config/sim-flat.yaml", port="/dev/ttyUSB0", overrides=overrides)
    assert type(robot.backend.transport) is cls
    hw = Robot.from_config("config/hardware.yaml", overrides=overrides)
    assert type(hw.backend.transport) is cls
