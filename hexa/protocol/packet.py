"""Protocol 1.0 framing: encoding packets, and an incremental parser that resynchronises.

Instruction: ``FF FF ID LEN INST P1..Pn CHK``; status: ``FF FF ID LEN ERR P1..Pn CHK``, with
``LEN = n + 2`` and ``CHK = ~(ID + LEN + INST/ERR + sum(P)) & 0xFF``. Both share one framing,
so one parser serves the master (status packets) and the emulator (instruction packets).
"""

from __future__ import annotations

from dataclasses import dataclass

from hexa.protocol.errors import decode_error
from hexa.protocol.stream import StreamParser

HEADER = b"\xff\xff"
BROADCAST_ID = 0xFE
MAX_ID = 0xFD
OVERHEAD = 6
"""Bytes of a packet beyond its parameters: two header bytes, ID, LEN, INST/ERR, CHK."""
MAX_PARAMS = 250


def checksum(body: bytes | bytearray) -> int:
    """Checksum of ``ID LEN INST/ERR P1..Pn``."""
    return ~sum(body) & 0xFF


WHOLE_PACKET_SUM = (0xFF + 0xFF + 0xFF) & 0xFF
"""The low byte of the sum of every byte of a packet whose checksum holds: the two header bytes,
then the body and its checksum, which add up to 0xFF."""


def checksum_holds(packet: bytes | bytearray) -> bool:
    """Whether a whole packet (header to checksum) carries the checksum of its body: what
    ``checksum(packet[2:-1]) == packet[-1]`` says, without the slice."""
    return sum(packet) & 0xFF == WHOLE_PACKET_SUM


def _frame(servo_id: int, code: int, params: bytes | bytearray) -> bytes:
    if not 0 <= servo_id <= 0xFE:
        raise ValueError(f"servo id {servo_id} outside 0..254")
    n = len(params)
    if n > MAX_PARAMS:
        raise ValueError(f"{n} parameters exceed {MAX_PARAMS}")
    if type(params) is not bytes and type(params) is not bytearray:
        params = bytes(params)
    body = bytes((servo_id, n + 2, code)) + params
    return HEADER + body + bytes((checksum(body),))


def encode_instruction(servo_id: int, instruction: int, params: bytes | bytearray = b"") -> bytes:
    """An instruction packet for ``servo_id`` (``BROADCAST_ID`` for all)."""
    return _frame(servo_id, instruction, params)


def encode_status(servo_id: int, error: int, params: bytes | bytearray = b"") -> bytes:
    """A status packet, as a servo sends it."""
    return _frame(servo_id, error, params)


def packet_length(n_params: int) -> int:
    """Bytes on the wire of a packet with ``n_params`` parameters."""
    return n_params + OVERHEAD


@dataclass(frozen=True, slots=True)
class Packet:
    """A framed packet: ``code`` is the instruction (requests) or the error byte (status)."""

    servo_id: int
    code: int
    params: bytes

    @property
    def error(self) -> int:
        return self.code

    @property
    def error_flags(self) -> list[str]:
        return decode_error(self.code)


StatusPacket = Packet


class PacketParser(StreamParser):
    """Incremental parser: feed bytes in any chunking, take out whole packets.

    After garbage, a corrupted checksum or a truncated packet it drops one byte at a time
    until the next plausible header, so a good packet behind a bad one is not lost: a
    truncated packet is abandoned as soon as a complete valid packet follows it, even when
    the bytes it swallowed happen to pass its checksum. The same rule picks the inner framing
    of an ambiguous stream (a valid packet with ``FF FF`` in its bytes, followed by bytes that
    complete a valid packet from there): Protocol 1.0 cannot tell the two apart. Between calls
    the buffer holds less than one maximal packet.
    """

    __slots__ = ("max_params",)

    def __init__(self, max_params: int = MAX_PARAMS) -> None:
        super().__init__()
        self.max_params = max_params

    def _frame_at(self, pos: int) -> int:
        """Length of a complete, checksum-valid packet starting at ``pos``, else 0."""
        buf = self._buf
        if len(buf) < pos + 4 or buf[pos + 2] == 0xFF:
            return 0
        length = buf[pos + 3]
        total = length + 4
        if length < 2 or length > self.max_params + 2 or len(buf) < pos + total:
            return 0
        return total if checksum(buf[pos + 2 : pos + total - 1]) == buf[pos + total - 1] else 0

    def _inner_packet(self, lo: int, hi: int) -> int:
        """Start of the first complete valid packet whose header lies in ``lo..hi-1``, or -1."""
        buf = self._buf
        pos = buf.find(HEADER, lo, hi + 1)
        while 0 <= pos < hi:
            if self._frame_at(pos):
                return pos
            pos = buf.find(HEADER, pos + 1, hi + 1)
        return -1

    def _next(self) -> Packet | None:
        buf = self._buf
        while True:
            start = buf.find(HEADER)
            if start < 0:
                # keep a trailing 0xFF: it may be the first half of a header
                keep = 1 if buf[-1:] == b"\xff" else 0
                self._drop(len(buf) - keep)
                return None
            if start:
                self._drop(start)
            if len(buf) < 4:
                return None
            servo_id, length = buf[2], buf[3]
            if servo_id == 0xFF:
                self._drop(1)  # FF FF FF: the header starts one byte later
                continue
            if length < 2 or length > self.max_params + 2:
                self.corrupt += 1
                self._drop(2)
                continue
            total = length + 4
            if len(buf) < total:
                # still arriving, unless a whole packet follows: then this one was truncated
                inner = self._inner_packet(2, len(buf))
                if inner < 0:
                    return None
                self.corrupt += 1
                self._drop(inner)
                continue
            if checksum(buf[2 : total - 1]) != buf[total - 1]:
                self.corrupt += 1
                self._drop(1)
                continue
            # a truncated packet can pass the checksum by chance over the next packet's
            # bytes: a complete valid packet starting inside it wins
            inner = self._inner_packet(2, total)
            if inner >= 0:
                self.corrupt += 1
                self._drop(inner)
                continue
            pkt = Packet(servo_id, buf[4], bytes(buf[5 : total - 1]))
            del buf[:total]
            return pkt


StatusParser = PacketParser
