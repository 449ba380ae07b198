"""What both protocols' incremental status parsers share: the byte buffer they frame packets
from, the counts of what they threw away, and the feed loop. A protocol's parser gives
``_next``: the next complete valid packet at the front of the buffer, dropping what cannot
start one, or None when the buffer holds no whole packet yet."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from hexa.protocol.packet import Packet


class StreamParser:
    """An incremental packet parser over a stream of bytes (subclasses frame the packets)."""

    __slots__ = ("_buf", "corrupt", "discarded")

    def __init__(self) -> None:
        self._buf = bytearray()
        self.corrupt = 0
        """Framed packets whose checksum (or CRC) or length was wrong."""
        self.discarded = 0
        """Bytes thrown away while resynchronising: noise, corrupt packets."""

    def __len__(self) -> int:
        return len(self._buf)

    def clear(self) -> None:
        """Forget what is buffered (counted as discarded)."""
        self.discarded += len(self._buf)
        self._buf.clear()

    def feed(self, data: bytes | bytearray | memoryview) -> list[Packet]:
        """Add ``data``; return every packet completed by it, in order."""
        self._buf += data
        out: list[Packet] = []
        while True:
            pkt = self._next()
            if pkt is None:
                return out
            out.append(pkt)

    def _drop(self, n: int) -> None:
        del self._buf[:n]
        self.discarded += n

    def _next(self) -> Packet | None:
        raise NotImplementedError
