"""A transport over a real serial port (USB2Dynamixel, U2D2, a UART, or a pseudo-terminal).

pyserial opens and configures the port; after that the event loop owns its file descriptor
directly: a write goes straight to ``os.write`` (the loop's writer callback only takes over a
remainder the driver would not accept at once), and one reader callback appends whatever
``os.read`` returns to a buffer and wakes the one pending read. That is the lean path: no
per-write loop iteration, no pyserial ``select`` per read. Port tuning that a pseudo-terminal
or some adapters refuse (the low-latency flag, RTS/DTR, RS-485 mode) is tried and, on
refusal, logged at debug level and ignored.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import serial

from hexa import log as hexa_log
from hexa.errors import ConfigError, TransportError
from hexa.transports.base import Transport

log = hexa_log.get_logger(__name__)

try:
    from termios import error as _TermiosError
except ImportError:  # pragma: no cover - not POSIX
    _TermiosError = OSError  # type: ignore[misc,assignment]
_FLUSH_ERRORS = (OSError, serial.SerialException, _TermiosError)
_READ_CHUNK = 4096
_EMPTY_READS_LOST = 8
TIMER_REARM_WITHIN_S = 0.0015
"""A read's deadline timer due sooner than this, but before the new waiter's deadline, is moved
to that deadline at once: left, the event loop would wait out its last sub-millisecond in a
precise (costlier) wait only for the timer to arm itself again. Above the realtime loop's
1 ms (:data:`hexa.runtime.realtime.EPOLL_WAIT_FROM_S`) plus a reply's time."""
"""Consecutive readable-but-empty reads after which the port is taken as gone."""
_OPTIONS = frozenset({"echo", "low_latency", "rs485", "rts", "dtr", "exclusive", "latency_s"})


class _Receiver:
    """Collects received bytes and wakes the waiting read; notes when the port goes away.

    ``buffer`` is immutable ``bytes``: the usual reply arrives in one ``os.read`` and is
    handed to the reader as it came, without a copy."""

    __slots__ = ("buffer", "lost", "reason", "waiter")

    def __init__(self) -> None:
        self.buffer = b""
        self.waiter: asyncio.Future[None] | None = None
        self.lost = False
        self.reason: Exception | None = None

    def data_received(self, data: bytes) -> None:
        self.buffer += data
        waiter = self.waiter
        if waiter is not None and not waiter.done():
            waiter.set_result(None)

    def connection_lost(self, exc: Exception | None) -> None:
        self.lost = True
        self.reason = exc
        self._wake()

    def _wake(self) -> None:
        waiter = self.waiter
        if waiter is not None and not waiter.done():
            waiter.set_result(None)


def ftdi_latency_s(port: str) -> float | None:
    """The FTDI latency timer of ``port`` in seconds (from sysfs), if it has one."""
    name = os.path.basename(os.path.realpath(port))
    path = Path("/sys/bus/usb-serial/devices") / name / "latency_timer"
    try:
        return int(path.read_text().strip()) / 1000.0
    except (OSError, ValueError):
        return None


class SerialTransport(Transport):
    """A :class:`Transport` over a serial device path (or a pyserial URL).

    ``low_latency`` asks the driver for ASYNC_LOW_LATENCY; ``rs485`` switches the UART to
    RS-485 mode (RTS drives the transmitter); ``rts``/``dtr`` set those lines when not
    ``None``; ``echo`` says the adapter echoes requests. ``latency_s`` is the adapter's
    receive latency (the FTDI latency timer, read from sysfs when ``None``), which the bus
    adds to its timeouts.
    """

    queues_writes = True  # the UART (or the pty) sends queued bytes in order
    can_poll = True
    has_read_waiter = True

    def __init__(
        self,
        port: str,
        baudrate: int = 1_000_000,
        *,
        echo: bool = False,
        low_latency: bool = True,
        rs485: bool = False,
        rts: bool | None = None,
        dtr: bool | None = None,
        exclusive: bool | None = None,
        latency_s: float | None = None,
    ) -> None:
        self.port = port
        self.baudrate = baudrate
        self.echo = echo
        self.low_latency = low_latency
        self.rs485 = rs485
        self.rts = rts
        self.dtr = dtr
        self.exclusive = exclusive
        self.latency_s = latency_s if latency_s is not None else 0.0
        self._detect_latency = latency_s is None
        self._serial: serial.SerialBase | None = None
        self._fd = -1
        self._loop: asyncio.AbstractEventLoop | None = None
        self._receiver: _Receiver | None = None
        self._pending_out = bytearray()
        self._held = b""
        """Bytes :meth:`write_soon` holds until the loop's next iteration."""
        self._timer: asyncio.TimerHandle | None = None
        """The deadline timer of :meth:`read_waiter`, due at ``_timer_at``."""
        self._timer_at = 0.0
        self._deadline = 0.0
        """The deadline of the pending read waiter."""
        self._empty_reads = 0

    @property
    def is_open(self) -> bool:
        return self._receiver is not None and not self._receiver.lost

    async def open(self) -> None:
        """Open and tune the port; raises :class:`TransportError` ``cannot open: <reason>``."""
        if self.is_open:
            return
        loop = asyncio.get_running_loop()
        kwargs: dict[str, Any] = {"baudrate": self.baudrate, "timeout": 0}
        if self.exclusive is not None:
            kwargs["exclusive"] = self.exclusive
        try:
            port = serial.serial_for_url(self.port, **kwargs)
            fd = port.fileno()
        except (serial.SerialException, OSError, ValueError, AttributeError) as exc:
            raise TransportError(f"cannot open: {exc}", port=self.port) from None
        os.set_blocking(fd, False)
        self._serial, self._fd, self._loop = port, fd, loop
        self._receiver = _Receiver()
        self._pending_out = bytearray()
        self._held = b""
        self._empty_reads = 0
        self._tune(port)
        loop.add_reader(fd, self._on_readable)
        if self._detect_latency:
            self.latency_s = ftdi_latency_s(self.port) or 0.0
            if self.latency_s > 0.002:
                log.info(
                    "usb_latency_timer_high", port=self.port,
                    latency_ms=round(self.latency_s * 1e3),
                    hint="set it to 1 in /sys/bus/usb-serial/devices/*/latency_timer",
                )

    def _on_readable(self) -> None:
        receiver = self._receiver
        if receiver is None:
            return
        try:
            data = os.read(self._fd, _READ_CHUNK)
        except BlockingIOError:
            return
        except OSError as exc:  # EIO: the other end of a pty went away; a USB adapter unplugged
            self._lose(exc)
            return
        if not data:
            # readable yet empty: a flush raced the wake-up, or the device hung up (then the
            # loop keeps reporting it readable, and the empties keep coming)
            self._empty_reads += 1
            if self._empty_reads >= _EMPTY_READS_LOST:
                self._lose(None)
            return
        self._empty_reads = 0
        buffered = receiver.buffer  # receiver.data_received(data), inline
        receiver.buffer = buffered + data if buffered else data
        waiter = receiver.waiter
        if waiter is not None and not waiter.done():
            waiter.set_result(None)

    def _on_writable(self) -> None:
        try:
            n = os.write(self._fd, self._pending_out)
        except BlockingIOError:
            return
        except OSError as exc:
            self._lose(exc)
            return
        del self._pending_out[:n]
        if not self._pending_out and self._loop is not None:
            self._loop.remove_writer(self._fd)

    def _lose(self, exc: Exception | None) -> None:
        if self._loop is not None and self._fd >= 0:
            self._loop.remove_reader(self._fd)
            self._loop.remove_writer(self._fd)
        if self._receiver is not None:
            self._receiver.connection_lost(exc)

    def _tune(self, port: serial.Serial) -> None:
        def attempt(what: str, action: Callable[[], object]) -> None:
            try:
                action()
            except (OSError, ValueError, NotImplementedError, AttributeError) as exc:
                log.debug("port_option_refused", port=self.port, option=what, reason=str(exc))

        if self.low_latency:
            attempt("low-latency mode", lambda: port.set_low_latency_mode(True))
        if self.rs485:
            from serial.rs485 import RS485Settings

            attempt("RS-485 mode", lambda: setattr(port, "rs485_mode", RS485Settings()))
        if self.rts is not None:
            attempt("RTS", lambda: setattr(port, "rts", self.rts))
        if self.dtr is not None:
            attempt("DTR", lambda: setattr(port, "dtr", self.dtr))

    async def close(self) -> None:
        self._release()
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None
        port, self._serial = self._serial, None
        receiver, self._receiver = self._receiver, None
        if port is not None:
            if self._loop is not None and not self._loop.is_closed():
                self._loop.remove_reader(self._fd)
                self._loop.remove_writer(self._fd)
            with contextlib.suppress(*_FLUSH_ERRORS):
                port.close()
            self._fd = -1
            await asyncio.sleep(0)
        if receiver is not None:
            receiver.lost = True
            receiver._wake()

    def _live(self) -> _Receiver:
        receiver = self._receiver
        if receiver is None:
            raise TransportError("not open", port=self.port)
        if receiver.lost:
            reason = f": {receiver.reason}" if receiver.reason else ""
            raise TransportError(f"port lost{reason}", port=self.port)
        return receiver

    def write(self, data: bytes) -> None:
        held = self._held
        if held:
            self._held = b""
            data = held + data
        receiver = self._receiver
        if receiver is None or receiver.lost or self._pending_out or self._fd < 0:
            self._send(data)  # raises, queues behind a remainder, or goes through pyserial
            return
        try:  # _send's usual case, inline: the driver takes it all at once
            n = os.write(self._fd, data)
        except (BlockingIOError, OSError):
            n = 0
        if n < len(data):
            self._send(data[n:])

    def write_soon(self, data: bytes) -> None:
        """:meth:`write` of ``data`` held until the loop's next iteration, unless a write
        before then takes it along (:meth:`Transport.write_soon`)."""
        self._live()
        if not self._held:
            loop = self._loop
            assert loop is not None
            loop.call_soon(self._release)
        self._held += data

    def _release(self) -> None:
        """Write what :meth:`write_soon` held, if no write took it along; a port lost since is
        said by its next use."""
        held = self._held
        if held:
            self._held = b""
            with contextlib.suppress(TransportError):
                self._send(held)

    def _send(self, data: bytes) -> None:
        """Hand ``data`` to the driver (a remainder it will not take at once to the loop's
        writer callback)."""
        self._live()
        if self._pending_out:
            self._pending_out += data
            return
        try:
            n = os.write(self._fd, data)
        except BlockingIOError:
            n = 0
        except OSError as exc:
            self._lose(exc)
            self._live()
            return
        if n < len(data):
            self._pending_out += data[n:]
            assert self._loop is not None
            self._loop.add_writer(self._fd, self._on_writable)

    async def read(self, deadline: float) -> bytes:
        waiter = self.read_waiter(deadline)
        if waiter is not None:
            try:
                await waiter
            except asyncio.CancelledError:
                self._disarm()
                raise
        return self.take()

    def read_waiter(self, deadline: float) -> asyncio.Future[None] | None:
        """See :meth:`Transport.read_waiter`. The deadline rides on one timer the transport
        keeps armed: a waiter whose deadline is no earlier than the timer's keeps it (when it
        fires early, it is armed again for the waiter's own deadline), so a reply that comes
        in time costs no timer of its own; a timer due within :data:`TIMER_REARM_WITHIN_S`
        is moved to the new deadline instead."""
        receiver = self._receiver
        if receiver is None or (receiver.lost and not receiver.buffer):
            self._live()
        assert receiver is not None
        if receiver.buffer:
            return None
        loop = self._loop
        assert loop is not None
        now = loop.time()
        if now >= deadline:
            return None
        waiter = receiver.waiter = loop.create_future()
        self._deadline = deadline
        timer_at = self._timer_at
        if (self._timer is None or timer_at > deadline
                or (timer_at < deadline and timer_at - now < TIMER_REARM_WITHIN_S)):
            if self._timer is not None:
                self._timer.cancel()
            self._timer_at = deadline
            self._timer = loop.call_at(deadline, self._on_deadline)
        return waiter

    def _on_deadline(self) -> None:
        """The transport's timer: the waiter's deadline has come (its read returns), or it
        fired for an earlier one (armed again for the waiter's)."""
        self._timer = None
        receiver = self._receiver
        waiter = receiver.waiter if receiver is not None else None
        if waiter is None or waiter.done():
            return
        if self._timer_at >= self._deadline:
            waiter.set_result(None)
            return
        loop = self._loop
        assert loop is not None
        self._timer_at = self._deadline
        self._timer = loop.call_at(self._deadline, self._on_deadline)

    def take(self) -> bytes:
        receiver = self._receiver
        if receiver is None:
            self._live()
        assert receiver is not None
        receiver.waiter = None  # the timer stays armed for the next waiter
        data = receiver.buffer  # self._take(receiver), inline
        if data:
            receiver.buffer = b""
            return data
        return self._take(receiver)

    def _disarm(self) -> None:
        """Forget the read waiter (its reader went away); the timer finds none."""
        if self._receiver is not None:
            self._receiver.waiter = None

    def poll(self) -> bytes:
        """What :meth:`read` returns with a deadline already passed, after reading the
        descriptor at once (what the loop's reader callback would do when it next ran)."""
        receiver = self._receiver
        if receiver is None or (receiver.lost and not receiver.buffer):
            self._live()
        assert receiver is not None
        if not receiver.buffer:
            self._read_now(receiver)
        return self._take(receiver)

    def _take(self, receiver: _Receiver) -> bytes:
        """What ``receiver`` holds, emptied; raises (:meth:`_live`) when the port was lost
        with nothing left to hand over."""
        data = receiver.buffer
        if data:
            receiver.buffer = b""
            return data
        if receiver.lost:
            self._live()
        return b""

    def _read_now(self, receiver: _Receiver) -> None:
        """Read the port into ``receiver`` without waiting (the reader callback's work, but
        an empty read is no sign of a hang-up here: the port is read without being readable,
        and with VMIN 0 a tty answers an empty read with no bytes rather than EAGAIN)."""
        try:
            data = os.read(self._fd, _READ_CHUNK)
        except BlockingIOError:
            return
        except OSError as exc:
            self._lose(exc)
            return
        if data:
            self._empty_reads = 0
            receiver.data_received(data)

    def drop_buffered(self) -> bool:
        receiver = self._receiver
        if receiver is None or not receiver.buffer:
            return False
        receiver.buffer = b""
        return True

    def reset_input(self) -> None:
        receiver = self._receiver
        if receiver is None:
            return
        receiver.buffer = b""
        if self._serial is not None:
            try:
                self._serial.reset_input_buffer()
            except _FLUSH_ERRORS as exc:
                log.debug("input_flush_failed", port=self.port, reason=str(exc))


def SerialTransportFactory(port: str, baudrate: int = 1_000_000, **options: Any) -> SerialTransport:
    """Build a :class:`SerialTransport` (what the ``serial`` transport plugin builds).

    Raises :class:`ConfigError` naming an unknown option.
    """
    unknown = sorted(set(options) - _OPTIONS)
    if unknown:
        raise ConfigError(
            f"unknown serial transport option(s) {', '.join(unknown)}; "
            f"known: {', '.join(sorted(_OPTIONS))}",
            field="transport",
        )
    return SerialTransport(port, baudrate, **options)
