"""Servo operations on top of ``transact``: ping, read, write, REG WRITE/ACTION, SYNC WRITE.

They build the instruction packet, decide from each servo's Status Return Level whether a
reply comes back, and decode the reply. Error bits are never dropped: they stay on the
returned status packet, in :meth:`Bus.last_error` and ``stats.servo_errors``, and raise
:class:`~hexa.errors.ServoError` when ``raise_on_error`` is set.
"""

from __future__ import annotations

import abc
import asyncio
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from hexa.bus.retry import RetryPolicy
from hexa.bus.timing import return_delay_from_register
from hexa.errors import ConfigError, ProtocolError, ServoError
from hexa.protocol.codec import PROTOCOL1, Codec
from hexa.protocol.control_table import Access, ControlTable, Register
from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import BROADCAST_ID, StatusPacket


def raise_for_error(status: StatusPacket, codec: Codec = PROTOCOL1) -> StatusPacket:
    """Return ``status``, or raise :class:`ServoError` naming its flags (as ``codec`` reads the
    error byte) if any error bit is set."""
    if status.error:
        raise ServoError(status.servo_id, codec.error_flags(status.error))
    return status


_READS = frozenset({Instruction.READ, Instruction.SYNC_READ, Instruction.FAST_SYNC_READ,
                    Instruction.BULK_READ})
"""Instructions a servo answers from Status Return Level 1."""
_NOTED = frozenset({"STATUS_RETURN_LEVEL", "RETURN_DELAY_TIME"})
"""Registers whose writes change what the bus assumes of a servo (see ``_note_write``)."""


class BusOperations(abc.ABC):
    """The servo-level operations of :class:`hexa.bus.Bus`."""

    control_table: ControlTable
    codec: Codec
    raise_on_error: bool

    @abc.abstractmethod
    async def transact(
        self,
        packet: bytes,
        reply_id: int | None,
        reply_params: int,
        *,
        retry: RetryPolicy | None = None,
        timeout: float | None = None,
        optional: bool = False,
    ) -> StatusPacket | None: ...

    @abc.abstractmethod
    async def transact_replies(
        self,
        packet: bytes,
        expect: tuple[tuple[int, int], ...],
        *,
        retry: RetryPolicy | None = None,
        timeout: float | None = None,
    ) -> list[StatusPacket]: ...

    @abc.abstractmethod
    def status_return_level(self, servo_id: int) -> int: ...

    @abc.abstractmethod
    def set_status_return_level(self, servo_id: int, level: int) -> None: ...

    @abc.abstractmethod
    def set_return_delay(self, servo_id: int, seconds: float) -> None: ...

    @abc.abstractmethod
    def last_error(self, servo_id: int) -> int:
        """The error byte of ``servo_id``'s latest status packet (0 before any): what the
        run's safety watchdog and a gait's overload watch judge, so every bus has it."""

    @abc.abstractmethod
    def _forget(self, servo_id: int) -> None:
        """Drop per-servo settings of ``servo_id`` (after a factory reset)."""

    @abc.abstractmethod
    def _rename(self, old_id: int, new_id: int) -> None:
        """Move per-servo settings of ``old_id`` to ``new_id`` (after writing ID)."""

    # -- helpers --------------------------------------------------------------------------

    def register(self, register: Register | str) -> Register:
        """The :class:`Register` named ``register`` (case-insensitive), or ``register`` itself."""
        if isinstance(register, Register):
            return register
        try:
            return self.control_table[register.upper()]
        except KeyError:
            name = self.control_table.name
            raise ValueError(f"unknown register {register!r} of {name}") from None

    def replies(self, servo_id: int, instruction: Instruction) -> bool:
        """Whether ``servo_id`` answers ``instruction`` at its Status Return Level."""
        if servo_id == BROADCAST_ID:
            return False
        level = self.status_return_level(servo_id)
        if instruction is Instruction.PING or level >= 2:
            return True
        return level == 1 and instruction in _READS

    def _checked(self, status: StatusPacket, raise_on_error: bool | None) -> StatusPacket:
        if self.raise_on_error if raise_on_error is None else raise_on_error:
            raise_for_error(status, self.codec)
        return status

    def _writable(self, register: Register | str, value: int) -> tuple[Register, bytes]:
        reg = self.register(register)
        if not reg.writable:
            raise ValueError(f"{reg.name} is read-only")
        reg.check(value)
        return reg, value.to_bytes(reg.size, "little")

    def _note_write(self, servo_id: int, reg: Register, value: int) -> None:
        if reg.name == "STATUS_RETURN_LEVEL":
            self.set_status_return_level(servo_id, value)
        elif reg.name == "RETURN_DELAY_TIME":
            self.set_return_delay(servo_id, return_delay_from_register(value))

    # -- operations -----------------------------------------------------------------------

    async def ping(self, servo_id: int, *, raise_on_error: bool | None = None) -> StatusPacket:
        """PING ``servo_id``; its status packet (it answers at every Status Return Level).

        Raises :class:`~hexa.errors.BusTimeout` when nobody answers.
        """
        codec = self.codec
        codec.check_id(servo_id)
        status = await self.transact(codec.ping(servo_id), servo_id, codec.ping_params)
        assert status is not None
        return self._checked(status, raise_on_error)

    async def read_bytes(
        self, servo_id: int, address: int, count: int, *, raise_on_error: bool | None = None
    ) -> bytes:
        """``count`` bytes of the control table from ``address``.

        Raises :class:`ConfigError` if the servo's Status Return Level is 0 (no READ reply).
        """
        packet = self.codec.read(servo_id, address, count)
        if self.status_return_level(servo_id) < 1:  # what replies() says of a READ
            raise ConfigError(
                f"servo {servo_id}: Status Return Level 0 returns nothing to READ",
                field="status_return_level",
            )
        status = await self.transact(packet, servo_id, count)
        assert status is not None
        return self._checked(status, raise_on_error).params

    async def read(
        self, servo_id: int, register: Register | str, *, raise_on_error: bool | None = None
    ) -> int:
        """The value of ``register`` (decoded little-endian by its size)."""
        reg = register if type(register) is Register else self.register(register)
        data = await self.read_bytes(servo_id, reg.address, reg.size, raise_on_error=raise_on_error)
        return int.from_bytes(data, "little")

    async def _write_like(
        self,
        instruction: Instruction,
        servo_id: int,
        address: int,
        data: bytes,
        raise_on_error: bool | None,
        reply_id: int | None = None,
        optional: bool = False,
    ) -> StatusPacket | None:
        packet = self.codec.write(
            servo_id, address, data, registered=instruction is Instruction.REG_WRITE)
        if reply_id is None and self.replies(servo_id, instruction):
            reply_id = servo_id
        status = await self.transact(packet, reply_id, 0, optional=optional)
        return None if status is None else self._checked(status, raise_on_error)

    async def write_bytes(
        self, servo_id: int, address: int, data: bytes, *, raise_on_error: bool | None = None
    ) -> StatusPacket | None:
        """WRITE raw ``data`` at ``address``; the status packet, or ``None`` when none comes."""
        return await self._write_like(Instruction.WRITE, servo_id, address, data, raise_on_error)

    async def write(
        self,
        servo_id: int,
        register: Register | str,
        value: int,
        *,
        raise_on_error: bool | None = None,
    ) -> StatusPacket | None:
        """WRITE ``value`` to ``register`` (``BROADCAST_ID`` for all servos).

        Returns the status packet, or ``None`` for a broadcast or below Status Return
        Level 2. Writing STATUS_RETURN_LEVEL, RETURN_DELAY_TIME or ID also updates the
        bus's per-servo settings. Raises ``ValueError`` for a read-only register or a value
        out of range.
        """
        reg, data = self._writable(register, value)
        reply_id: int | None = None
        optional = False
        unicast = servo_id != BROADCAST_ID
        if unicast and reg.name == "STATUS_RETURN_LEVEL":
            old = self.status_return_level(servo_id)
            # the servo may apply the new level before or after answering: accept both
            reply_id = servo_id if max(old, value) >= 2 else None
            optional = min(old, value) < 2
        elif unicast and reg.name == "ID":
            optional = True  # answered from the old id, though some firmware may differ
        status = await self._write_like(
            Instruction.WRITE, servo_id, reg.address, data, raise_on_error, reply_id, optional
        )
        if reg.name == "ID" and unicast:
            self._rename(servo_id, value)
        self._note_write(servo_id, reg, value)
        return status

    async def reg_write(
        self,
        servo_id: int,
        register: Register | str,
        value: int,
        *,
        raise_on_error: bool | None = None,
    ) -> StatusPacket | None:
        """REG WRITE: stage ``value`` for ``register``, applied by the next :meth:`action`."""
        reg, data = self._writable(register, value)
        return await self._write_like(
            Instruction.REG_WRITE, servo_id, reg.address, data, raise_on_error
        )

    async def action(
        self, servo_id: int = BROADCAST_ID, *, raise_on_error: bool | None = None
    ) -> StatusPacket | None:
        """ACTION: apply the staged REG WRITEs (broadcast by default, so no reply)."""
        packet = self.codec.action(servo_id)
        reply_id = servo_id if self.replies(servo_id, Instruction.ACTION) else None
        status = await self.transact(packet, reply_id, 0)
        return None if status is None else self._checked(status, raise_on_error)

    async def factory_reset(
        self, servo_id: int, *, raise_on_error: bool | None = None
    ) -> StatusPacket | None:
        """FACTORY RESET (EEPROM too: ID 1, 1 Mbps); the reply comes from the old ID."""
        packet = self.codec.factory_reset(servo_id)
        reply_id = servo_id if self.replies(servo_id, Instruction.FACTORY_RESET) else None
        status = await self.transact(packet, reply_id, 0)
        self._forget(servo_id)
        return None if status is None else self._checked(status, raise_on_error)

    async def sync_write_bytes(self, address: int, data: Mapping[int, bytes]) -> None:
        """SYNC WRITE: the same-length ``data[id]`` at ``address`` of every servo, no reply."""
        if not data:
            return
        sizes = {len(d) for d in data.values()}
        if len(sizes) != 1 or 0 in sizes:
            raise ValueError("SYNC WRITE needs one non-empty data length for every servo")
        size = sizes.pop()
        await self.transact(self.codec.sync_write(address, size, data), None, 0)

    async def sync_write(self, register: Register | str, values: Mapping[int, int]) -> None:
        """SYNC WRITE ``values[id]`` to ``register`` of each servo in one broadcast packet."""
        reg = register if type(register) is Register else self.register(register)
        if not values:
            return
        if reg.access is not Access.RW:  # not reg.writable
            raise ValueError(f"{reg.name} is read-only")
        await self.transact(sync_write_packet(reg, values, self.codec), None, 0)
        if reg.name in _NOTED:
            for servo_id, value in values.items():
                self._note_write(servo_id, reg, value)

    async def reboot(
        self, servo_id: int, *, raise_on_error: bool | None = None
    ) -> StatusPacket | None:
        """REBOOT (Protocol 2.0): the servo restarts, clearing a latched hardware error (the
        Alert bit); the status packet comes before the restart. Raises
        :class:`~hexa.protocol.codec.UnsupportedInstruction` on Protocol 1.0."""
        packet = self.codec.reboot(servo_id)
        reply_id = servo_id if self.replies(servo_id, Instruction.REBOOT) else None
        status = await self.transact(packet, reply_id, 0)
        return None if status is None else self._checked(status, raise_on_error)

    def _readable(self, ids: Sequence[int]) -> None:
        for servo_id in ids:
            if self.status_return_level(servo_id) < 1:
                raise ConfigError(
                    f"servo {servo_id}: Status Return Level 0 returns nothing to READ",
                    field="status_return_level",
                )

    async def sync_read_bytes(
        self, address: int, count: int, ids: Sequence[int], *, fast: bool = False,
        raise_on_error: bool | None = None,
    ) -> dict[int, bytes]:
        """``count`` bytes at ``address`` of every servo in ``ids`` in one SYNC READ (each
        servo answers in turn) or, with ``fast``, one FAST SYNC READ (one status packet for
        all; firmware XL330 >= v46, XL430/XM430 >= v45). Protocol 2.0 only
        (:class:`~hexa.protocol.codec.UnsupportedInstruction`). Error bits stay in
        :meth:`last_error`; ``raise_on_error`` raises the first."""
        ids = list(ids)
        if len(set(ids)) != len(ids):
            raise ValueError(f"sync read of ids {ids} names a servo twice")
        codec = self.codec
        packet = codec.sync_read(address, count, ids, fast=fast)
        self._readable(ids)
        if not fast:
            replies = await self.transact_replies(packet, tuple((i, count) for i in ids))
            return {s.servo_id: self._checked(s, raise_on_error).params for s in replies}
        counts = [count] * len(ids)
        status = await self.transact(packet, codec.broadcast_id, codec.fast_reply_params(counts))
        assert status is not None
        blocks = codec.split_fast_reply(status, counts)
        if blocks is None or [b[1] for b in blocks] != ids:
            raise ProtocolError(f"FAST SYNC READ of servos {ids}: the reply's blocks do not fit")
        out: dict[int, bytes] = {}
        for error, servo_id, data in blocks:
            self._note_error(servo_id, error)
            self._checked(StatusPacket(servo_id, error, data), raise_on_error)
            out[servo_id] = data
        return out

    async def sync_read(
        self, register: Register | str, ids: Sequence[int], *, fast: bool = False,
        raise_on_error: bool | None = None,
    ) -> dict[int, int]:
        """:meth:`sync_read_bytes` of one register, decoded (little-endian, signed where the
        register says so)."""
        reg = register if type(register) is Register else self.register(register)
        data = await self.sync_read_bytes(
            reg.address, reg.size, ids, fast=fast, raise_on_error=raise_on_error)
        return {i: int.from_bytes(d, "little") for i, d in data.items()}

    async def bulk_read_bytes(
        self, reads: Sequence[tuple[int, int, int]], *, raise_on_error: bool | None = None
    ) -> dict[int, bytes]:
        """BULK READ: ``(id, address, count)`` each, one status packet per servo in order
        (Protocol 2.0; MX series on 1.0)."""
        reads = list(reads)
        ids = [r[0] for r in reads]
        if len(set(ids)) != len(ids):
            raise ValueError(f"bulk read of ids {ids} names a servo twice")
        packet = self.codec.bulk_read(reads)
        self._readable(ids)
        replies = await self.transact_replies(packet, tuple((i, n) for i, _, n in reads))
        return {s.servo_id: self._checked(s, raise_on_error).params for s in replies}

    async def bulk_write_bytes(self, writes: Sequence[tuple[int, int, bytes]]) -> None:
        """BULK WRITE: ``(id, address, data)`` each, different registers per servo, no reply
        (Protocol 2.0)."""
        if writes:
            await self.transact(self.codec.bulk_write(list(writes)), None, 0)

    if TYPE_CHECKING:  # the bus's transaction runner keeps them

        def _note_error(
            self, servo_id: int, error: int, loop: asyncio.AbstractEventLoop | None = None
        ) -> None:
            """Keep the error byte of a status packet (a block of a FAST SYNC READ reply)."""


def sync_write_packet(reg: Register, values: Mapping[int, int], codec: Codec = PROTOCOL1) -> bytes:
    """The SYNC WRITE packet of ``values[id]`` to the writable ``reg``: each value and id
    checked in turn (``ValueError`` naming the register or the id, as :meth:`Register.check`
    and the codec's id check word it), then framed by ``codec`` (``ValueError`` for too many
    servos)."""
    low, high, size = reg.minimum, reg.maximum, reg.size
    max_id = codec.max_id
    blocks: dict[int, bytes] = {}
    for servo_id, value in values.items():
        if not low <= value <= high:
            reg.check(value)
        if not 0 <= servo_id <= max_id:
            codec.check_id(servo_id)
        blocks[servo_id] = value.to_bytes(size, "little")
    return codec.sync_write(reg.address, size, blocks)


__all__ = ["BusOperations", "raise_for_error", "sync_write_packet"]
