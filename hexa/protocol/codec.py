"""The codecs: what the bus needs of a Dynamixel protocol, one class per protocol version.

A :class:`Codec` builds instruction packets (PING, READ, WRITE, SYNC WRITE, SYNC READ, FAST
SYNC READ, BULK READ, BULK WRITE, REBOOT …), makes the incremental status parser, recognises
the usual whole reply without it, and names the error byte's flags. The bus actor holds one
and never looks at a packet's bytes itself, so the same actor drives Protocol 1.0 and 2.0.

Codecs are offered through the ``protocol`` plugin role (``hexa_add_protocols``): built in
are ``"1"`` (:data:`PROTOCOL1`) and ``"2"`` (:data:`PROTOCOL2`).
"""

from __future__ import annotations

import abc
from collections.abc import Mapping, Sequence
from typing import ClassVar, Protocol

from hexa.protocol import packet as p1
from hexa.protocol import packet2 as p2
from hexa.protocol.crc import crc16
from hexa.protocol.errors import decode_error, decode_error2
from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import Packet

_SYNC_WRITE = int(Instruction.SYNC_WRITE)

_HEADER1 = p1.HEADER
_checksum_holds1 = p1.checksum_holds

SYNC_READ, FAST_SYNC_READ, BULK_READ, BULK_WRITE, REBOOT = (
    "sync_read", "fast_sync_read", "bulk_read", "bulk_write", "reboot")
"""Names of the instructions a codec may lack (:attr:`Codec.supports`)."""
_CACHE_SIZE = 4096


class UnsupportedInstruction(ValueError):
    """The protocol has no such instruction (Protocol 1.0 has no SYNC READ or REBOOT)."""


class StatusParser(Protocol):
    """What the bus uses of an incremental status parser."""

    corrupt: int
    discarded: int

    def __len__(self) -> int: ...
    def clear(self) -> None: ...
    def feed(self, data: bytes | bytearray | memoryview) -> list[Packet]: ...


class Codec(abc.ABC):
    """One Dynamixel protocol's packets, as the bus and the bring-up tools need them."""

    name: ClassVar[str]
    """The plugin name and what ``--protocol`` takes: ``"1"``, ``"2"``."""
    version: ClassVar[float]
    broadcast_id: ClassVar[int] = 0xFE
    max_id: ClassVar[int]
    status_overhead: ClassVar[int]
    """Bytes of a status packet beyond its parameters (unstuffed)."""
    instruction_overhead: ClassVar[int]
    """Bytes of an instruction packet beyond its parameters (unstuffed)."""
    ping_params: ClassVar[int]
    """Parameters of a PING's status packet (2.0: model number and firmware)."""
    address_bytes: ClassVar[int]
    """Bytes of a control-table address in READ and WRITE."""
    supports: ClassVar[frozenset[str]]
    """Which of SYNC_READ, FAST_SYNC_READ, BULK_READ, BULK_WRITE, REBOOT it has."""

    def __init__(self) -> None:
        self._reads: dict[tuple[int, int, int], bytes] = {}

    def __repr__(self) -> str:
        return f"<Protocol {self.version} codec>"

    # -- framing ----------------------------------------------------------------------------

    @abc.abstractmethod
    def instruction(
        self, servo_id: int, instruction: int, params: bytes | bytearray = b""
    ) -> bytes:
        """An instruction packet (``ValueError`` for a bad id or too many parameters)."""

    @abc.abstractmethod
    def status(self, servo_id: int, error: int, params: bytes | bytearray = b"") -> bytes:
        """A status packet, as a servo sends it."""

    @abc.abstractmethod
    def parser(self) -> StatusParser:
        """A fresh incremental status parser."""

    @abc.abstractmethod
    def usual_reply(self, data: bytes, servo_id: int, n_params: int) -> tuple[int, bytes] | None:
        """``(error, params)`` when ``data`` is exactly the status packet of ``servo_id``
        with ``n_params`` parameters, whole and valid, with nothing a parser could read
        differently (the usual reply: one read); else ``None``, and the parser decides."""

    def status_length(self, n_params: int) -> int:
        """Bytes on the wire of a status packet with ``n_params`` parameters (unstuffed)."""
        return n_params + self.status_overhead

    def instruction_length(self, n_params: int) -> int:
        """Bytes on the wire of an instruction packet with ``n_params`` parameters."""
        return n_params + self.instruction_overhead

    @abc.abstractmethod
    def error_flags(self, error: int) -> list[str]:
        """Names of what the error byte says (``[]`` when healthy)."""

    def alert(self, error: int) -> bool:
        """Whether the error byte says a hardware error is latched (2.0's Alert bit)."""
        return False

    def check_id(self, servo_id: int, *, broadcast: bool = False) -> None:
        """``ValueError`` naming the id unless it is a servo id (or broadcast, if allowed)."""
        if broadcast and servo_id == self.broadcast_id:
            return
        if not 0 <= servo_id <= self.max_id:
            allowed = f"0..{self.max_id}" + (
                f" or {self.broadcast_id} (broadcast)" if broadcast else "")
            raise ValueError(f"servo id {servo_id} outside {allowed}")

    def _address(self, address: int, count: int) -> bytes:
        limit = 1 << (8 * self.address_bytes)
        if not (0 <= address < limit and count >= 1 and address + count <= limit):
            raise ValueError(f"{count} bytes at address {address} are out of range")
        return address.to_bytes(self.address_bytes, "little")

    def _unsupported(self, what: str) -> UnsupportedInstruction:
        return UnsupportedInstruction(f"Protocol {self.version} has no {what.replace('_', ' ')}")

    # -- instructions -----------------------------------------------------------------------

    def ping(self, servo_id: int) -> bytes:
        self.check_id(servo_id, broadcast=True)
        return self.instruction(servo_id, Instruction.PING)

    def read(self, servo_id: int, address: int, count: int) -> bytes:
        """READ ``count`` bytes at ``address`` (checked, ``ValueError``); cached, since a
        control loop reads the same few registers over and over."""
        packet = self._reads.get((servo_id, address, count))
        if packet is None:
            self.check_id(servo_id)
            packet = self._read(servo_id, address, count)
            if len(self._reads) >= _CACHE_SIZE:
                self._reads.clear()
            self._reads[servo_id, address, count] = packet
        return packet

    @abc.abstractmethod
    def _read(self, servo_id: int, address: int, count: int) -> bytes: ...

    def write(self, servo_id: int, address: int, data: bytes, *, registered: bool = False) -> bytes:
        """WRITE (or, ``registered``, REG WRITE) ``data`` at ``address``."""
        self.check_id(servo_id, broadcast=True)
        if not data:
            raise ValueError(f"write of no bytes at address {address}")
        code = Instruction.REG_WRITE if registered else Instruction.WRITE
        return self.instruction(servo_id, code, self._address(address, len(data)) + bytes(data))

    def action(self, servo_id: int) -> bytes:
        self.check_id(servo_id, broadcast=True)
        return self.instruction(servo_id, Instruction.ACTION)

    def factory_reset(self, servo_id: int) -> bytes:
        self.check_id(servo_id, broadcast=True)
        return self.instruction(servo_id, Instruction.FACTORY_RESET)

    def reboot(self, servo_id: int) -> bytes:
        """REBOOT (Protocol 2.0: clears a latched hardware error)."""
        if REBOOT not in self.supports:
            raise self._unsupported(REBOOT)
        self.check_id(servo_id, broadcast=True)
        return self.instruction(servo_id, Instruction.REBOOT)

    @abc.abstractmethod
    def sync_write(self, address: int, size: int, blocks: Mapping[int, bytes]) -> bytes:
        """SYNC WRITE of ``blocks[id]`` (``size`` bytes each) at ``address``; no reply."""

    def sync_read(
        self, address: int, count: int, ids: Sequence[int], *, fast: bool = False
    ) -> bytes:
        """SYNC READ (``fast``: FAST SYNC READ) of ``count`` bytes at ``address`` of ``ids``."""
        what = FAST_SYNC_READ if fast else SYNC_READ
        if what not in self.supports:
            raise self._unsupported(what)
        if not ids:
            raise ValueError("a sync read needs at least one servo")
        for servo_id in ids:
            self.check_id(servo_id)
        code = Instruction.FAST_SYNC_READ if fast else Instruction.SYNC_READ
        params = self._address(address, count) + count.to_bytes(2, "little") + bytes(ids)
        return self.instruction(self.broadcast_id, code, params)

    def fast_reply_params(self, counts: Sequence[int]) -> int:
        """Parameters of the one status packet answering a FAST SYNC READ of servos reading
        ``counts`` bytes each (what the bus waits for from the broadcast id)."""
        raise self._unsupported(FAST_SYNC_READ)

    def split_fast_reply(
        self, status: Packet, counts: Sequence[int]
    ) -> list[tuple[int, int, bytes]] | None:
        """``(error, servo id, data)`` of each block of a FAST SYNC READ reply, in order;
        ``None`` when the blocks do not fit ``counts``."""
        raise self._unsupported(FAST_SYNC_READ)

    @abc.abstractmethod
    def bulk_read(self, reads: Sequence[tuple[int, int, int]]) -> bytes:
        """BULK READ of ``(id, address, count)`` each; one status packet per servo, in order."""

    def bulk_write(self, writes: Sequence[tuple[int, int, bytes]]) -> bytes:
        """BULK WRITE of ``(id, address, data)`` each; no reply."""
        if BULK_WRITE not in self.supports:
            raise self._unsupported(BULK_WRITE)
        params = bytearray()
        for servo_id, address, data in writes:
            self.check_id(servo_id)
            params += bytes((servo_id,)) + self._address(address, len(data))
            params += len(data).to_bytes(2, "little") + bytes(data)
        return self.instruction(self.broadcast_id, Instruction.BULK_WRITE, params)


class Protocol1(Codec):
    """Dynamixel Protocol 1.0 (AX, RX, MX with 1.0 firmware): 8-bit checksum, no stuffing;
    no SYNC READ or REBOOT; BULK READ on MX series only."""

    name = "1"
    version = 1.0
    max_id = p1.MAX_ID
    status_overhead = p1.OVERHEAD
    instruction_overhead = p1.OVERHEAD
    ping_params = 0
    address_bytes = 1
    supports = frozenset({BULK_READ})

    def instruction(
        self, servo_id: int, instruction: int, params: bytes | bytearray = b""
    ) -> bytes:
        return p1.encode_instruction(servo_id, instruction, params)

    def status(self, servo_id: int, error: int, params: bytes | bytearray = b"") -> bytes:
        return p1.encode_status(servo_id, error, params)

    def parser(self) -> p1.PacketParser:
        return p1.PacketParser()

    def usual_reply(self, data: bytes, servo_id: int, n_params: int) -> tuple[int, bytes] | None:
        if (
            len(data) != n_params + 6
            or data[0] != 0xFF
            or data[1] != 0xFF
            or data[2] != servo_id
            or data[3] != n_params + 2
            or data.find(_HEADER1, 2) >= 0  # a packet could start inside: the parser's call
            or not _checksum_holds1(data)
        ):
            return None
        return data[4], data[5:-1]

    def error_flags(self, error: int) -> list[str]:
        return decode_error(error)

    def _read(self, servo_id: int, address: int, count: int) -> bytes:
        if not (0 <= address <= 0xFF and 1 <= count <= p1.MAX_PARAMS and address + count <= 0x100):
            raise ValueError(f"read of {count} bytes at address {address} is out of range")
        return p1.encode_instruction(servo_id, Instruction.READ, bytes((address, count)))

    def sync_write(self, address: int, size: int, blocks: Mapping[int, bytes]) -> bytes:
        # the packet framed here, in one buffer: header, broadcast id, length, SYNC WRITE,
        # address, size, each id and its data, checksum (what encode_instruction gives)
        packet = bytearray((0xFF, 0xFF, self.broadcast_id, 0, _SYNC_WRITE, address, size))
        max_id = p1.MAX_ID
        for servo_id, data in blocks.items():
            if not 0 <= servo_id <= max_id:
                self.check_id(servo_id)
            packet.append(servo_id)
            packet += data
        n = len(packet) - 5  # the parameters
        if n > p1.MAX_PARAMS:
            raise ValueError(
                f"SYNC WRITE of {len(blocks)} servos exceeds {p1.MAX_PARAMS} parameters")
        packet[3] = n + 2
        packet.append(~sum(packet, 2 * -0xFF) & 0xFF)  # the body's: less the header
        return bytes(packet)

    def bulk_read(self, reads: Sequence[tuple[int, int, int]]) -> bytes:
        """MX series' BULK READ: ``00`` then ``count id address`` per servo."""
        params = bytearray((0,))
        for servo_id, address, count in reads:
            self.check_id(servo_id)
            self._address(address, count)
            params += bytes((count, servo_id, address))
        return p1.encode_instruction(self.broadcast_id, Instruction.BULK_READ, params)


class Protocol2(Codec):
    """Dynamixel Protocol 2.0 (X series, MX with 2.0 firmware): CRC-16, byte stuffing, 16-bit
    addresses; SYNC READ, FAST SYNC READ, BULK READ, BULK WRITE, REBOOT; the Alert bit."""

    name = "2"
    version = 2.0
    max_id = p2.MAX_ID
    status_overhead = p2.OVERHEAD
    instruction_overhead = p2.INSTRUCTION_OVERHEAD
    ping_params = 3
    address_bytes = 2
    supports = frozenset({SYNC_READ, FAST_SYNC_READ, BULK_READ, BULK_WRITE, REBOOT})

    def instruction(
        self, servo_id: int, instruction: int, params: bytes | bytearray = b""
    ) -> bytes:
        return p2.encode_instruction(servo_id, instruction, params)

    def status(self, servo_id: int, error: int, params: bytes | bytearray = b"") -> bytes:
        return p2.encode_status(servo_id, error, params)

    def parser(self) -> p2.Packet2Parser:
        return p2.Packet2Parser()

    def usual_reply(self, data: bytes, servo_id: int, n_params: int) -> tuple[int, bytes] | None:
        length = n_params + 4
        if (
            len(data) != n_params + 11
            or data[:4] != p2.HEADER
            or data[4] != servo_id
            or data[5] != length & 0xFF
            or data[6] != length >> 8
            or data[7] != p2.STATUS
            or data.find(b"\xff\xff\xfd", 1) >= 0  # stuffing, or a packet inside
            or crc16(data[:-2]) != data[-2] | data[-1] << 8
        ):
            return None
        return data[8], data[9:-2]

    def error_flags(self, error: int) -> list[str]:
        return decode_error2(error)

    def alert(self, error: int) -> bool:
        return bool(error & p2.ALERT)

    def fast_reply_params(self, counts: Sequence[int]) -> int:
        return sum(counts) + 4 * len(counts) - 3

    def split_fast_reply(
        self, status: Packet, counts: Sequence[int]
    ) -> list[tuple[int, int, bytes]] | None:
        if status.servo_id != self.broadcast_id:
            return None
        return p2.split_fast_reply(status.code, status.params, list(counts))

    def _read(self, servo_id: int, address: int, count: int) -> bytes:
        params = self._address(address, count) + count.to_bytes(2, "little")
        return p2.encode_instruction(servo_id, Instruction.READ, params)

    def sync_write(self, address: int, size: int, blocks: Mapping[int, bytes]) -> bytes:
        params = bytearray(self._address(address, size) + size.to_bytes(2, "little"))
        for servo_id, data in blocks.items():
            self.check_id(servo_id)
            params.append(servo_id)
            params += data
        return p2.encode_instruction(self.broadcast_id, Instruction.SYNC_WRITE, params)

    def bulk_read(self, reads: Sequence[tuple[int, int, int]]) -> bytes:
        params = bytearray()
        for servo_id, address, count in reads:
            self.check_id(servo_id)
            params += bytes((servo_id,)) + self._address(address, count)
            params += count.to_bytes(2, "little")
        return p2.encode_instruction(self.broadcast_id, Instruction.BULK_READ, params)


PROTOCOL1 = Protocol1()
PROTOCOL2 = Protocol2()
BUILTIN: dict[str, Codec] = {"1": PROTOCOL1, "2": PROTOCOL2}
"""The built-in codecs by plugin name (what ``hexa_plugins.protocols`` offers)."""


__all__ = [
    "BUILTIN",
    "BULK_READ",
    "BULK_WRITE",
    "FAST_SYNC_READ",
    "PROTOCOL1",
    "PROTOCOL2",
    "REBOOT",
    "SYNC_READ",
    "Codec",
    "Protocol1",
    "Protocol2",
    "StatusParser",
    "UnsupportedInstruction",
]
