"""A submitted transaction with its progress, and the guard that keeps the transport to the
task holding the bus."""

from __future__ import annotations

import asyncio

from hexa.bus.retry import RetryPolicy
from hexa.protocol.packet import StatusPacket
from hexa.transports.base import Transport


class Transaction:
    """One submitted request: its packet, the reply it waits for, its caller's future (``None``
    when the caller runs it itself, or left it mid-way), and how far it has got, so that the
    actor can finish an attempt a cancelled caller left on the wire."""

    __slots__ = (
        "attempts", "bad_length", "corrupt_before", "deadline", "echo_left", "future",
        "on_wire", "only_corrupt", "optional", "packet", "reply_id", "reply_params", "retry",
        "t0", "timeout", "timeout_s",
    )

    def __init__(
        self,
        future: asyncio.Future[StatusPacket | None] | None,
        packet: bytes,
        reply_id: int | None,
        reply_params: int,
        retry: RetryPolicy | None,
        timeout: float | None,
        optional: bool,
    ) -> None:
        self.future = future
        self.packet = packet
        self.reply_id = reply_id
        self.reply_params = reply_params
        self.retry = retry
        self.timeout = timeout
        self.optional = optional
        self.attempts = 0
        """Attempts written to the wire so far."""
        self.t0 = 0.0
        """When the transaction started (for the latency histogram)."""
        self.timeout_s = 0.0
        """The reply timeout of each attempt."""
        self.on_wire = False
        """An attempt is written and its reply (or wire time) not yet waited out."""
        self.deadline = 0.0
        """When the attempt on the wire ends: its reply deadline, or its wire time."""
        self.echo_left = 0
        """Echoed request bytes still to skip."""
        self.corrupt_before = 0
        """The parser's corrupt count when the attempt was written."""
        self.bad_length = False
        """The attempt got a status of the right id but the wrong length."""
        self.only_corrupt = True
        """Every failed attempt so far was corrupt (none timed out)."""


class TransportGuard:
    """The bus's handle on its transport: wire operations refuse every task but the one that
    holds the bus — the actor, or a caller running a transaction on the idle bus itself."""

    __slots__ = ("_owner", "transport")

    def __init__(self, transport: Transport) -> None:
        self.transport = transport
        self._owner: asyncio.Task[object] | None = None

    def _check(self) -> None:
        if asyncio.current_task() is not self._owner:
            raise RuntimeError(
                f"{self.transport.port}: the transport belongs to its bus actor; "
                "submit transactions to the Bus instead"
            )

    def write(self, data: bytes) -> None:
        self._check()
        self.transport.write(data)

    async def read(self, deadline: float) -> bytes:
        self._check()
        return await self.transport.read(deadline)

    def reset_input(self) -> None:
        self._check()
        self.transport.reset_input()
