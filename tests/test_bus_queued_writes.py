"""A reply-less request on a transport that queues writes like a UART is not waited out.

The peer is a UART in front of the emulated chain, in virtual time: bytes written while
earlier ones are still being sent go on the wire after them; each request reaches the chain
as its last byte lands. It records every request's time on the wire and every request that
went on the wire while a reply could still come (the half-duplex rule).
"""

from __future__ import annotations

import asyncio

import pytest

from hexa.bus import Bus, Timing
from hexa.emulator.chain import ServoChain
from hexa.emulator.servo import EmulatedServo
from hexa.emulator.shaft import KinematicShaft
from hexa.sim.virtual_time import run_virtual
from hexa.transports.base import Transport

BYTE = 10e-6
"""One byte at 1 Mbaud."""
SYNC_3 = 8 + 3 * 3
"""A SYNC WRITE of three 2-byte goals."""
READ, STATUS_2 = 8, 8


class UartPeer(Transport):
    """The master's UART and the servo chain behind it (return delay 0)."""

    def __init__(self, *, queues_writes: bool = True, echo: bool = False) -> None:
        servos = [EmulatedServo(i, position=100 * i) for i in (1, 2, 3)]
        for servo in servos:
            servo.set("RETURN_DELAY_TIME", 0)
        KinematicShaft(servos)
        self.chain = ServoChain(servos, 1_000_000)
        self.port, self.baudrate = "uart", 1_000_000
        self.queues_writes, self.echo = queues_writes, echo
        self.on_wire: list[tuple[float, float, bytes]] = []
        """(first byte on the wire, last byte landed, request) per request."""
        self.collisions: list[bytes] = []
        self.closed_at: float | None = None
        self._tx_free = self._reply_until = 0.0
        self._buffer = bytearray()
        self._waiter: asyncio.Future[None] | None = None
        self._loop: asyncio.AbstractEventLoop | None = None

    async def open(self) -> None:
        self._loop = asyncio.get_running_loop()

    async def close(self) -> None:
        assert self._loop is not None
        self.closed_at = self._loop.time()

    def write(self, data: bytes) -> None:
        assert self._loop is not None
        start = max(self._loop.time(), self._tx_free)
        if start < self._reply_until - 1e-12:
            self.collisions.append(data)
        end = self._tx_free = start + len(data) * BYTE
        self.on_wire.append((start, end, data))
        if self.echo:
            self._loop.call_at(end, self._deliver, data)
        for reply in self.chain.receive(data, now=end):
            arrival = max(end + reply.delay_s, self._reply_until) + len(reply.data) * BYTE
            self._reply_until = self._tx_free = arrival
            self._loop.call_at(arrival, self._deliver, reply.data)

    def _deliver(self, data: bytes) -> None:
        self._buffer += data
        if self._waiter is not None and not self._waiter.done():
            self._waiter.set_result(None)

    async def read(self, deadline: float) -> bytes:
        loop = self._loop
        assert loop is not None
        if not self._buffer and loop.time() < deadline:
            self._waiter = loop.create_future()
            timer = loop.call_at(deadline, self._deliver, b"")
            try:
                await self._waiter
            finally:
                timer.cancel()
                self._waiter = None
        data = bytes(self._buffer)
        self._buffer.clear()
        return data

    def reset_input(self) -> None:
        self._buffer.clear()


def test_a_read_right_behind_a_sync_write_waits_on_the_wire_not_in_the_bus() -> None:
    async def main() -> None:
        peer = UartPeer()
        async with Bus(peer, return_delay_s=0.0) as bus:
            loop = asyncio.get_running_loop()
            t0 = loop.time()
            await bus.sync_write("GOAL_POSITION", {1: 500, 2: 501, 3: 502})
            assert loop.time() == t0  # written, not waited out: no servo answers it
            assert await bus.read(2, "PRESENT_POSITION") == 200
            assert loop.time() == pytest.approx(t0 + (SYNC_3 + READ + STATUS_2) * BYTE)
        (sync_start, sync_end, _), (read_start, _, _) = peer.on_wire
        assert sync_start == t0 and read_start == pytest.approx(sync_end)
        assert peer.collisions == []
        assert peer.chain.servo(3).get("GOAL_POSITION") == 502

    run_virtual(main())


def test_the_reply_deadline_counts_from_when_the_queued_bytes_are_out() -> None:
    """A timeout of 176 µs (no fixed margin) is shorter than the SYNC WRITE + READ + reply
    (330 µs): counted from the READ's write it would expire before the reply came."""

    async def main() -> None:
        peer = UartPeer()
        timing = Timing(margin_s=0.0, margin_factor=0.1)
        async with Bus(peer, return_delay_s=0.0, timing=timing) as bus:
            await bus.sync_write("GOAL_POSITION", {1: 500, 2: 501, 3: 502})
            assert await bus.read(1, "PRESENT_POSITION") == 100
            assert bus.stats.timeouts == 0

    run_virtual(main())


def test_only_one_reply_less_request_waits_in_the_queue() -> None:
    async def main() -> None:
        peer = UartPeer()
        async with Bus(peer, return_delay_s=0.0) as bus:
            loop = asyncio.get_running_loop()
            t0 = loop.time()
            for goal in (500, 501, 502):
                await bus.sync_write("GOAL_POSITION", {1: goal, 2: goal, 3: goal})
            # the second and third were written once the one before had cleared the line
            assert loop.time() == pytest.approx(t0 + 2 * SYNC_3 * BYTE)
        starts = [start for start, _, _ in peer.on_wire]
        assert starts == pytest.approx([t0 + k * SYNC_3 * BYTE for k in range(3)])
        assert peer.collisions == []

    run_virtual(main())


@pytest.mark.parametrize(("queues", "echo"), [(False, False), (True, True)])
def test_otherwise_a_reply_less_request_is_waited_out(queues: bool, echo: bool) -> None:
    """Without a queueing transport, or with an echo to swallow, the bus waits as before."""

    async def main() -> None:
        peer = UartPeer(queues_writes=queues, echo=echo)
        async with Bus(peer, return_delay_s=0.0) as bus:
            loop = asyncio.get_running_loop()
            t0 = loop.time()
            await bus.sync_write("GOAL_POSITION", {1: 500, 2: 501, 3: 502})
            assert loop.time() - t0 >= SYNC_3 * BYTE - 1e-12
            assert await bus.read(3, "PRESENT_POSITION") == 300
        assert peer.collisions == []

    run_virtual(main())


def test_closing_the_bus_lets_a_queued_request_reach_the_wire_first() -> None:
    async def main() -> None:
        peer = UartPeer()
        bus = Bus(peer, return_delay_s=0.0)
        await bus.start()
        t0 = asyncio.get_running_loop().time()
        await bus.sync_write("GOAL_POSITION", {1: 500, 2: 501, 3: 502})
        await bus.aclose()
        assert peer.closed_at is not None
        assert peer.closed_at >= t0 + SYNC_3 * BYTE - 1e-12

    run_virtual(main())
