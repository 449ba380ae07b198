"""An in-process transport wired straight to an emulated servo chain.

Timing uses only the running loop's clock and timers (``loop.time()``, ``call_at``), so the
same transport runs on the wall clock and under the twin's virtual-time loop. With wire
timing a request occupies the line for ``len × 10 / baud`` seconds, each reply starts its
servo's return delay after the request ended, and its bytes land in the read buffer once
they have all crossed the line. Replies share the half-duplex line: they never overlap.
"""

from __future__ import annotations

import asyncio
import math
from collections import deque
from collections.abc import Callable
from typing import Any

from hexa.emulator.chain import ServoChain, parse_ids
from hexa.emulator.line import Line
from hexa.errors import ConfigError, TransportError
from hexa.transports.base import Transport

_SAME_INSTANT_S = 1e-9
"""Replies due within this of a delivery are delivered with it (timer rounding)."""
DEFAULT_IDS = "1-18"
"""The servos of ``loopback`` without an id list: one hexapod."""


class LoopbackTransport(Transport):
    """A :class:`~hexa.transports.base.Transport` whose far end is ``chain``.

    A request reaches the chain as it is written, handled as of the instant its last byte
    lands (``now`` = end of its wire time; a shaft model refreshes itself to that instant),
    so its replies and their arrival times are known at once; they wait in a queue and land
    in the read buffer at their arrival. A read waits for the first arrival with one timer,
    or, on a :class:`~hexa.sim.virtual_time.VirtualTimeLoop` with nothing else due before it,
    moves the clock straight there (``jump_to``) without leaving the caller's task.
    """

    def __init__(
        self, chain: Line, *, wire_timing: bool = True, port: str = "loopback"
    ) -> None:
        self.chain = chain
        self.port = port
        self.baudrate = chain.baudrate
        self.wire_timing = wire_timing
        self._loop: asyncio.AbstractEventLoop | None = None
        self._jump: Callable[[float], bool] | None = None
        self._buffer = bytearray()
        self._pending: deque[tuple[float, bytes]] = deque()
        """Replies on their way: (arrival time, bytes), in arrival order."""
        self._waiter: asyncio.Future[None] | None = None
        self._line_free_at = 0.0

    @property
    def is_open(self) -> bool:
        return self._loop is not None

    async def open(self) -> None:
        self._loop = loop = asyncio.get_running_loop()
        self._jump = getattr(loop, "jump_to", None) if self.wire_timing else None
        self._line_free_at = loop.time()

    async def close(self) -> None:
        self._pending.clear()
        self._loop = None
        self._buffer.clear()
        self._wake()

    def write(self, data: bytes) -> None:
        loop = self._loop
        if loop is None:
            raise TransportError("not open", port=self.port)
        if not data:
            return
        request = bytes(data)
        now = loop.time()
        chain = self.chain
        if not self.wire_timing:
            for reply in chain.receive(request, now):
                self._pending.append((now, reply.data))
            self._wake()
            return
        byte_time = chain.byte_time_s
        start = now
        line_free = self._line_free_at
        if line_free > now:
            # The line is busy only while reply bytes cross it, not while a servo waits out
            # its (possibly fault-delayed) return delay.
            for arrival, reply_bytes in self._pending:
                if arrival - len(reply_bytes) * byte_time <= now < arrival:
                    start = arrival
        end = start + len(request) * byte_time
        if end > line_free:  # max(end, line_free)
            line_free = end
        for reply in chain.receive(request, end):
            reply_data = reply.data
            first = end + reply.delay_s  # max(end + delay, line_free): the reply's first byte
            if line_free > first:
                first = line_free
            line_free = first + len(reply_data) * byte_time
            self._pending.append((line_free, reply_data))
        self._line_free_at = line_free
        waiter = self._waiter  # a reader waiting for the deadline re-arms for this reply
        if waiter is not None and not waiter.done():
            waiter.set_result(None)

    async def read(self, deadline: float) -> bytes:
        loop = self._require_open()
        pending = self._pending
        while True:
            now = loop.time()
            if pending and pending[0][0] <= now + _SAME_INSTANT_S:  # (_land's own test)
                self._land(now)
            if self._buffer or now >= deadline:
                break
            first = pending[0][0] if pending else math.inf
            if first <= deadline and self._jump is not None and self._jump(first):
                self._land(first)
                break
            await self._wait(loop, min(first, deadline))
            self._require_open()
        data = bytes(self._buffer)
        self._buffer.clear()
        return data

    async def __aenter__(self) -> LoopbackTransport:
        await self.open()
        return self

    def reset_input(self) -> None:
        if self._pending and self._loop is not None:
            self._land(self._loop.time())
        self._buffer.clear()

    def _land(self, now: float) -> None:
        """Move the replies that have arrived by ``now`` into the read buffer."""
        pending, due = self._pending, now + _SAME_INSTANT_S
        while pending and pending[0][0] <= due:
            self._buffer += pending.popleft()[1]

    async def _wait(self, loop: asyncio.AbstractEventLoop, until: float) -> None:
        waiter = self._waiter = loop.create_future()
        timer = loop.call_at(until, _expire, waiter)
        try:
            await waiter
        finally:
            self._waiter = None
            timer.cancel()

    def _wake(self) -> None:
        waiter = self._waiter
        if waiter is not None and not waiter.done():
            waiter.set_result(None)

    def _require_open(self) -> asyncio.AbstractEventLoop:
        if self._loop is None:
            raise TransportError("not open", port=self.port)
        return self._loop


def _expire(waiter: asyncio.Future[None]) -> None:
    if not waiter.done():
        waiter.set_result(None)


def LoopbackTransportFactory(
    port: str, baudrate: int = 1_000_000, **options: Any
) -> LoopbackTransport:
    """Build a loopback transport from ``"loopback"`` or ``"loopback:1-18,20"``.

    The chain holds one AX-12A per id, moved by a KinematicShaft, at ``baudrate``. Option
    ``wire_timing`` (default True) is passed on. Raises :class:`ConfigError` on a bad id list.
    """
    scheme, _, spec = port.partition(":")
    if scheme != "loopback":
        raise ConfigError(f"{port!r} is not a loopback port (loopback:IDS)", field="port")
    try:
        ids = parse_ids(spec or DEFAULT_IDS)
    except ValueError as exc:
        raise ConfigError(str(exc), field="port") from None
    chain = ServoChain.kinematic(ids, baudrate)
    return LoopbackTransport(
        chain, wire_timing=bool(options.get("wire_timing", True)), port=port
    )
