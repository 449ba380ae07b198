"""A serial port through pyserial-asyncio: the transport that works on Linux, macOS and Windows.

``serial_asyncio.create_serial_connection`` opens the port (a device path, ``COM3``, or any
pyserial URL such as ``socket://host:port``) and feeds what arrives to an asyncio protocol,
whose bytes wake the one pending read; writes go through the asyncio transport. Port options
and tuning are those of :class:`~hexa.transports.serial.SerialTransport` (the lean POSIX
path, which skips the asyncio transport and owns the descriptor itself).

Which one ``serial`` means: the lean path where the port is a POSIX device, this one
elsewhere (Windows, pyserial URLs) — :func:`choose`. ``--transport pyserial-asyncio`` or
``serial-posix`` picks one by name.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
from typing import Any

import serial

from hexa.errors import TransportError
from hexa.transports.serial import (
    _FLUSH_ERRORS,
    SerialTransport,
    SerialTransportFactory,
    _Receiver,
    ftdi_latency_s,
)


class _Protocol(asyncio.Protocol):
    """Hands what pyserial-asyncio reads to the transport's receiver."""

    def __init__(self, receiver: _Receiver) -> None:
        self.receiver = receiver

    def data_received(self, data: bytes) -> None:
        self.receiver.data_received(data)

    def connection_lost(self, exc: Exception | None) -> None:
        self.receiver.connection_lost(exc)


class PyserialAsyncioTransport(SerialTransport):
    """A :class:`~hexa.transports.base.Transport` over ``serial_asyncio`` (same options as
    :class:`SerialTransport`)."""

    def __init__(self, port: str, baudrate: int = 1_000_000, **options: Any) -> None:
        super().__init__(port, baudrate, **options)
        self._asyncio: asyncio.Transport | None = None

    async def open(self) -> None:
        """Open and tune the port; raises :class:`TransportError` ``cannot open: <reason>``."""
        if self.is_open:
            return
        import serial_asyncio

        loop = asyncio.get_running_loop()
        receiver = _Receiver()
        kwargs: dict[str, Any] = {"baudrate": self.baudrate, "timeout": 0}
        if self.exclusive is not None:
            kwargs["exclusive"] = self.exclusive
        try:
            transport, _ = await serial_asyncio.create_serial_connection(
                loop, lambda: _Protocol(receiver), self.port, **kwargs
            )
        except (serial.SerialException, OSError, ValueError) as exc:
            raise TransportError(f"cannot open: {exc}", port=self.port) from None
        self._asyncio = transport
        self._serial = transport.serial
        self._loop = loop
        self._receiver = receiver
        self._tune(transport.serial)
        if self._detect_latency:
            self.latency_s = ftdi_latency_s(self.port) or 0.0

    async def close(self) -> None:
        self._release()
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None
        transport, self._asyncio = self._asyncio, None
        receiver, self._receiver = self._receiver, None
        self._serial = None
        if transport is not None:
            with contextlib.suppress(*_FLUSH_ERRORS):
                transport.close()
            await asyncio.sleep(0)
        if receiver is not None:
            receiver.lost = True
            receiver._wake()

    def _read_now(self, receiver: _Receiver) -> None:
        """Read what pyserial has waiting, as the asyncio transport's reader would."""
        port = self._serial
        if port is None:
            return
        try:
            waiting = port.in_waiting
            data = port.read(waiting) if waiting else b""
        except (OSError, serial.SerialException) as exc:
            receiver.connection_lost(exc)
            return
        if data:
            receiver.data_received(data)

    def _send(self, data: bytes) -> None:
        self._live()
        assert self._asyncio is not None
        self._asyncio.write(data)


def lean_path_available(port: str) -> bool:
    """True where :class:`SerialTransport` serves ``port``: POSIX, and a device, not a URL."""
    return os.name == "posix" and "://" not in port


def choose(port: str, baudrate: int = 1_000_000, **options: Any) -> SerialTransport:
    """``serial``: the lean POSIX path where it exists, pyserial-asyncio elsewhere."""
    port = port.removeprefix("serial:")
    if lean_path_available(port):
        return SerialTransportFactory(port, baudrate, **options)
    return PyserialAsyncioFactory(port, baudrate, **options)


def PosixSerialFactory(port: str, baudrate: int = 1_000_000, **options: Any) -> SerialTransport:
    """The ``serial-posix`` transport: the lean descriptor path, by name."""
    return SerialTransportFactory(port.removeprefix("serial-posix:"), baudrate, **options)


def PyserialAsyncioFactory(port: str, baudrate: int = 1_000_000,
                           **options: Any) -> PyserialAsyncioTransport:
    """The ``pyserial-asyncio`` transport (options checked as ``serial``'s)."""
    port = port.removeprefix("pyserial-asyncio:")
    SerialTransportFactory(port, baudrate, **options)  # raises ConfigError for a bad option
    return PyserialAsyncioTransport(port, baudrate, **options)
