"""Protocol 2.0 framing: byte stuffing, CRC-16, encoding packets and an incremental parser.

Instruction: ``FF FF FD 00 ID LEN_L LEN_H INST P1..Pn CRC_L CRC_H``; status: the same with
``INST = 0x55`` followed by the error byte. ``LEN`` counts INST, the (stuffed) parameters and
the CRC; the CRC (:func:`hexa.protocol.crc.crc16`) covers every byte before it. Inside the
instruction-and-parameter field every ``FF FF FD`` is followed by an extra ``FD`` on the wire,
so no header appears in a packet's body.

A FAST SYNC READ (or FAST BULK READ) reply is one status packet from the broadcast id 0xFE
carrying one block per servo, ``ERR ID DATA CRC``, each CRC over the packet up to it, the last
one the packet's own. It is sent without stuffing (DynamixelSDK reads it so): this parser
takes a status packet from 0xFE as it is.
"""

from __future__ import annotations

from hexa.protocol.crc import crc16
from hexa.protocol.packet import Packet
from hexa.protocol.stream import StreamParser

HEADER = b"\xff\xff\xfd\x00"
STATUS = 0x55
"""The instruction byte of every status packet."""
BROADCAST_ID = 0xFE
MAX_ID = 0xFC
"""The highest servo id (252)."""
OVERHEAD = 11
"""Bytes of a status packet beyond its parameters: header 4, ID, LEN 2, 0x55, ERR, CRC 2."""
INSTRUCTION_OVERHEAD = 10
"""Bytes of an instruction packet beyond its parameters."""
MAX_PACKET = 1024
"""The longest packet (DynamixelSDK's buffers)."""
MAX_LENGTH = MAX_PACKET - 7
"""The largest LEN field."""
ALERT = 0x80
"""Bit 7 of the error byte: the servo has latched a hardware error (read Hardware Error
Status; REBOOT clears it)."""


def stuff(body: bytes | bytearray) -> bytes:
    """``body`` (instruction byte and parameters) with an ``FD`` after every ``FF FF FD``."""
    if b"\xff\xff\xfd" not in body:
        return bytes(body)
    out = bytearray()
    for byte in body:
        out.append(byte)
        if byte == 0xFD and out[-3:-1] == b"\xff\xff" and len(out) >= 3:
            out.append(0xFD)
    return bytes(out)


def unstuff(body: bytes | bytearray | memoryview) -> bytes:
    """The inverse of :func:`stuff`: the ``FD`` after each ``FF FF FD`` dropped."""
    data = bytes(body)
    if b"\xff\xff\xfd\xfd" not in data:
        return data
    out = bytearray()
    skip = False
    for byte in data:
        if skip:
            skip = False
            if byte == 0xFD:
                continue
        out.append(byte)
        if byte == 0xFD and len(out) >= 3 and out[-3] == 0xFF and out[-2] == 0xFF:
            skip = True
    return bytes(out)


def _frame(servo_id: int, body: bytes) -> bytes:
    length = len(body) + 2
    if length > MAX_LENGTH:
        raise ValueError(f"a packet of {length} LEN bytes exceeds {MAX_LENGTH}")
    head = HEADER + bytes((servo_id, length & 0xFF, length >> 8)) + body
    crc = crc16(head)
    return head + bytes((crc & 0xFF, crc >> 8))


def encode_instruction(servo_id: int, instruction: int, params: bytes | bytearray = b"") -> bytes:
    """An instruction packet for ``servo_id`` (0..252, or 0xFE for all); ``ValueError`` for an
    id out of range or a packet too long."""
    if not (0 <= servo_id <= MAX_ID or servo_id == BROADCAST_ID):
        raise ValueError(f"servo id {servo_id} outside 0..{MAX_ID} or {BROADCAST_ID}")
    return _frame(servo_id, stuff(bytes((instruction,)) + bytes(params)))


def encode_status(servo_id: int, error: int, params: bytes | bytearray = b"") -> bytes:
    """A status packet, as a servo sends it (stuffed)."""
    return _frame(servo_id, stuff(bytes((STATUS, error)) + bytes(params)))


def encode_fast_reply(blocks: list[tuple[int, int, bytes]]) -> bytes:
    """The FAST SYNC/BULK READ reply of ``blocks`` ``(error, servo id, data)`` in bus order:
    one unstuffed status packet from 0xFE, a cumulative CRC after each block."""
    if not blocks:
        raise ValueError("a fast reply needs at least one block")
    length = 1 + sum(len(data) + 4 for _, _, data in blocks)
    if length > MAX_LENGTH:
        raise ValueError(f"a packet of {length} LEN bytes exceeds {MAX_LENGTH}")
    packet = bytearray(HEADER + bytes((BROADCAST_ID, length & 0xFF, length >> 8, STATUS)))
    crc = crc16(packet)
    for error, servo_id, data in blocks:
        block = bytes((error, servo_id)) + bytes(data)
        packet += block
        crc = crc16(block, crc)
        packet += bytes((crc & 0xFF, crc >> 8))
        crc = crc16(packet[-2:], crc)
    return bytes(packet)


def packet_length(n_params: int) -> int:
    """Bytes on the wire of an unstuffed status packet with ``n_params`` parameters."""
    return n_params + OVERHEAD


def fast_reply_params(n_servos: int, count: int) -> int:
    """Parameters (after the first error byte) of a FAST SYNC READ reply of ``n_servos``
    servos, ``count`` bytes each: ``LEN = 1 + n (count + 4)`` less INST, ERR and the CRC."""
    return n_servos * (count + 4) - 3


def split_fast_reply(
    error: int, params: bytes, counts: list[int]
) -> list[tuple[int, int, bytes]] | None:
    """The blocks ``(error, servo id, data)`` of a fast reply whose first error byte is
    ``error`` and whose parameters are ``params``, for blocks of ``counts`` bytes in order;
    ``None`` when the lengths do not fit. The packet's CRC was checked by the parser; the
    intermediate CRCs are left alone (DynamixelSDK does too)."""
    blocks: list[tuple[int, int, bytes]] = []
    pos = 0
    for k, count in enumerate(counts):
        if k:
            if pos >= len(params):
                return None
            error = params[pos]
            pos += 1
        end = pos + 1 + count
        if end > len(params):
            return None
        blocks.append((error, params[pos], bytes(params[pos + 1 : end])))
        pos = end + 2 if k < len(counts) - 1 else end
    return blocks if pos == len(params) else None


def _valid_id(servo_id: int) -> bool:
    return servo_id <= MAX_ID or servo_id == BROADCAST_ID


class Packet2Parser(StreamParser):
    """Incremental Protocol 2.0 parser: feed bytes in any chunking, take out whole packets.

    ``status=True`` (the master's side) returns status packets as :class:`Packet` with
    ``code`` the error byte and the parameters unstuffed (a fast reply from 0xFE as sent), and
    drops valid instruction packets (an echo, another master); ``status=False`` (a servo's
    side) returns instruction packets with ``code`` the instruction. Resynchronisation follows
    :class:`hexa.protocol.packet.PacketParser`: a bad CRC drops one byte, a truncated packet
    is abandoned as soon as a complete valid packet starts inside it. Between calls the buffer
    holds less than one maximal packet (1024 bytes).
    """

    __slots__ = ("max_length", "status")

    def __init__(self, *, status: bool = True, max_length: int = MAX_LENGTH) -> None:
        super().__init__()
        self.status = status
        self.max_length = max_length

    def _plausible(self, pos: int) -> int:
        """The total length of the packet whose header is at ``pos`` if its reserved byte, id
        and length are possible; 0 when not; -1 when too few bytes to tell."""
        buf = self._buf
        if len(buf) < pos + 7:
            return -1
        if buf[pos + 3] != 0 or not _valid_id(buf[pos + 4]):
            return 0
        length = buf[pos + 5] | buf[pos + 6] << 8
        if length < 3 or length > self.max_length:
            return 0
        return length + 7

    def _frame_at(self, pos: int) -> int:
        """Length of a complete, CRC-valid packet starting at ``pos``, else 0."""
        total = self._plausible(pos)
        buf = self._buf
        if total <= 0 or len(buf) < pos + total:
            return 0
        end = pos + total
        crc = buf[end - 2] | buf[end - 1] << 8
        return total if crc16(memoryview(buf)[pos : end - 2]) == crc else 0

    def _inner_packet(self, lo: int, hi: int) -> int:
        """Start of the first complete valid packet whose header lies in ``lo..hi-1``, or -1."""
        buf = self._buf
        pos = buf.find(b"\xff\xff\xfd", lo, hi + 2)
        while 0 <= pos < hi:
            if self._frame_at(pos):
                return pos
            pos = buf.find(b"\xff\xff\xfd", pos + 1, hi + 2)
        return -1

    def _next(self) -> Packet | None:
        buf = self._buf
        while True:
            start = buf.find(b"\xff\xff\xfd")
            if start < 0:
                # keep a trailing FF or FF FF: it may be the start of a header
                keep = 2 if buf[-2:] == b"\xff\xff" else 1 if buf[-1:] == b"\xff" else 0
                self._drop(len(buf) - keep)
                return None
            if start:
                self._drop(start)
            total = self._plausible(0)
            if total < 0:
                return None
            if total == 0:
                if buf[3] != 0xFD:  # FF FF FD FD is stuffing, not a corrupt header
                    self.corrupt += 1
                self._drop(1)
                continue
            if len(buf) < total:
                # still arriving, unless a whole packet follows: then this one was truncated
                inner = self._inner_packet(1, len(buf))
                if inner < 0:
                    return None
                self.corrupt += 1
                self._drop(inner)
                continue
            crc = buf[total - 2] | buf[total - 1] << 8
            if crc16(memoryview(buf)[: total - 2]) != crc:
                self.corrupt += 1
                self._drop(1)
                continue
            inner = self._inner_packet(1, total)
            if inner >= 0:
                self.corrupt += 1
                self._drop(inner)
                continue
            pkt = self._decode(total)
            if pkt is _MISSTUFFED:
                self.corrupt += 1
                self._drop(1)
                continue
            if pkt is None:
                self._drop(total)
                continue
            del buf[:total]
            return pkt

    def _decode(self, total: int) -> Packet | None:
        """The packet of the valid frame of ``total`` bytes at the start; ``None`` for one of
        the other kind; :data:`_MISSTUFFED` for a body with an ``FF FF FD`` not followed by
        the stuffing ``FD`` (no sender puts that on the wire)."""
        buf = self._buf
        servo_id, code = buf[4], buf[7]
        if self.status:
            if code != STATUS or total < OVERHEAD:
                return None
            if servo_id == BROADCAST_ID:  # a fast reply: never stuffed
                return Packet(servo_id, buf[8], bytes(buf[9 : total - 2]))
        elif code == STATUS:
            return None
        raw = bytes(buf[7 : total - 2])
        body = unstuff(raw)
        if b"\xff\xff\xfd" in raw and stuff(body) != raw:
            return _MISSTUFFED
        if self.status:
            return Packet(servo_id, body[1], body[2:])
        return Packet(servo_id, code, body[1:])


_MISSTUFFED = Packet(-1, -1, b"")
"""What :meth:`Packet2Parser._decode` returns for a body stuffed wrongly."""
