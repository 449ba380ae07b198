"""The transport contract: a byte pipe to one half-duplex bus, owned by one bus actor.

Times are ``loop.time()`` values of the running event loop, so the same code runs on the
wall clock and in the twin's virtual time.
"""

from __future__ import annotations

import abc
import asyncio
from typing import Any, Protocol


class Transport(abc.ABC):
    """A byte pipe to a half-duplex Dynamixel bus.

    Subclasses implement the five primitives; the bus actor owns framing, timeouts, retries
    and statistics. A transport is used by exactly one task at a time (the bus actor).
    """

    port: str
    """What the transport is connected to, for messages (a device path, ``loopback:…``)."""
    baudrate: int
    echo: bool = False
    """True when the adapter echoes every request back before the reply."""
    queues_writes: bool = False
    """True when written bytes queue and go on the wire one after another, as a UART's
    transmit buffer sends them: a request written while an earlier one is still being sent
    follows it on the wire. The bus then need not wait out a request that gets no reply
    before writing the next one (see :class:`hexa.bus.transaction.TransactionRunner`)."""
    can_poll: bool = False
    """True when :meth:`poll` reads the port without the event loop (a spinning reply wait,
    :mod:`hexa.bus.wait`, needs it)."""
    has_read_waiter: bool = False
    """True when :meth:`read_waiter` and :meth:`take` offer :meth:`read` in two halves."""

    @abc.abstractmethod
    async def open(self) -> None:
        """Connect; raise :class:`hexa.errors.TransportError` naming the port on failure."""

    @abc.abstractmethod
    async def close(self) -> None:
        """Disconnect; idempotent."""

    @abc.abstractmethod
    def write(self, data: bytes) -> None:
        """Queue ``data`` for the wire without blocking."""

    def write_soon(self, data: bytes) -> None:
        """Queue ``data`` for the wire by the event loop's next iteration, in one write with
        whatever is written before then: for a request no reply comes to (a SYNC WRITE left
        queued), which the next request usually follows at once — one system call (one USB
        transfer) for both. By default it is :meth:`write`."""
        self.write(data)

    @abc.abstractmethod
    async def read(self, deadline: float) -> bytes:
        """Bytes received so far, waiting until at least one arrives or ``deadline`` passes
        (then ``b""``). Raises :class:`hexa.errors.TransportError` if the link is gone."""

    def read_waiter(self, deadline: float) -> asyncio.Future[None] | None:
        """The first half of :meth:`read` for a caller that awaits the future itself (the
        bus's READ on an idle line: no coroutine a reply): ``None`` when :meth:`read` would
        return at once (bytes in, or ``deadline`` passed), else a future done when it would;
        then :meth:`take` returns what :meth:`read` would have. Cancelling the future is
        harmless. Only where :attr:`has_read_waiter`."""
        raise NotImplementedError(f"{type(self).__name__} has no read waiter")

    def take(self) -> bytes:
        """The second half of :meth:`read` (after :meth:`read_waiter`): the bytes received
        so far, ``b""`` when none; raises :class:`hexa.errors.TransportError` if the link is
        gone with nothing left to hand over."""
        raise NotImplementedError(f"{type(self).__name__} has no read waiter")

    def poll(self) -> bytes:
        """Bytes received so far, read from the port at once without waiting (``b""`` when
        none). Only where ``can_poll``; raises :class:`hexa.errors.TransportError` if the
        link is gone."""
        raise NotImplementedError(f"{type(self).__name__} cannot be polled")

    @abc.abstractmethod
    def reset_input(self) -> None:
        """Discard bytes received and not yet read."""

    def drop_buffered(self) -> bool:
        """Discard the bytes this transport holds, read from the port and not yet handed to a
        :meth:`read`, without asking the driver; whether there were any. The bus calls it
        instead of :meth:`reset_input` when the line is quiet (the last reply came whole and
        nothing else is due), saving the driver flush. By default it is :meth:`reset_input`
        (and says there were none)."""
        self.reset_input()
        return False

    async def __aenter__(self) -> Transport:
        await self.open()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.close()


class TransportFactory(Protocol):
    """What a ``transport`` plugin offers (``hexa_add_transports``): builds a transport from a
    port string."""

    def __call__(self, port: str, baudrate: int, **options: Any) -> Transport: ...
