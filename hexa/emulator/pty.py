"""Serve an emulated servo chain on a pseudo-terminal, for any master that opens a serial port.

A thread waits on the pty master (poll, no busy loop while idle), feeds what the master wrote
to the chain and writes the replies back with wire timing. The line is modelled as the master's
UART drives it (:class:`WireLine`): every byte takes ``10 / baud`` seconds, and bytes the master
writes while the line is still busy with earlier ones (a request queued right behind a SYNC
WRITE, say) go on the wire after them. A request therefore ends ``len × 10 / baud`` after it
was read or after the line came free, whichever is later; each reply is written once its
return delay and its own bytes' wire time have passed. Several instructions read in one go are
handed to the chain one by one, each as of the instant its own last byte lands. The link path
is a symlink to the slave device.
"""

from __future__ import annotations

import math
import os
import select
import time

from hexa.emulator.line import Line
from hexa.emulator.pty_device import PtyDevice

_SPIN_S = 0.00015
"""Sleep until this long before a reply is due, then spin: ``time.sleep`` wakes up to about
0.1 ms late (timer slack, scheduling), and a longer spin would hold a core the master may need
(on a small machine the master's own wake-up then waits for the spin to end)."""
_NO_SLAVE_RETRY_S = 0.05
"""Pause before reading again when the master side reports that no slave is open."""
_CHUNK = 4096


class WireLine:
    """The half-duplex line seen from the servos: one byte after another, ``byte_time_s`` each.

    Times are the caller's clock (seconds). :meth:`request` places bytes that arrived at a
    given instant after whatever is still on the line; :meth:`reply` places a status packet
    after its return delay and after anything before it. ``free_at`` is when the line's last
    scheduled byte has crossed it.
    """

    __slots__ = ("byte_time_s", "free_at")

    def __init__(self, byte_time_s: float) -> None:
        self.byte_time_s = byte_time_s
        self.free_at = -math.inf

    def request(self, n_bytes: int, arrived: float) -> float:
        """When the last of ``n_bytes`` request bytes, handed over at ``arrived``, has landed."""
        end = max(arrived, self.free_at) + n_bytes * self.byte_time_s
        self.free_at = end
        return end

    def reply(self, request_end: float, delay_s: float, n_bytes: int) -> float:
        """When the last byte of an ``n_bytes`` reply to the request that ended at
        ``request_end`` has crossed the line, its servo answering ``delay_s`` after that."""
        due = max(request_end + delay_s, self.free_at) + n_bytes * self.byte_time_s
        self.free_at = due
        return due


class PtyEmulator(PtyDevice):
    """``chain`` behind a pty whose slave is reachable at ``link_path``.

    ``lock`` is held while the chain handles a request: take it to inspect or change servo
    state from another thread.
    """

    thread_name = "hexa-pty-emulator"

    def __init__(self, chain: Line, link_path: str, *, wire_timing: bool = True) -> None:
        super().__init__(link_path)
        self.chain = chain
        self.wire_timing = wire_timing
        self._line = WireLine(chain.byte_time_s)

    def _serve(self) -> None:
        poller = select.poll()
        poller.register(self._master, select.POLLIN)
        poller.register(self._wake_r, select.POLLIN)
        while not self._stopping.is_set():
            events = dict(poller.poll())
            if self._wake_r in events:
                return
            if self._master in events:
                self._read_once()

    def _read_once(self) -> None:
        try:
            data = os.read(self._master, _CHUNK)
        except BlockingIOError:
            return
        except OSError:  # EIO: no slave open right now; wait for the master to reopen it
            self._stopping.wait(_NO_SLAVE_RETRY_S)
            return
        if not data:
            self._stopping.wait(_NO_SLAVE_RETRY_S)
            return
        self._answer(data)

    def _answer(self, data: bytes) -> None:
        if not self.wire_timing:
            with self.lock:
                replies = self.chain.receive(data, now=time.monotonic())
            for reply in replies:
                self._send(reply.data)
            return
        arrived = time.perf_counter()
        to_monotonic = time.monotonic() - arrived
        line = self._line
        line.byte_time_s = self.chain.byte_time_s  # follows a baud rate change of the chain
        for piece in _frames(data) if not len(self.chain.parser) else (data,):
            end = line.request(len(piece), arrived)
            with self.lock:
                replies = self.chain.receive(piece, now=end + to_monotonic)
            for reply in replies:
                _sleep_until(line.reply(end, reply.delay_s, len(reply.data)))
                self._send(reply.data)


def _frames(data: bytes) -> list[bytes]:
    """``data`` cut after each whole instruction packet it starts with (header, id, length),
    the rest kept as one last piece; checksums are the chain's business."""
    pieces: list[bytes] = []
    start, n = 0, len(data)
    while n - start >= 4 and data[start] == 0xFF == data[start + 1] != data[start + 2]:
        end = start + data[start + 3] + 4
        if data[start + 3] < 2 or end > n:
            break
        pieces.append(data[start:end])
        start = end
    if start < n:
        pieces.append(data[start:])
    return pieces


def _sleep_until(target: float) -> None:
    while (remaining := target - time.perf_counter()) > 0:
        if remaining > _SPIN_S:
            time.sleep(remaining - _SPIN_S)
