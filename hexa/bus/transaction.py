"""A submitted transaction, and the guard that keeps the transport to the actor task."""

from __future__ import annotations

import asyncio

from hexa.bus.retry import RetryPolicy
from hexa.protocol.packet import StatusPacket
from hexa.transports.base import Transport


class Transaction:
    """One submitted request: its packet, the reply it waits for, and its caller's future."""

    __slots__ = ("future", "optional", "packet", "reply_id", "reply_params", "retry", "timeout")

    def __init__(
        self,
        future: asyncio.Future[StatusPacket | None],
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


class TransportGuard:
    """The bus's handle on its transport: wire operations refuse every task but the actor."""

    __slots__ = ("_owner", "transport")

    def __init__(self, transport: Transport) -> None:
        self.transport = transport
        self._owner: asyncio.Task[None] | None = None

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
