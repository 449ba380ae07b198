"""Reference masters for ``hexa bench bus``: the least a master can do for a 2-byte READ.

They run in the same blocks as hexa and DynamixelSDK, against the same port, so that the
figures say how much of a round trip is the port and the servo behind it (the wire, the
emulator, the pty) and how much the master: :func:`bare_reads` spins without any framework,
:func:`bare_async_reads` sleeps in the asyncio loop as hexa does, with nothing else.
:func:`bare_steps` and :func:`bare_async_steps` do the same for ``hexa bench cycle``'s step.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import time

import serial

from hexa.bench.measure import Latencies
from hexa.errors import TransportError
from hexa.protocol.control_table import AX12A
from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import BROADCAST_ID, OVERHEAD, encode_instruction

_REPLY = OVERHEAD + 2
"""Bytes of the status packet of a 2-byte READ."""
_BARE_TIMEOUT_S = 0.01
PRESENT_POSITION = AX12A.PRESENT_POSITION.address
GOAL_POSITION = AX12A.GOAL_POSITION.address


def _spin_request(fd: int, request: bytes) -> bytes:
    """Write ``request``, then spin on a non-blocking ``os.read`` until a READ's status
    packet is in or the timeout passes; what came back. The port is read once more after
    the timeout is noticed, so a reply that came in time while this process was not
    running still counts."""
    os.write(fd, request)
    reply, give_up = b"", time.perf_counter() + _BARE_TIMEOUT_S
    while True:
        late = time.perf_counter() >= give_up
        with contextlib.suppress(BlockingIOError):
            reply += os.read(fd, 64)
        if len(reply) >= _REPLY or late:
            return reply


class AsyncPort:
    """The least an asyncio master can do: a reader callback on the port's descriptor
    resolves one future per wait (with a timer for its timeout); no bus, no parser."""

    def __init__(self, port: str, baudrate: int) -> None:
        self.fd = open_raw(port, baudrate)
        self.loop = asyncio.get_running_loop()
        self.received = bytearray()
        self._waiter: asyncio.Future[None] | None = None
        self.loop.add_reader(self.fd, self._on_readable)

    def _on_readable(self) -> None:
        with contextlib.suppress(BlockingIOError):
            self.received.extend(os.read(self.fd, 64))
        waiter = self._waiter
        if waiter is not None and not waiter.done():
            waiter.set_result(None)

    async def request(self, packet: bytes) -> bytearray:
        """Write ``packet`` and sleep until a READ's status packet is in or the timeout
        passes; what came back (the port read once more at the timeout)."""
        loop, received = self.loop, self.received
        received.clear()
        deadline = loop.time() + _BARE_TIMEOUT_S
        os.write(self.fd, packet)
        while len(received) < _REPLY and loop.time() < deadline:
            future = self._waiter = loop.create_future()
            timer = loop.call_at(deadline, future.cancel)
            with contextlib.suppress(asyncio.CancelledError):
                await future
            timer.cancel()
        if len(received) < _REPLY:  # what came in time while the loop ran its timer first
            with contextlib.suppress(BlockingIOError):
                received.extend(os.read(self.fd, 64))
        return received

    def close(self) -> None:
        self.loop.remove_reader(self.fd)
        os.close(self.fd)


def bare_reads(port: str, servo_id: int, count: int, baudrate: int) -> Latencies:
    """The same READs from the least a master can do: ``os.write`` the pre-encoded request,
    then spin on a non-blocking ``os.read`` until the 8 status bytes are in (no parsing
    beyond the id, no framework). What it measures is the floor of the port and the servo
    behind it (wire, emulator, pty), not a master worth having: it burns its core."""
    request = encode_instruction(servo_id, Instruction.READ, bytes((PRESENT_POSITION, 2)))
    fd = open_raw(port, baudrate)
    out = Latencies()
    clock = time.perf_counter
    try:
        for _ in range(count):
            t0 = clock()
            reply = _spin_request(fd, request)
            out.note(clock() - t0 if len(reply) >= _REPLY and reply[2] == servo_id else None)
    finally:
        os.close(fd)
    return out


async def bare_async_reads(port: str, servo_id: int, count: int, baudrate: int) -> Latencies:
    """The same READs from the least an asyncio master can do (:class:`AsyncPort`). The
    floor for any master that sleeps in the event loop rather than spinning."""
    request = encode_instruction(servo_id, Instruction.READ, bytes((PRESENT_POSITION, 2)))
    link = AsyncPort(port, baudrate)
    out = Latencies()
    clock = time.perf_counter
    try:
        for _ in range(count):
            t0 = clock()
            reply = await link.request(request)
            out.note(clock() - t0 if len(reply) >= _REPLY and reply[2] == servo_id else None)
    finally:
        link.close()
    return out


def open_raw(port: str, baudrate: int) -> int:
    """``port`` opened by pyserial (raw, ``baudrate``), its descriptor non-blocking and ours."""
    try:
        handle = serial.Serial(port, baudrate, timeout=0)
    except (serial.SerialException, OSError, ValueError) as exc:
        raise TransportError(f"cannot open: {exc}", port=port) from None
    fd = os.dup(handle.fileno())
    handle.close()
    os.set_blocking(fd, False)
    return fd


def _step_packets(written: list[int], femurs: list[int], k: int) -> tuple[bytes, list[bytes]]:
    """Step ``k``'s SYNC WRITE of ``written`` set points (moving a tick) and femur READs."""
    goal = (500 + k % 2).to_bytes(2, "little")
    params = bytearray((GOAL_POSITION, 2))
    for servo_id in written:
        params.append(servo_id)
        params += goal
    sync = encode_instruction(BROADCAST_ID, Instruction.SYNC_WRITE, params)
    reads = [encode_instruction(f, Instruction.READ, bytes((PRESENT_POSITION, 2))) for f in femurs]
    return sync, reads


def bare_steps(
    port: str, written: list[int], femurs: list[int], count: int, baudrate: int
) -> Latencies:
    """The swing-down step of ``hexa bench cycle`` from the least a master can do: the SYNC
    WRITE written and not waited out (the UART sends the first READ after it), each READ
    answered by spinning on a non-blocking ``os.read``. Return delay as the servos have it
    (the hexa block before it sets 0)."""
    fd = open_raw(port, baudrate)
    out = Latencies()
    clock = time.perf_counter
    try:
        for k in range(count):
            sync, reads = _step_packets(written, femurs, k)
            t0 = clock()
            os.write(fd, sync)
            if all(len(_spin_request(fd, request)) >= _REPLY for request in reads):
                out.samples.append(clock() - t0)
            else:
                out.failures += 1
    finally:
        os.close(fd)
    return out


async def bare_async_steps(
    port: str, written: list[int], femurs: list[int], count: int, baudrate: int
) -> Latencies:
    """The same steps from the least an asyncio master can do (:class:`AsyncPort`)."""
    link = AsyncPort(port, baudrate)
    out = Latencies()
    clock = time.perf_counter
    try:
        for k in range(count):
            sync, reads = _step_packets(written, femurs, k)
            t0 = clock()
            os.write(link.fd, sync)
            for request in reads:
                if len(await link.request(request)) < _REPLY:
                    out.failures += 1
                    break
            else:
                out.samples.append(clock() - t0)
    finally:
        link.close()
    return out
