"""The serial transports on a raw pseudo-terminal — every test under both the lean POSIX
path and pyserial-asyncio — and transports found by name."""

from __future__ import annotations

import asyncio
import contextlib
import os
from collections.abc import Iterator
from typing import ClassVar

import pytest

from hexa.config.models import HexaConfig
from hexa.errors import ConfigError, PluginError, TransportError
from hexa.hookspecs import hookimpl
from hexa.plugins import PluginManager
from hexa.runtime.robot import Robot
from hexa.transports.loopback import LoopbackTransport, LoopbackTransportFactory
from hexa.transports.registry import (
    available_transports,
    create_transport,
    get_transport_factory,
    open_transport,
    split_spec,
)
from hexa.transports.serial import TIMER_REARM_WITHIN_S, SerialTransport, SerialTransportFactory
from hexa.transports.serial_asyncio import PyserialAsyncioTransport


@pytest.fixture(params=[SerialTransport, PyserialAsyncioTransport],
                ids=["serial-posix", "pyserial-asyncio"])
def serial_cls(request: pytest.FixtureRequest) -> type[SerialTransport]:
    """Each serial transport in turn."""
    return request.param  # type: ignore[no-any-return]


class Pty:
    """A raw pseudo-terminal pair: the test plays the far end on ``master``."""

    def __init__(self) -> None:
        self.master, self._slave = os.openpty()
        os.set_blocking(self.master, False)
        self.path = os.ttyname(self._slave)

    def close_master(self) -> None:
        if self.master >= 0:
            os.close(self.master)
            self.master = -1

    def close(self) -> None:
        self.close_master()
        os.close(self._slave)


@pytest.fixture
def pty() -> Iterator[Pty]:
    pair = Pty()
    try:
        yield pair
    finally:
        pair.close()


async def _master_read(master: int, n: int) -> bytes:
    got = b""
    for _ in range(200):
        with contextlib.suppress(BlockingIOError):
            got += os.read(master, 256)
        if len(got) >= n:
            return got
        await asyncio.sleep(0.005)
    return got


async def test_nonexistent_port_names_it(serial_cls: type[SerialTransport]) -> None:
    transport = serial_cls("/dev/hexa-no-such-port")
    with pytest.raises(TransportError, match="cannot open") as info:
        await transport.open()
    assert info.value.port == "/dev/hexa-no-such-port"
    assert str(info.value).startswith("/dev/hexa-no-such-port: cannot open")


async def test_bytes_both_ways_on_a_pty_despite_refused_tuning(
    pty: Pty, serial_cls: type[SerialTransport]
) -> None:
    master, path = pty.master, pty.path
    transport = serial_cls(path, low_latency=True, rs485=True, rts=True, dtr=False)
    async with transport:
        loop = asyncio.get_running_loop()
        transport.write(b"\xff\xff\x01\x02\x01\xfb")
        assert await _master_read(master, 6) == b"\xff\xff\x01\x02\x01\xfb"
        os.write(master, b"\x01\x02")
        assert await transport.read(loop.time() + 1.0) == b"\x01\x02"
        t0 = loop.time()
        assert await transport.read(t0 + 0.02) == b""
        assert loop.time() >= t0 + 0.02
        os.write(master, b"stale")
        await asyncio.sleep(0.02)
        transport.reset_input()
        assert await transport.read(loop.time() + 0.01) == b""


async def test_a_held_write_goes_out_with_the_next_one_or_on_the_next_iteration(
    pty: Pty, serial_cls: type[SerialTransport], monkeypatch: pytest.MonkeyPatch
) -> None:
    # a SYNC WRITE left queued (write_soon) and the READ written behind it: one write to the
    # driver (on the lean path; pyserial-asyncio's writer callback gathers its own); held
    # alone, it is written by the loop's next iteration, or at close
    sent: list[bytes] = []
    write = os.write

    def counting(fd: int, data: bytes) -> int:
        sent.append(bytes(data))
        return write(fd, data)

    lean = serial_cls is SerialTransport
    master = pty.master
    async with serial_cls(pty.path) as transport:
        monkeypatch.setattr(os, "write", counting)
        transport.write_soon(b"sync")
        transport.write(b"read")
        if lean:
            assert sent == [b"syncread"]
        assert await _master_read(master, 8) == b"syncread"
        transport.write_soon(b"alone")
        if lean:
            assert sent == [b"syncread"]
        await asyncio.sleep(0)
        if lean:
            assert sent == [b"syncread", b"alone"]
        assert await _master_read(master, 5) == b"alone"
        transport.write_soon(b"closing")
    assert await _master_read(master, 7) == b"closing"


async def test_a_read_ends_at_its_own_deadline_whatever_came_before(
    pty: Pty, serial_cls: type[SerialTransport]
) -> None:
    # the transport keeps one deadline timer armed across reads: a read answered early leaves
    # it armed, and the next read still ends at its own deadline, later or earlier
    master = pty.master
    async with serial_cls(pty.path) as transport:
        loop = asyncio.get_running_loop()
        os.write(master, b"a")
        assert await transport.read(loop.time() + 0.02) == b"a"
        t1 = loop.time()
        assert await transport.read(t1 + 0.05) == b""  # past the timer armed for 0.02
        assert loop.time() >= t1 + 0.05
        os.write(master, b"b")
        assert await transport.read(loop.time() + 5.0) == b"b"
        t2 = loop.time()
        assert await transport.read(t2 + 0.01) == b""  # before the timer armed for 5 s
        assert t2 + 0.01 <= loop.time() < t2 + 4.0


async def test_a_deadline_timer_about_to_fire_early_moves_to_the_new_deadline(
    pty: Pty, serial_cls: type[SerialTransport]
) -> None:
    # left armed at an earlier read's deadline, a timer due within TIMER_REARM_WITHIN_S
    # would make the loop wait out its last sub-millisecond precisely only to arm it again
    master = pty.master
    async with serial_cls(pty.path) as transport:
        loop = asyncio.get_running_loop()
        os.write(master, b"a")
        first = loop.time() + 0.004
        assert await transport.read(first) == b"a"
        while loop.time() < first - TIMER_REARM_WITHIN_S / 2:  # inside the re-arm window
            await asyncio.sleep(0.0002)
        os.write(master, b"b")
        later = loop.time() + 0.02
        waiter = transport.read_waiter(later)
        assert transport._timer is not None and transport._timer.when() == later
        if waiter is not None:
            await waiter
        assert transport.take() == b"b"
        os.write(master, b"c")
        assert await transport.read(loop.time() + 0.05) == b"c"
        kept = transport._timer
        os.write(master, b"d")
        waiter = transport.read_waiter(loop.time() + 0.06)  # far from due: the timer stays
        assert transport._timer is kept
        if waiter is not None:
            await waiter
        assert transport.take() == b"d"


async def test_vanished_port_fails_the_pending_read(
    pty: Pty, serial_cls: type[SerialTransport]
) -> None:
    path = pty.path
    async with serial_cls(path) as transport:
        loop = asyncio.get_running_loop()
        reading = asyncio.create_task(transport.read(loop.time() + 5.0))
        await asyncio.sleep(0.01)
        pty.close_master()
        with pytest.raises(TransportError, match="port lost"):
            await reading
        with pytest.raises(TransportError):
            transport.write(b"\x00")


async def test_closed_transport_refuses(serial_cls: type[SerialTransport]) -> None:
    transport = serial_cls("/dev/null-never-opened")
    with pytest.raises(TransportError, match="not open"):
        transport.write(b"x")
    await transport.close()


def test_serial_factory_rejects_unknown_options() -> None:
    assert isinstance(SerialTransportFactory("/dev/ttyUSB0", 1_000_000, echo=True), SerialTransport)
    with pytest.raises(ConfigError, match="bogus"):
        SerialTransportFactory("/dev/ttyUSB0", 1_000_000, bogus=1)


def test_the_builtin_transports_are_plugins_of_the_transport_role() -> None:
    assert {"serial", "serial-posix", "pyserial-asyncio", "loopback"} <= set(
        available_transports())
    assert isinstance(create_transport("/dev/ttyUSB0"), SerialTransport)
    assert type(create_transport("pyserial-asyncio:/dev/ttyUSB0")) is PyserialAsyncioTransport
    assert type(create_transport("serial-posix:/dev/ttyUSB0")) is SerialTransport
    assert isinstance(create_transport("loopback:1-3"), LoopbackTransport)
    assert PluginManager().registry("transport")["loopback"][1] == "hexa"


class _Pigeon:
    """A third party's plugin offering a transport (a loopback chain under its own name)."""

    built: ClassVar[list[str]] = []

    @hookimpl
    def hexa_add_transports(self) -> dict[str, object]:
        def pigeon(port: str, baudrate: int = 1_000_000, **options: object) -> LoopbackTransport:
            _Pigeon.built.append(port)
            return LoopbackTransportFactory(port.replace("pigeon", "loopback"), baudrate)

        return {"pigeon": pigeon, "not-a-transport": lambda port, baudrate: object()}


def _with_pigeon(**options: object) -> PluginManager:
    plugins = PluginManager(**options)  # type: ignore[arg-type]
    plugins.register(_Pigeon(), "pigeon-plugin")
    return plugins


async def test_one_registry_serves_the_robot_scan_and_every_tool() -> None:
    plugins = _with_pigeon()
    transport = await open_transport("pigeon:1-3", plugins=plugins)
    try:
        assert isinstance(transport, LoopbackTransport) and transport.chain.ids == [1, 2, 3]
    finally:
        await transport.close()
    robot = Robot.from_config(HexaConfig(), port="pigeon:1-18", plugins=plugins)
    assert robot.backend.kind == "pigeon"
    assert _Pigeon.built[-1] == "pigeon:1-18"
    with pytest.raises(PluginError, match=r"not-a-transport.*not a hexa Transport"):
        create_transport("not-a-transport:x", plugins=plugins)


def test_a_blocked_transport_is_gone_from_the_registry() -> None:
    plugins = PluginManager(block=["transport:loopback"])
    assert "loopback" not in available_transports(plugins)
    with pytest.raises(PluginError, match="unknown transport 'loopback'"):
        create_transport("loopback:1-3", plugins=plugins)


def test_unknown_transport_lists_the_available_ones() -> None:
    with pytest.raises(PluginError, match=r"unknown transport 'carrier-pigeon'.*loopback.*serial"):
        get_transport_factory("carrier-pigeon")
    with pytest.raises(PluginError):
        create_transport("carrier-pigeon:coop")


@pytest.mark.parametrize(
    ("spec", "expected"),
    [
        ("/dev/ttyUSB0", ("serial", "/dev/ttyUSB0")),
        ("serial:/dev/ttyUSB0", ("serial", "/dev/ttyUSB0")),
        ("COM3", ("serial", "COM3")),
        ("socket://localhost:7000", ("serial", "socket://localhost:7000")),
        ("loopback", ("loopback", "loopback")),
        ("loopback:1-3", ("loopback", "loopback:1-3")),
    ],
)
def test_transport_specs(spec: str, expected: tuple[str, str]) -> None:
    assert split_spec(spec) == expected


async def test_open_transport_by_spec() -> None:
    transport = await open_transport("loopback:1-3", 1_000_000)
    try:
        assert isinstance(transport, LoopbackTransport)
        assert transport.chain.ids == [1, 2, 3]
    finally:
        await transport.close()
    with pytest.raises(TransportError, match="/dev/hexa-missing"):
        await open_transport("/dev/hexa-missing")
