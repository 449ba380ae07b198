"""An in-process transport wired straight to an emulated servo chain.

Timing uses only the running loop's clock and timers (``loop.time()``, ``call_at``), so the
same transport runs on the wall clock and under the twin's virtual-time loop. With wire
timing a request occupies the line for ``len × 10 / baud`` seconds, each reply starts its
servo's return delay after the request ended, and its bytes land in the read buffer once
they have all crossed the line. Replies share the half-duplex line: they never overlap.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from functools import partial
from typing import Any

from hexa.emulator.chain import ServoChain, parse_ids
from hexa.errors import ConfigError, TransportError
from hexa.transports.base import Transport

DEFAULT_IDS = "1-18"
"""The servos of ``loopback`` without an id list: one hexapod."""


class LoopbackTransport(Transport):
    """A :class:`~hexa.transports.base.Transport` whose far end is ``chain``."""

    def __init__(
        self, chain: ServoChain, *, wire_timing: bool = True, port: str = "loopback"
    ) -> None:
        self.chain = chain
        self.port = port
        self.baudrate = chain.baudrate
        self.wire_timing = wire_timing
        self._loop: asyncio.AbstractEventLoop | None = None
        self._buffer = bytearray()
        self._arrived = asyncio.Event()
        self._timers: set[asyncio.TimerHandle | asyncio.Handle] = set()
        self._line_free_at = 0.0

    @property
    def is_open(self) -> bool:
        return self._loop is not None

    async def open(self) -> None:
        self._loop = asyncio.get_running_loop()
        self._line_free_at = self._loop.time()

    async def close(self) -> None:
        for handle in self._timers:
            handle.cancel()
        self._timers.clear()
        self._loop = None
        self._buffer.clear()
        self._arrived.set()

    def write(self, data: bytes) -> None:
        loop = self._require_open()
        if not data:
            return
        request = bytes(data)
        if not self.wire_timing:
            self._soon(loop, partial(self._request_done, request, loop.time()))
            return
        start = max(loop.time(), self._line_free_at)
        end = start + len(request) * self.chain.byte_time_s
        self._line_free_at = end
        self._at(loop, end, partial(self._request_done, request, end))

    async def read(self, deadline: float) -> bytes:
        loop = self._require_open()
        if not self._buffer and loop.time() < deadline:
            self._arrived.clear()
            try:
                async with asyncio.timeout_at(deadline):
                    await self._arrived.wait()
            except TimeoutError:
                pass
            self._require_open()
        data = bytes(self._buffer)
        self._buffer.clear()
        return data

    async def __aenter__(self) -> LoopbackTransport:
        await self.open()
        return self

    def reset_input(self) -> None:
        self._buffer.clear()

    def _request_done(self, request: bytes, end: float) -> None:
        loop = self._loop
        if loop is None:
            return
        replies = self.chain.receive(request, now=end)
        for reply in replies:
            if not self.wire_timing:
                self._soon(loop, partial(self._deliver, reply.data))
                continue
            start = max(end + reply.delay_s, self._line_free_at)
            arrival = start + len(reply.data) * self.chain.byte_time_s
            self._line_free_at = arrival
            self._at(loop, arrival, partial(self._deliver, reply.data))

    def _deliver(self, data: bytes) -> None:
        if self._loop is None:
            return
        self._buffer += data
        self._arrived.set()

    def _at(self, loop: asyncio.AbstractEventLoop, when: float, fn: Callable[[], None]) -> None:
        handle: asyncio.TimerHandle | None = None

        def run() -> None:
            self._timers.discard(handle)
            fn()

        handle = loop.call_at(when, run)
        self._timers.add(handle)

    def _soon(self, loop: asyncio.AbstractEventLoop, fn: Callable[[], None]) -> None:
        handle: asyncio.Handle | None = None

        def run() -> None:
            self._timers.discard(handle)
            fn()

        handle = loop.call_soon(run)
        self._timers.add(handle)

    def _require_open(self) -> asyncio.AbstractEventLoop:
        if self._loop is None:
            raise TransportError("not open", port=self.port)
        return self._loop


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
