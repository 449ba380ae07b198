"""A submitted transaction with its progress, how one runs on the wire, and the guard that
keeps the transport to the task holding the bus."""

from __future__ import annotations

import abc
import asyncio
from collections.abc import Coroutine
from typing import Any, Literal

from hexa import log as hexa_log
from hexa.bus.late import LATE_REPLY_WINDOW, LateReplies
from hexa.bus.retry import RetryPolicy
from hexa.bus.stats import StatsRecorder
from hexa.bus.timing import Timing, byte_time
from hexa.bus.wait import ReplyWait
from hexa.errors import BusTimeout, CorruptReply
from hexa.protocol.codec import Codec, StatusParser
from hexa.protocol.packet import StatusPacket
from hexa.transports.base import Transport

log = hexa_log.get_logger("hexa.bus")

_OK, _TIMEOUT, _CORRUPT = 0, 1, 2
_BYTE_TIMES: dict[int, float] = {}
"""``byte_time(baud)`` by baud rate (a reply-less request's wire time at every control tick)."""


class Transaction:
    """One submitted request: its packet, the reply it waits for, its caller's future (``None``
    when the caller runs it itself, or left it mid-way), and how far it has got, so that the
    actor can finish an attempt a cancelled caller left on the wire."""

    __slots__ = (
        "attempts", "bad_length", "corrupt_before", "deadline", "echo_left", "expect",
        "future", "got", "on_wire", "only_corrupt", "optional", "packet", "reply_id",
        "reply_params", "retry", "t0", "timeout", "timeout_s",
    )

    def __init__(
        self,
        future: asyncio.Future[StatusPacket | None] | None,
        packet: bytes,
        reply_id: int | None,
        reply_params: int,
        retry: RetryPolicy | None,
        timeout: float | None,
        optional: bool,
    ) -> None:
        self.future = future
        self.packet = packet
        self.reply_id = reply_id
        self.reply_params = reply_params
        self.retry = retry
        self.timeout = timeout
        self.optional = optional
        self.attempts = 0
        """Attempts written to the wire so far."""
        self.t0 = 0.0
        """When the transaction started (for the latency histogram)."""
        self.timeout_s = 0.0
        """The reply timeout of each attempt."""
        self.on_wire = False
        """An attempt is written and its reply (or wire time) not yet waited out."""
        self.deadline = 0.0
        """When the attempt on the wire ends: its reply deadline, or its wire time."""
        self.echo_left = 0
        """Echoed request bytes still to skip."""
        self.corrupt_before = 0
        """The parser's corrupt count when the attempt was written."""
        self.bad_length = False
        """The attempt got a status of the right id but the wrong length."""
        self.only_corrupt = True
        """Every failed attempt so far was corrupt (none timed out)."""
        self.expect: tuple[tuple[int, int], ...] = ()
        """A request several servos answer in turn (SYNC READ, BULK READ): ``(id, number of
        parameters)`` of each status packet, in order (``reply_id`` is the first's)."""
        self.got: list[StatusPacket] = []
        """The status packets of :attr:`expect` received so far in this attempt."""


class TransportGuard:
    """The bus's handle on its transport: wire operations refuse every task but the one that
    holds the bus — the actor, or a caller running a transaction on the idle bus itself."""

    __slots__ = ("owner", "transport")

    def __init__(self, transport: Transport) -> None:
        self.transport = transport
        self.owner: asyncio.Task[object] | None = None
        """The task holding the bus (set by the bus as the bus changes hands)."""

    def _check(self) -> None:
        if asyncio.current_task() is not self.owner:
            raise RuntimeError(
                f"{self.transport.port}: the transport belongs to its bus actor; "
                "submit transactions to the Bus instead"
            )

    def write(self, data: bytes) -> None:
        self._check()
        self.transport.write(data)

    async def read(self, deadline: float) -> bytes:
        self._check()
        return await self.transport.read(deadline)

    def reset_input(self) -> None:
        self._check()
        self.transport.reset_input()


class TransactionRunner(abc.ABC):
    """Runs one transaction on the wire: reset input → write → [skip echo] → parse until the
    reply or the deadline → retry or resolve. Mixed into :class:`hexa.bus.Bus`, whose task
    holding the bus (the actor or a caller on the fast path) calls :meth:`_execute`.

    A request that gets no reply (SYNC WRITE, broadcast) is normally waited out: the
    transaction ends when its bytes have crossed the line. On a transport that queues writes
    like a UART (``queues_writes``, and no echo to swallow) it ends as soon as it is written:
    no servo answers it, so the next request can follow it at once — the UART sends it after
    the queued bytes — and that request's reply deadline counts from when the queued bytes are
    out (``_queued_until``). Only one reply-less request waits in the queue at a time: the
    next one first lets it clear the line, so a caller writing in a loop still yields.
    """

    _transport: Transport
    _parser: StatusParser
    codec: Codec
    _rec: StatsRecorder
    _late: LateReplies
    """Replies that may still come after their attempt failed (:mod:`hexa.bus.late`)."""
    _last_error: dict[int, int]
    _attempt_start: float
    _queued_until: float
    """When the reply-less request last written (and left queued) is out on the wire."""
    retry: RetryPolicy
    timing: Timing
    echo: bool
    _wait: ReplyWait | None
    """How a reply is waited for (``None``: sleep in the loop)."""
    _log_debug: bool
    """Log retries and servo errors (decided once, when the bus is built)."""
    _quiet: bool
    """The line is quiet: the last reply came whole as the usual one and nothing else is due
    (no late reply), so a request needs no driver flush of the input first
    (:meth:`_clear_input`)."""

    @abc.abstractmethod
    def _reply_window_end(self, start: float, request_len: int, reply_id: int,
                          reply_params: int) -> float:
        """When a spinning reply wait stops spinning (the bus computes it)."""

    @abc.abstractmethod
    def timeout_for(self, request_len: int, reply_id: int, reply_params: int) -> float:
        """The reply timeout of a request (the bus computes it from its settings)."""

    @abc.abstractmethod
    def timeout_for_replies(self, request_len: int, expect: tuple[tuple[int, int], ...]) -> float:
        """The timeout of a request answered by several status packets in turn."""

    async def _execute(
        self, txn: Transaction, loop: asyncio.AbstractEventLoop, first: bytes | None = None
    ) -> StatusPacket | None:
        """Run ``txn`` to its end (or resume it); ``first``: what the caller already read of
        the reply to the attempt on the wire, not the whole reply (``FastRead``)."""
        rec = self._rec
        reply_id = txn.reply_id
        if not txn.attempts:  # a fresh transaction (else: resuming one a caller left)
            rec.transactions += 1
            txn.t0 = loop.time()
            if reply_id is not None:
                txn.timeout_s = (
                    txn.timeout
                    if txn.timeout is not None
                    else self.timeout_for_replies(len(txn.packet), txn.expect)
                    if txn.expect
                    else self.timeout_for(len(txn.packet), reply_id, txn.reply_params)
                )
        retry = txn.retry or self.retry
        timeout = txn.timeout_s
        while True:
            if not txn.on_wire:
                if (self._late and reply_id in self._late) or (
                    reply_id is None and self._queued_until > loop.time()
                ):
                    await self._clear_way(txn, loop)
                self._write_attempt(txn, loop)
            if first is not None:
                outcome, status = await self._receive(txn, loop, first)
                first = None
            elif reply_id is not None and not txn.echo_left and not txn.expect:
                # the usual reply: the whole status packet in the first read
                wait = self._wait
                if wait is None:
                    data = await self._transport.read(txn.deadline)
                else:
                    data = await wait.read(
                        self._transport, loop.time(),
                        self._reply_window_end(self._attempt_start, len(txn.packet), reply_id,
                                               txn.reply_params),
                        txn.deadline,
                    )
                status = self._whole_reply(txn, data)
                if status is not None:
                    outcome = _OK
                    self._quiet = True
                else:
                    outcome, status = await self._receive(txn, loop, data)
            else:
                outcome, status = await self._receive(txn, loop)
            txn.on_wire = False
            attempts = txn.attempts
            if outcome != _OK and reply_id is not None:
                # the failed attempt's reply may still come: this transaction's retries may
                # take it (the same question), a later transaction must never (hexa.bus.late)
                self._note_late(txn, self._attempt_start + LATE_REPLY_WINDOW * timeout)
            if outcome == _OK:
                rec.latency.add(loop.time() - txn.t0)
                for answer in txn.got if txn.expect else () if status is None else (status,):
                    self._note_error(answer.servo_id, answer.code, loop)
                return status
            if outcome == _TIMEOUT:
                if txn.optional:
                    return None
                rec.timeouts += 1
                txn.only_corrupt = False
            else:
                rec.corrupt += 1
            what: Literal["timeout", "corrupt"] = "timeout" if outcome == _TIMEOUT else "corrupt"
            if not retry.should_retry(what, attempts):
                break
            rec.retries += 1
            if self._log_debug:
                log.debug("retry", servo=reply_id, cause=what, attempt=attempts + 1,
                          t=round(loop.time(), 6))
        rec.failures += 1
        assert reply_id is not None
        if self._log_debug:
            log.debug("transaction_failed", servo=reply_id, attempts=txn.attempts,
                      timeout_ms=round(timeout * 1e3, 3), corrupt=txn.only_corrupt,
                      t=round(loop.time(), 6))
        if txn.only_corrupt:
            raise CorruptReply(reply_id, txn.attempts)
        if txn.expect:  # name the first servo that did not answer
            reply_id = txn.expect[min(len(txn.got), len(txn.expect) - 1)][0]
        raise BusTimeout(reply_id, timeout, txn.attempts)

    def _start_unanswered(
        self, txn: Transaction, loop: asyncio.AbstractEventLoop
    ) -> Coroutine[Any, Any, None] | None:
        """:meth:`_execute` of a fresh transaction no reply comes to (a SYNC WRITE, a
        broadcast), as far as it goes without waiting: count, write, then leave it queued or
        let it clear the line. Returns ``None`` when it is done — on a virtual-time loop the
        wire time usually passes by a clock jump — else the coroutine that waits the rest (or,
        with a queued request to clear first, all of it: :meth:`_execute_unanswered`). A caller
        cancelled after the write hands it to the actor as on the general path (``on_wire``
        still set)."""
        t0 = loop.time()
        if self._queued_until > t0:
            return self._execute_unanswered(txn, loop)
        rec = self._rec
        rec.transactions += 1
        txn.t0 = t0
        self._write_attempt(txn, loop)
        if self._transport.queues_writes and not self.echo:
            self._queued_until = txn.deadline  # nothing answers it: leave it queued
        elif txn.echo_left:
            return self._end_unanswered(txn, loop, None)
        else:  # _wait_wire without an echo
            until = txn.deadline
            delay = until - loop.time()
            if delay > 0:
                jump = getattr(loop, "jump_to", None)
                if jump is None or not jump(until):
                    return self._end_unanswered(txn, loop, delay)
        txn.on_wire = False
        rec.latency.add(loop.time() - t0)
        return None

    async def _end_unanswered(
        self, txn: Transaction, loop: asyncio.AbstractEventLoop, delay: float | None
    ) -> None:
        """The rest of :meth:`_start_unanswered`: sleep ``delay`` (``None``: swallow the echo
        and wait out the wire time), then the latency."""
        if delay is None:
            await self._wait_wire(txn, loop)
        else:
            await asyncio.sleep(delay)
        txn.on_wire = False
        self._rec.latency.add(loop.time() - txn.t0)

    async def _execute_unanswered(
        self, txn: Transaction, loop: asyncio.AbstractEventLoop
    ) -> None:
        """:meth:`_execute` of a fresh reply-less transaction in one coroutine: count, clear
        the way, write, leave it queued or let it clear the line, note the latency."""
        rec = self._rec
        rec.transactions += 1
        txn.t0 = t0 = loop.time()
        if self._queued_until > t0:
            await self._clear_way(txn, loop)
        self._write_attempt(txn, loop)
        if self._transport.queues_writes and not self.echo:
            self._queued_until = txn.deadline  # nothing answers it: leave it queued
        else:
            await self._wait_wire(txn, loop)
        txn.on_wire = False
        rec.latency.add(loop.time() - txn.t0)

    def _note_late(self, txn: Transaction, until: float) -> None:
        """The replies ``txn``'s failed attempt still awaited may come until ``until``."""
        if txn.expect:
            for servo_id, n_params in txn.expect[len(txn.got):]:
                self._late.note(servo_id, n_params, until)
        elif txn.reply_id is not None:
            self._late.note(txn.reply_id, txn.reply_params, until)

    async def _clear_way(self, txn: Transaction, loop: asyncio.AbstractEventLoop) -> None:
        """Before an attempt: wait out a late reply it could be taken for, or (a reply-less
        request) the reply-less request still queued ahead of it."""
        if self._late and txn.reply_id in self._late:
            await self._outwait_late_reply(txn, loop)
        queued = self._queued_until
        if txn.reply_id is None and queued > loop.time():
            await asyncio.sleep(queued - loop.time())  # one reply-less request queued at most

    def _clear_input(self) -> None:
        """Before a request: discard what was received and not read. On a quiet line nothing
        can be due, so only the transport's own buffer is dropped (unless it held bytes: then
        the driver is flushed too); a request that expects a reply makes the line not quiet
        until its reply comes whole."""
        transport = self._transport
        if not self._quiet or self._late or transport.drop_buffered():
            transport.reset_input()

    def _write_attempt(self, txn: Transaction, loop: asyncio.AbstractEventLoop) -> None:
        """Write one attempt of ``txn`` and note what its reply phase needs."""
        transport = self._transport  # the guard is for others: this task holds the bus
        packet = txn.packet
        parser = self._parser
        self._clear_input()
        if txn.reply_id is not None:
            self._quiet = False
        if len(parser):
            parser.clear()
        if txn.reply_id is None and transport.queues_writes and not self.echo:
            transport.write_soon(packet)  # left queued: the next request goes with it
        else:
            transport.write(packet)
        start = loop.time()
        queued = self._queued_until
        if queued > start:  # it goes on the wire once the queued bytes are out
            start = queued
        self._attempt_start = start
        self._rec.bytes_tx += len(packet)
        txn.attempts += 1
        txn.on_wire = True
        txn.echo_left = len(packet) if self.echo else 0
        txn.bad_length = False
        txn.corrupt_before = parser.corrupt
        if txn.expect:
            txn.got = []
        if txn.reply_id is None:
            baud = transport.baudrate
            per_byte = _BYTE_TIMES.get(baud)
            if per_byte is None:
                per_byte = _BYTE_TIMES[baud] = byte_time(baud)
            txn.deadline = start + len(packet) * per_byte  # wire_time(len(packet), baud)
        else:
            txn.deadline = start + txn.timeout_s

    def _whole_reply(self, txn: Transaction, data: bytes) -> StatusPacket | None:
        """``data`` as the awaited status packet when it is exactly that, whole and valid,
        with nothing else before it (the usual reply: one read); else ``None`` and the
        incremental parser decides. The parser would return the same packet."""
        reply_id = txn.reply_id
        if reply_id is None or len(self._parser):
            return None
        reply = self.codec.usual_reply(data, reply_id, txn.reply_params)
        if reply is None:
            return None
        self._rec.bytes_rx += len(data)
        return StatusPacket(reply_id, reply[0], reply[1])

    async def _receive(
        self, txn: Transaction, loop: asyncio.AbstractEventLoop, first: bytes | None = None
    ) -> tuple[int, StatusPacket | None]:
        """The reply phase of the attempt on the wire, starting with ``first`` (bytes already
        read, if any); every step is kept in ``txn``, so a cancellation between two reads
        loses nothing."""
        if txn.reply_id is None:
            if self._transport.queues_writes and not self.echo:
                self._queued_until = txn.deadline  # nothing answers it: leave it queued
            else:
                await self._wait_wire(txn, loop)
            return _OK, None
        read, parser, rec = self._transport.read, self._parser, self._rec
        deadline = txn.deadline
        while True:
            if first is None:
                data = await read(deadline)
            else:
                data, first = first, None
            if not data:
                if loop.time() < deadline:
                    continue
                corrupt = txn.bad_length or parser.corrupt != txn.corrupt_before
                return (_CORRUPT if corrupt else _TIMEOUT), None
            rec.bytes_rx += len(data)
            if txn.echo_left:
                skip = min(txn.echo_left, len(data))
                txn.echo_left -= skip
                if skip == len(data):
                    continue
                data = data[skip:]
            if txn.expect:
                status = self._collect(txn, parser.feed(data))
                if status is not None:
                    return _OK, status
                continue
            late = self._late
            for status in parser.feed(data):
                if status.servo_id != txn.reply_id:
                    if not (late and late.arrived(status.servo_id, len(status.params))):
                        rec.wrong_id += 1
                elif len(status.params) != txn.reply_params:
                    if not (late and late.arrived(status.servo_id, len(status.params))):
                        txn.bad_length = True
                else:
                    return _OK, status

    def _collect(self, txn: Transaction, packets: list[StatusPacket]) -> StatusPacket | None:
        """Take the status packets of a request several servos answer, in their order; the
        last one once all have come."""
        got, expect, late = txn.got, txn.expect, self._late
        for status in packets:
            servo_id, n_params = expect[len(got)]
            if status.servo_id != servo_id:
                if not (late and late.arrived(status.servo_id, len(status.params))):
                    self._rec.wrong_id += 1
            elif len(status.params) != n_params:
                if not (late and late.arrived(status.servo_id, len(status.params))):
                    txn.bad_length = True
            else:
                got.append(status)
                if len(got) == len(expect):
                    return status
        return None

    def _note_error(
        self, servo_id: int, error: int, loop: asyncio.AbstractEventLoop | None = None
    ) -> None:
        """Keep the error byte of a status packet from ``servo_id`` (and count it)."""
        self._last_error[servo_id] = error
        if error:
            self._rec.servo_errors += 1
            if self._log_debug:
                now = (loop or asyncio.get_running_loop()).time()
                log.debug("servo_error", servo=servo_id,
                          error=str(self.codec.error_flags(error)), t=round(now, 6))

    async def _outwait_late_reply(self, txn: Transaction, loop: asyncio.AbstractEventLoop) -> None:
        """Before a fresh request whose reply would be as long as a late reply still pending
        from the same servo, discard whatever arrives until that reply can no longer come:
        Protocol 1.0 has no sequence numbers, so it would pass for the answer to this one. A
        retry waits for nothing: a pending reply of its length is its own transaction's (a
        fresh transaction found none, or waited it out)."""
        if txn.attempts:
            return
        now = loop.time()
        expect = txn.expect or ((txn.reply_id, txn.reply_params),)
        untils = [(sid, n, self._late.pending(sid, n, now)) for sid, n in expect
                  if sid is not None]
        until = max((u for _, _, u in untils if u is not None), default=None)
        if until is None:
            return
        while loop.time() < until:
            data = await self._transport.read(until)
            self._rec.bytes_rx += len(data)
        for sid, n, _ in untils:
            self._late.forget(sid, n)

    async def _wait_wire(self, txn: Transaction, loop: asyncio.AbstractEventLoop) -> None:
        """Let a request with no reply clear the line (and swallow its echo)."""
        until = txn.deadline
        if txn.echo_left:
            deadline = until + self.timing.margin_s
            while txn.echo_left > 0:
                data = await self._transport.read(deadline)
                if not data and loop.time() >= deadline:
                    break
                self._rec.bytes_rx += len(data)
                txn.echo_left -= len(data)
        delay = until - loop.time()
        if delay > 0:
            # on the virtual-time loop, with nothing else due first, move the clock there
            # without a timer and a loop iteration (what the loop would do, only cheaper)
            jump = getattr(loop, "jump_to", None)
            if jump is None or not jump(until):
                await asyncio.sleep(delay)
