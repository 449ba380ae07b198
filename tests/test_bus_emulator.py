"""The bus against the AX-12A emulator: in process (loopback, virtual time) and over a pty."""

from __future__ import annotations

import asyncio
import dataclasses
from collections.abc import Iterator
from pathlib import Path

import pytest

from hexa.bus import Bus, RetryPolicy, Timing, transaction_wire_time
from hexa.emulator import EmulatedServo, Frame, Reply, ServoChain
from hexa.emulator.pty import PtyEmulator
from hexa.errors import BusTimeout, ConfigError, TransportError
from hexa.protocol.packet import BROADCAST_ID
from hexa.sim.virtual_time import run_virtual
from hexa.transports.loopback import LoopbackTransport
from hexa.transports.serial import SerialTransport


class CheckedLoopback(LoopbackTransport):
    """The loopback link, recording any request written while the line is still busy."""

    def __init__(self, chain: ServoChain) -> None:
        super().__init__(chain)
        self.overlaps: list[bytes] = []

    def write(self, data: bytes) -> None:
        loop = asyncio.get_running_loop()
        if loop.time() < self._line_free_at - 1e-9:
            self.overlaps.append(bytes(data))
        super().write(data)


class CorruptFirst:
    """Emulator fault: the first ``count`` replies get a bad checksum, later ones pass."""

    def __init__(self, count: int) -> None:
        self.count = count

    def on_reply(self, servo: EmulatedServo, frame: Frame, reply: Reply, now: float) -> Reply:
        if self.count <= 0:
            return reply
        self.count -= 1
        return dataclasses.replace(reply, data=reply.data[:-1] + bytes((reply.data[-1] ^ 1,)))


def test_ping_read_write_on_the_emulator() -> None:
    async def main() -> None:
        chain = ServoChain.kinematic(range(1, 19))
        async with Bus(CheckedLoopback(chain)) as bus:
            for servo_id in range(1, 19):
                assert (await bus.ping(servo_id)).error == 0
                assert await bus.read(servo_id, "MODEL_NUMBER") == 12
            await bus.write(4, "GOAL_POSITION", 700)
            assert await bus.read(4, "GOAL_POSITION") == 700
            await bus.reg_write(5, "GOAL_POSITION", 300)
            assert await bus.read(5, "REGISTERED") == 1
            assert await bus.action() is None
            assert await bus.read(5, "GOAL_POSITION") == 300
        assert bus.stats.timeouts == 0

    run_virtual(main())


def test_transaction_takes_its_wire_time_on_the_emulator() -> None:
    async def main() -> None:
        chain = ServoChain.kinematic([1, 2])
        chain.servo(2).set("RETURN_DELAY_TIME", 0)
        async with Bus(LoopbackTransport(chain), return_delays={2: 0.0}) as bus:
            loop = asyncio.get_running_loop()
            for servo_id, delay in ((1, 500e-6), (2, 0.0)):
                t0 = loop.time()
                await bus.read(servo_id, "PRESENT_POSITION")
                assert loop.time() - t0 == pytest.approx(
                    transaction_wire_time(8, 8, 1_000_000, delay)
                )

    run_virtual(main())


def test_absent_id_times_out_after_every_attempt() -> None:
    async def main() -> None:
        async with Bus(LoopbackTransport(ServoChain.kinematic([1]))) as bus:
            loop = asyncio.get_running_loop()
            t0 = loop.time()
            with pytest.raises(BusTimeout) as info:
                await bus.read(9, "PRESENT_POSITION")
            assert loop.time() - t0 == pytest.approx(3 * bus.timeout_for(8, 9, 2))
        assert info.value.servo_id == 9 and bus.stats.retries == 2

    run_virtual(main())


def test_corrupted_reply_is_retried_on_the_emulator() -> None:
    async def main() -> None:
        chain = ServoChain.kinematic([1])
        chain.faults = CorruptFirst(1)
        async with Bus(LoopbackTransport(chain)) as bus:
            assert await bus.read(1, "MODEL_NUMBER") == 12
        assert (bus.stats.retries, bus.stats.corrupt) == (1, 1)

    run_virtual(main())


def test_status_return_level_written_through_the_bus() -> None:
    async def main() -> None:
        chain = ServoChain.kinematic([1, 2, 3])
        async with Bus(LoopbackTransport(chain)) as bus:
            await bus.write(1, "STATUS_RETURN_LEVEL", 1)
            assert await bus.write(1, "LED", 1) is None
            assert await bus.read(1, "LED") == 1
            await bus.write(BROADCAST_ID, "STATUS_RETURN_LEVEL", 0)
            assert bus.status_return_level(2) == 0
            assert await bus.write(2, "GOAL_POSITION", 100) is None
            assert (await bus.ping(3)).servo_id == 3
            with pytest.raises(ConfigError):
                await bus.read(3, "GOAL_POSITION")
            await bus.write(BROADCAST_ID, "STATUS_RETURN_LEVEL", 2)
            assert await bus.read(2, "GOAL_POSITION") == 100
        assert chain.servo(1).get("STATUS_RETURN_LEVEL") == 2
        assert bus.stats.timeouts == 0

    run_virtual(main())


def test_sync_write_then_read_back() -> None:
    async def main() -> None:
        chain = ServoChain.kinematic(range(1, 7))
        async with Bus(LoopbackTransport(chain)) as bus:
            goals = {i: 100 * i for i in range(1, 7)}
            await bus.sync_write("GOAL_POSITION", goals)
            assert {i: await bus.read(i, "GOAL_POSITION") for i in goals} == goals

    run_virtual(main())


def test_factory_reset_answers_from_the_old_id() -> None:
    async def main() -> None:
        chain = ServoChain.kinematic([5])
        async with Bus(LoopbackTransport(chain)) as bus:
            await bus.write(5, "RETURN_DELAY_TIME", 0)
            status = await bus.factory_reset(5)
            assert status is not None and status.servo_id == 5
            assert (await bus.ping(1)).servo_id == 1
            assert bus.return_delay(5) == pytest.approx(500e-6)

    run_virtual(main())


def test_concurrent_callers_share_the_line_one_at_a_time() -> None:
    async def main() -> None:
        chain = ServoChain.kinematic(range(1, 19))
        link = CheckedLoopback(chain)
        async with Bus(link) as bus:

            async def leg(ids: range) -> list[int]:
                return [await bus.read(i, "MODEL_NUMBER") for i in ids for _ in range(5)]

            results = await asyncio.gather(*(leg(range(k, k + 3)) for k in range(1, 19, 3)))
        assert all(r == [12] * 15 for r in results)
        assert link.overlaps == []
        assert bus.stats.transactions == 90

    run_virtual(main())


# -- over a real pseudo-terminal ---------------------------------------------------------------


@pytest.fixture
def pty_link(tmp_path: Path) -> Iterator[tuple[str, PtyEmulator]]:
    path = str(tmp_path / "ttyAX")
    with PtyEmulator(ServoChain.kinematic(range(1, 7)), path) as emulator:
        yield path, emulator


PTY_TIMING = Timing(margin_s=0.05)
"""A thread on a busy host answers late now and then; these tests check behaviour, not speed."""


async def test_bus_over_a_pty(pty_link: tuple[str, PtyEmulator]) -> None:
    path, _ = pty_link
    async with Bus(SerialTransport(path), timing=PTY_TIMING) as bus:
        for servo_id in range(1, 7):
            assert await bus.read(servo_id, "MODEL_NUMBER") == 12
        await bus.sync_write("GOAL_POSITION", {1: 200, 2: 800})
        assert await bus.read(2, "GOAL_POSITION") == 800
        results = await asyncio.gather(*(bus.ping(i) for i in range(1, 7) for _ in range(4)))
        assert [s.servo_id for s in results] == [i for i in range(1, 7) for _ in range(4)]
        with pytest.raises(BusTimeout):
            await bus.ping(42)
    assert bus.stats.corrupt == 0


async def test_pty_vanishing_fails_the_caller(pty_link: tuple[str, PtyEmulator]) -> None:
    path, emulator = pty_link
    async with Bus(SerialTransport(path), timing=PTY_TIMING, retry=RetryPolicy(1)) as bus:
        await bus.ping(1)
        emulator.stop()
        with pytest.raises(TransportError):
            for _ in range(50):  # the loss shows on the next read or write
                await bus.ping(1)
