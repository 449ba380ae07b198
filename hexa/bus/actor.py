"""The bus actor: one task owns the transport and runs transactions strictly one at a time.

Any number of coroutines call :meth:`Bus.transact` (or the operations built on it). On an idle
bus the caller runs its transaction in its own task, holding the bus's busy flag; otherwise it
appends the transaction to a queue and awaits its own future, and the actor task takes queued
transactions in order. Either way: reset input → write → [skip echo] → parse until the reply
or the deadline → retry or resolve. The line is half duplex, so nothing else is ever on it.
"""

from __future__ import annotations

import asyncio
import weakref
from collections import deque
from collections.abc import Mapping

from hexa import log as hexa_log
from hexa.bus.client import BusOperations
from hexa.bus.fast_read import FastRead
from hexa.bus.late import LateReplies
from hexa.bus.retry import RetryPolicy
from hexa.bus.settings import ServoSettings
from hexa.bus.stats import BusStats, StatsRecorder
from hexa.bus.timing import DEFAULT_RETURN_DELAY_S, Timing
from hexa.bus.transaction import Transaction, TransactionRunner, TransportGuard
from hexa.bus.wait import ReplyWait
from hexa.errors import BusClosed, TransportError
from hexa.protocol.codec import PROTOCOL1, Codec
from hexa.protocol.control_table import AX12A, ControlTable
from hexa.protocol.packet import StatusPacket
from hexa.transports.base import Transport

log = hexa_log.get_logger("hexa.bus")

_OWNED: weakref.WeakSet[Transport] = weakref.WeakSet()


class Bus(FastRead, BusOperations, TransactionRunner):
    """An asyncio Dynamixel master over one :class:`Transport`, speaking ``codec``'s protocol
    (:data:`~hexa.protocol.codec.PROTOCOL1` by default, or
    :data:`~hexa.protocol.codec.PROTOCOL2`; the ``protocol`` plugin role offers them).

    Use as ``async with Bus(transport) as bus:`` (or ``await bus.start()`` …
    ``await bus.aclose()``). Per-servo settings: ``return_delays`` (seconds) and
    ``status_return_levels`` override the defaults ``return_delay_s`` and
    ``status_return_level``. ``echo=None`` follows ``transport.echo``. With
    ``manage_transport`` the bus opens the transport on start and closes it on close.
    ``wait`` is how a reply is waited for: ``sleep``, ``spin`` or ``hybrid``
    (:mod:`hexa.bus.wait`; ``ValueError`` for another).
    """

    def __init__(
        self,
        transport: Transport,
        *,
        retry: RetryPolicy | None = None,
        timing: Timing | None = None,
        return_delay_s: float = DEFAULT_RETURN_DELAY_S,
        return_delays: Mapping[int, float] | None = None,
        status_return_level: int = 2,
        status_return_levels: Mapping[int, int] | None = None,
        echo: bool | None = None,
        raise_on_error: bool = False,
        control_table: ControlTable = AX12A,
        manage_transport: bool = True,
        codec: Codec = PROTOCOL1,
        wait: str = "sleep",
    ) -> None:
        self._transport = transport
        self._wait = ReplyWait.for_transport(wait, transport)
        """The spinning reply wait; ``None``: sleep in the loop."""
        self.wait_mode = wait if self._wait is not None else "sleep"
        """The wait in use (``sleep`` where the transport cannot be polled)."""
        self._guard = TransportGuard(transport)
        self.retry = retry or RetryPolicy()
        self._timing = timing or Timing()
        self._timeouts: dict[tuple[int, int, float, float], float] = {}
        """Reply timeouts by (request bytes, reply parameters, return delay, adapter latency);
        forgotten when the timing changes."""
        self.echo = transport.echo if echo is None else echo
        self.raise_on_error = raise_on_error
        self.control_table = control_table
        self.manage_transport = manage_transport
        self.settings = ServoSettings(
            return_delay_s, status_return_level, return_delays, status_return_levels
        )
        self._last_error: dict[int, int] = {}
        self._queue: deque[Transaction] = deque()
        self.codec = codec
        self._parser = codec.parser()
        self._late = LateReplies()
        """Replies that may still come after their attempt failed (:mod:`hexa.bus.late`)."""
        self._attempt_start = 0.0
        self._queued_until = 0.0
        self._rec = StatsRecorder()
        self._wakeup: asyncio.Future[None] | None = None
        self._task: asyncio.Task[None] | None = None
        self._current: Transaction | None = None
        self._busy = False
        """A caller runs a transaction in its own task (the fast path of :meth:`transact`)."""
        self._closing = False
        self._transport_closed = False
        self._failure: BaseException | None = None
        self._log_debug = hexa_log.enabled("debug")
        self._quiet = False
        self._read_plans: dict[tuple[int, int, int], tuple[bytes, float]] = {}
        """The fast path's READ requests and their reply timeouts by (servo id, address,
        count), made once; forgotten when a setting they depend on changes."""

    # -- configuration --------------------------------------------------------------------

    @property
    def port(self) -> str:
        return self._transport.port

    @property
    def baudrate(self) -> int:
        return self._transport.baudrate

    @property
    def transport(self) -> TransportGuard:
        """The guarded transport (its wire operations work only inside the actor)."""
        return self._guard

    @property
    def timing(self) -> Timing:
        """How wire time becomes a reply timeout."""
        return self._timing

    @timing.setter
    def timing(self, value: Timing) -> None:
        self._timing = value
        self._timeouts.clear()
        self._read_plans.clear()

    def return_delay(self, servo_id: int) -> float:
        """Seconds ``servo_id`` waits before answering (its Return Delay Time)."""
        return self.settings.return_delay(servo_id)

    def set_return_delay(self, servo_id: int, seconds: float) -> None:
        """Set one servo's return delay; ``BROADCAST_ID`` sets it for all (clears overrides)."""
        self.settings.set_return_delay(servo_id, seconds)
        self._read_plans.clear()

    def status_return_level(self, servo_id: int) -> int:
        """The Status Return Level the bus assumes for ``servo_id`` (0, 1 or 2)."""
        return self.settings.status_return_level(servo_id)

    def set_status_return_level(self, servo_id: int, level: int) -> None:
        """Set one servo's Status Return Level; ``BROADCAST_ID`` sets it for all."""
        self.settings.set_status_return_level(servo_id, level)
        self._read_plans.clear()

    def _forget(self, servo_id: int) -> None:
        self.settings.forget(servo_id)
        self._read_plans.clear()

    def _rename(self, old_id: int, new_id: int) -> None:
        self.settings.rename(old_id, new_id)
        self._read_plans.clear()

    def last_error(self, servo_id: int) -> int:
        """The error byte of the last status packet from ``servo_id`` (0 if none yet)."""
        return self._last_error.get(servo_id, 0)

    def timeout_for(self, request_len: int, reply_id: int, reply_params: int) -> float:
        """The reply timeout of a request of ``request_len`` bytes answered by ``reply_id``.

        A transport's ``latency_s`` (USB adapter latency timer) is added twice, as the
        request and the reply may each wait for it.
        """
        latency = float(getattr(self._transport, "latency_s", 0.0))
        delay = self.settings.return_delay(reply_id)
        key = (request_len, reply_params, delay, latency)
        timeout = self._timeouts.get(key)
        if timeout is None:
            timeout = self._timeouts[key] = 2 * latency + self._timing.reply_timeout(
                request_len, self.codec.status_length(reply_params), self._transport.baudrate,
                delay,
            )
        return timeout

    def timeout_for_replies(self, request_len: int, expect: tuple[tuple[int, int], ...]) -> float:
        """The timeout of a request answered by the status packets ``expect`` (``(id, number
        of parameters)`` each) in turn: every servo's return delay and packet on the wire."""
        latency = float(getattr(self._transport, "latency_s", 0.0))
        codec, settings = self.codec, self.settings
        reply_len = sum(codec.status_length(n) for _, n in expect)
        delays = sum(settings.return_delay(i) for i, _ in expect)
        return 2 * latency + self._timing.reply_timeout(
            request_len, reply_len, self._transport.baudrate, delays
        )

    def _reply_window_end(self, start: float, request_len: int, reply_id: int,
                          reply_params: int) -> float:
        """When a spinning wait stops spinning for the reply to a request started at
        ``start`` (only with a spinning wait)."""
        assert self._wait is not None
        return start + self._wait.window(
            request_len, self.codec.status_length(reply_params), self._transport.baudrate,
            self.settings.return_delay(reply_id),
            float(getattr(self._transport, "latency_s", 0.0)),
        )

    @property
    def stats(self) -> BusStats:
        """A snapshot of the counters and the latency histogram."""
        return self._rec.snapshot()

    def reset_stats(self) -> None:
        self._rec = StatsRecorder()

    @property
    def closed(self) -> bool:
        return self._closing or self._failure is not None

    # -- lifecycle ------------------------------------------------------------------------

    async def start(self) -> None:
        """Open the transport (if managed) and start the actor task."""
        if self._task is not None or self._closing:
            raise RuntimeError(f"{self.port}: a Bus can be started once")
        if self._transport in _OWNED:
            raise RuntimeError(f"{self.port}: the transport already belongs to another Bus")
        if self.manage_transport:
            await self._transport.open()
        _OWNED.add(self._transport)
        loop = asyncio.get_running_loop()
        self._task = loop.create_task(self._run(), name=f"hexa-bus {self.port}")
        self._guard.owner = self._task
        self._task.add_done_callback(self._actor_done)

    async def aclose(self) -> None:
        """Stop taking transactions, let the one on the wire finish, fail the queued ones
        with :class:`BusClosed`, then close the transport (if managed). Idempotent."""
        self._closing = True
        self._fail_queued(BusClosed("bus closed", port=self.port))
        self._wake()
        task = self._task
        try:
            if task is not None and not task.done():
                try:
                    await asyncio.wait({task})
                except asyncio.CancelledError:
                    task.cancel()
                    raise
        finally:
            _OWNED.discard(self._transport)
            if self.manage_transport and task is not None and not self._transport_closed:
                self._transport_closed = True
                delay = self._queued_until - asyncio.get_running_loop().time()
                if delay > 0:  # a reply-less request still queued: let it reach the wire
                    await asyncio.sleep(delay)
                await self._transport.close()

    async def __aenter__(self) -> Bus:
        await self.start()
        return self

    async def __aexit__(self, exc_type: object, exc: BaseException | None, tb: object) -> None:
        if exc is None:
            await self.aclose()
            return
        try:
            await self.aclose()
        except Exception:  # the caller's exception wins
            log.warning("bus_close_failed", port=self.port, exc_info=True)

    # -- submitting -----------------------------------------------------------------------

    async def transact(
        self,
        packet: bytes,
        reply_id: int | None,
        reply_params: int,
        *,
        retry: RetryPolicy | None = None,
        timeout: float | None = None,
        optional: bool = False,
    ) -> StatusPacket | None:
        """Send ``packet``; with ``reply_id`` wait for that servo's status packet carrying
        ``reply_params`` parameters, else only for the request's wire time.

        ``timeout`` overrides the computed reply timeout, ``retry`` the bus's policy; with
        ``optional`` a missing reply returns ``None`` instead of raising. Raises
        :class:`BusTimeout`, :class:`CorruptReply`, :class:`BusClosed` or the transport's
        :class:`TransportError`.

        On an idle bus (nothing queued, nothing on the wire) the caller's own task runs the
        transaction, holding the bus meanwhile: no queue, future or actor wake-up. Otherwise
        it queues and the actor runs it in turn.
        """
        task = self._task
        if task is None or self._closing or self._failure is not None:
            raise self._refusal()
        if not self._busy and self._current is None and not self._queue:
            # The fast path: run it in this task while the bus is marked busy (others queue
            # behind it) and the guard names this task as the owner. Cancelled once its
            # request reached the wire, the caller hands the rest to the actor, which
            # finishes it (that attempt, then any retries) as it finishes a queued one
            # whose caller went away.
            txn = Transaction(None, packet, reply_id, reply_params, retry, timeout, optional)
            guard = self._guard
            self._busy = True
            loop = task.get_loop()
            guard.owner = asyncio.current_task(loop)
            try:
                if reply_id is None:
                    rest = self._start_unanswered(txn, loop)
                    if rest is not None:
                        await rest
                    return None
                return await self._execute(txn, loop)
            except asyncio.CancelledError:
                if txn.attempts:  # it reached the wire: the actor finishes it
                    self._queue.appendleft(txn)
                raise
            except TransportError as exc:
                self._fail(exc)
                raise
            finally:
                self._busy = False
                guard.owner = task
                if self._queue or self._closing or self._failure is not None:
                    self._wake()
        future: asyncio.Future[StatusPacket | None] = task.get_loop().create_future()
        self._queue.append(
            Transaction(future, packet, reply_id, reply_params, retry, timeout, optional)
        )
        if not self._busy:
            self._wake()
        return await future

    async def transact_replies(
        self,
        packet: bytes,
        expect: tuple[tuple[int, int], ...],
        *,
        retry: RetryPolicy | None = None,
        timeout: float | None = None,
    ) -> list[StatusPacket]:
        """Send ``packet`` (a SYNC READ, a BULK READ) and wait for the status packets of
        ``expect`` — ``(servo id, number of parameters)`` each, in the order the servos answer.
        Raises as :meth:`transact` does, naming the first servo when none of them answered."""
        if not expect:
            raise ValueError("a request answered by several servos needs at least one reply")
        task = self._task
        if task is None or self._closing or self._failure is not None:
            raise self._refusal()
        first_id, first_params = expect[0]
        future: asyncio.Future[StatusPacket | None] = task.get_loop().create_future()
        txn = Transaction(future, packet, first_id, first_params, retry, timeout, False)
        txn.expect = expect
        self._queue.append(txn)
        if not self._busy:
            self._wake()
        await future
        return list(txn.got)

    def _refusal(self) -> BusClosed:
        if self._failure is not None:
            exc = BusClosed(f"bus stopped: {self._failure}", port=self.port)
            exc.__cause__ = self._failure
            return exc
        if self._task is None and not self._closing:
            return BusClosed("bus not started (use `async with Bus(...)`)", port=self.port)
        return BusClosed("bus closed", port=self.port)

    def _wake(self) -> None:
        if self._wakeup is not None and not self._wakeup.done():
            self._wakeup.set_result(None)

    def _fail(self, exc: TransportError) -> None:
        self._failure = exc
        log.error("transport_failed", port=self.port, error=str(exc))
        self._fail_queued(exc)

    def _fail_queued(self, exc: BaseException) -> None:
        while self._queue:
            future = self._queue.popleft().future
            if future is not None and not future.done():
                future.set_exception(exc)

    def _actor_done(self, task: asyncio.Task[None]) -> None:
        crash = None if task.cancelled() else task.exception()
        if crash is not None and self._failure is None:
            log.error("bus_actor_crashed", port=self.port, exc_info=crash)
            self._failure = crash
        exc = self._refusal()
        current = self._current.future if self._current is not None else None
        if current is not None and not current.done():
            current.set_exception(exc)
        self._fail_queued(exc)

    # -- the actor ------------------------------------------------------------------------

    async def _run(self) -> None:
        queue = self._queue
        loop = asyncio.get_running_loop()
        while True:
            if self._failure is not None:
                return
            if not queue or self._busy:
                if self._closing and not self._busy:
                    return
                self._wakeup = loop.create_future()
                await self._wakeup
                self._wakeup = None
                continue
            txn = queue.popleft()
            future = txn.future
            if future is not None and future.done():  # cancelled before it reached the wire
                continue
            self._current = txn
            try:
                result = await self._execute(txn, loop)
            except TransportError as exc:
                if future is not None and not future.done():
                    future.set_exception(exc)
                self._current = None
                self._fail(exc)
                return
            except Exception as exc:
                if future is not None and not future.done():
                    future.set_exception(exc)
            else:
                if future is not None and not future.done():
                    future.set_result(result)
            self._current = None
