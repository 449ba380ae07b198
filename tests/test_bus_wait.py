"""The bus's reply wait (``bus.wait``): every mode gives the replies sleeping gives, against the
emulator ``hexa emulate`` runs, on both serial transports. Asserts on results, never timing."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

from hexa.bus import Bus
from hexa.bus.timing import Timing
from hexa.bus.wait import WAIT_MODES, ReplyWait, check_mode
from hexa.config.models import HexaConfig
from hexa.emulator import ServoChain
from hexa.emulator.pty import PtyEmulator
from hexa.errors import BusTimeout
from hexa.protocol.packet import BROADCAST_ID
from hexa.transports.loopback import LoopbackTransport
from hexa.transports.serial import SerialTransport
from hexa.transports.serial_asyncio import PyserialAsyncioTransport

IDS = (1, 2, 3)


@pytest.fixture(scope="module")
def link(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    path = str(tmp_path_factory.mktemp("wait") / "ttyAX")
    with PtyEmulator(ServoChain.kinematic(IDS), path, wire_timing=True):
        yield path


@pytest.fixture(params=[SerialTransport, PyserialAsyncioTransport],
                ids=["serial-posix", "pyserial-asyncio"])
def serial_cls(request: pytest.FixtureRequest) -> type[SerialTransport]:
    return request.param  # type: ignore[no-any-return]


async def _session(link: str, cls: type[SerialTransport], mode: str) -> list[object]:
    """A fixed series of transactions; what each returned."""
    out: list[object] = []
    # a wide reply margin: the emulator's thread shares this process's GIL, which a spinning
    # wait holds for up to the interpreter's switch interval (5 ms) on a loaded machine
    async with Bus(cls(link), wait=mode, timing=Timing(margin_s=0.05)) as bus:
        assert bus.wait_mode == mode
        await bus.write(BROADCAST_ID, "RETURN_DELAY_TIME", 0)
        for sid in IDS:
            out.append(await bus.ping(sid))
            out.append(await bus.read(sid, "MODEL_NUMBER"))
            out.append(await bus.read(sid, "ID"))
            await bus.write(sid, "GOAL_POSITION", 500 + 10 * sid)
        await bus.sync_write("GOAL_POSITION", {sid: 400 + sid for sid in IDS})
        for sid in IDS:
            out.append(await bus.read(sid, "GOAL_POSITION"))
            out.append(await bus.read_bytes(sid, 0, 6))
        try:
            await bus.read(9, "ID")  # nobody answers: the same timeout in every mode
        except BusTimeout as exc:
            out.append(("timeout", exc.servo_id))
        out.append(bus.stats.failures)  # retries may differ on a loaded machine: not results
    return out


@pytest.mark.parametrize("mode", [m for m in WAIT_MODES if m != "sleep"])
async def test_every_wait_gives_the_replies_sleep_gives(
    link: str, serial_cls: type[SerialTransport], mode: str
) -> None:
    slept = await _session(link, serial_cls, "sleep")
    assert await _session(link, serial_cls, mode) == slept
    assert ("timeout", 9) in slept


async def test_poll_returns_what_the_far_end_wrote(serial_cls: type[SerialTransport]) -> None:
    master, slave = os.openpty()
    try:
        transport = serial_cls(os.ttyname(slave))
        await transport.open()
        try:
            assert transport.can_poll
            assert transport.poll() == b""
            os.write(master, b"\xff\xff\x01\x02\x00\xfc")
            got = b""
            for _ in range(100_000):
                got += transport.poll()
                if len(got) == 6:
                    break
            assert got == b"\xff\xff\x01\x02\x00\xfc"
        finally:
            await transport.close()
    finally:
        os.close(master)
        os.close(slave)


def test_a_transport_that_cannot_be_polled_is_slept_on() -> None:
    transport = LoopbackTransport(ServoChain.kinematic([1]))
    assert ReplyWait.for_transport("spin", transport) is None
    assert Bus(transport, wait="spin").wait_mode == "sleep"


def test_unknown_wait_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match="sleep, spin, hybrid"):
        check_mode("busy")
    with pytest.raises(ValueError, match="bus wait"):
        Bus(LoopbackTransport(ServoChain.kinematic([1])), wait="busy")


def test_the_config_field_takes_each_mode(tmp_path: Path) -> None:
    assert HexaConfig().bus.wait == "sleep"
    for mode in WAIT_MODES:
        assert HexaConfig.model_validate({"bus": {"wait": mode}}).bus.wait == mode
    with pytest.raises(ValueError):
        HexaConfig.model_validate({"bus": {"wait": "busy"}})


def test_the_reply_window_is_wire_time_return_delay_latency_and_margin() -> None:
    wait = ReplyWait("spin", margin_s=100e-6)
    # 8-byte request + 8-byte reply at 1 Mbaud: 160 µs; return delay 20 µs; latency 1 ms twice
    assert wait.window(8, 8, 1_000_000, 20e-6, 1e-3) == pytest.approx(160e-6 + 20e-6 + 2e-3
                                                                       + 100e-6)
