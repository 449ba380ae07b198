"""The READ on the idle bus in one coroutine: what ``read_bytes`` → ``transact`` → ``_execute`` do
for the usual reply (the whole status packet in the first read), without their two coroutine
frames; ``read`` of a register decodes it. Anything else falls back to those, or resumes there."""

from __future__ import annotations

import asyncio
from typing import TYPE_CHECKING

from hexa import log as hexa_log
from hexa.bus.client import BusOperations, raise_for_error
from hexa.bus.stats import LATENCY_BATCH
from hexa.bus.transaction import Transaction
from hexa.errors import TransportError
from hexa.protocol.control_table import Register
from hexa.protocol.packet import StatusPacket

if TYPE_CHECKING:
    from hexa.bus.actor import Bus

log = hexa_log.get_logger("hexa.bus")

_current_task = asyncio.current_task


class FastRead:
    """Mixed into :class:`hexa.bus.Bus` ahead of the operations: its ``read_bytes`` and
    ``read``."""

    async def read(
        self, servo_id: int, register: Register | str, *, raise_on_error: bool | None = None
    ) -> int:
        """The value of ``register`` (decoded little-endian by its size)."""
        if type(register) is not Register:  # a name: the general path looks it up
            return await BusOperations.read(self, servo_id, register,  # type: ignore[arg-type]
                                            raise_on_error=raise_on_error)
        data = await self.read_bytes(servo_id, register.address, register.size,
                                     raise_on_error=raise_on_error)
        return int.from_bytes(data, "little")

    async def read_bytes(
        self, servo_id: int, address: int, count: int, *, raise_on_error: bool | None = None
    ) -> bytes:
        """``count`` bytes of the control table from ``address``.

        Raises :class:`ConfigError` if the servo's Status Return Level is 0 (no READ reply)."""
        bus: Bus = self  # type: ignore[assignment]
        task = bus._task
        if (
            task is None
            or bus._busy
            or bus._current is not None
            or bus._queue
            or bus._closing
            or bus._failure is not None
            or bus.echo
        ):  # the general path (which also raises what it should)
            return await BusOperations.read_bytes(bus, servo_id, address, count,
                                                  raise_on_error=raise_on_error)
        codec = bus.codec
        key = (servo_id, address, count)
        plan = bus._read_plans.get(key)
        if plan is None:  # the request and its reply timeout, kept until a setting changes
            packet = codec.read(servo_id, address, count)  # checks the id and the range
            if bus.status_return_level(servo_id) < 1:  # the general path raises ConfigError
                return await BusOperations.read_bytes(bus, servo_id, address, count,
                                                      raise_on_error=raise_on_error)
            plan = (packet, bus.timeout_for(len(packet), servo_id, count))
            if len(bus._read_plans) < 4096:
                bus._read_plans[key] = plan
        packet, timeout = plan
        late = bus._late
        if late and servo_id in late:  # a late reply of this length may still come
            form = late.free_count(servo_id, address, count, bus.control_table.size,
                                   task.get_loop().time())
            if form is None:  # no READ of another length: the general path waits it out
                return await BusOperations.read_bytes(bus, servo_id, address, count,
                                                      raise_on_error=raise_on_error)
            if form != count:  # ask for more, so that the late reply is told apart
                data = await self.read_bytes(servo_id, address, form,
                                             raise_on_error=raise_on_error)
                return data[:count]
        # transact's fast path, then _execute's first attempt (its Transaction made only
        # when something needs it: a fallback to _execute, or a cancellation after the write)
        guard = bus._guard
        bus._busy = True
        loop = task.get_loop()
        guard.owner = _current_task(loop)
        txn: Transaction | None = None
        written = False
        try:
            rec = bus._rec
            rec.transactions += 1
            # _write_attempt, inline (on a quiet line the parser is empty: _clear_input)
            transport, parser = bus._transport, bus._parser
            if not bus._quiet or bus._late or transport.drop_buffered():
                transport.reset_input()
                if len(parser):
                    parser.clear()
            bus._quiet = False
            t0 = start = loop.time()  # the attempt starts as its request is written
            transport.write(packet)
            queued = bus._queued_until
            if queued > start:  # it goes on the wire once the queued bytes are out
                start = queued
            bus._attempt_start = start
            rec.bytes_tx += len(packet)
            deadline = start + timeout
            written = True
            wait = bus._wait
            if wait is None:
                if transport.has_read_waiter:  # transport.read(deadline), without its coroutine
                    waiter = transport.read_waiter(deadline)
                    if waiter is not None:
                        await waiter
                    data = transport.take()
                else:
                    data = await transport.read(deadline)
            else:
                window_end = bus._reply_window_end(start, len(packet), servo_id, count)
                data = await wait.read(transport, loop.time(), window_end, deadline)
            reply = codec.usual_reply(data, servo_id, count)  # the parser was just cleared
            if reply is None:  # anything but the usual reply: _execute takes it from here
                txn = _on_wire(packet, servo_id, count, t0, timeout, deadline, parser.corrupt)
                status = await bus._execute(txn, loop, data)
                assert status is not None
                code, params = status.code, status.params
            else:
                bus._quiet = True
                rec.bytes_rx += len(data)
                latencies = rec.latencies
                latencies.append(loop.time() - t0)
                if len(latencies) >= LATENCY_BATCH:
                    rec.fold()
                code, params = reply
                bus._last_error[servo_id] = code
                if code:
                    rec.servo_errors += 1
                    if bus._log_debug:
                        log.debug("servo_error", servo=servo_id,
                                  error=str(codec.error_flags(code)), t=round(loop.time(), 6))
        except asyncio.CancelledError:
            if written:  # it reached the wire: the actor finishes it
                if txn is None:
                    txn = _on_wire(packet, servo_id, count, t0, timeout, deadline,
                                   bus._parser.corrupt)
                bus._queue.appendleft(txn)
            raise
        except TransportError as exc:
            bus._fail(exc)
            raise
        finally:
            bus._busy = False
            guard.owner = task
            if bus._queue or bus._closing or bus._failure is not None:
                bus._wake()
        if code and (bus.raise_on_error if raise_on_error is None else raise_on_error):
            raise_for_error(StatusPacket(servo_id, code, params), codec)
        return params


def _on_wire(
    packet: bytes, servo_id: int, count: int, t0: float, timeout: float, deadline: float,
    corrupt_before: int,
) -> Transaction:
    """The Transaction of a READ whose first attempt is on the wire, as ``_write_attempt``
    leaves it (no echo); ``corrupt_before``: the parser's corrupt count, which nothing fed
    since the write."""
    txn = Transaction(None, packet, servo_id, count, None, None, False)
    txn.t0 = t0
    txn.timeout_s = timeout
    txn.attempts = 1
    txn.on_wire = True
    txn.deadline = deadline
    txn.corrupt_before = corrupt_before
    return txn
