"""The one control loop: every t_con, write the changed set points, read the read set, publish.

Each tick (on the clock's :class:`~hexa.clock.Ticker`):

1. **write** — one SYNC WRITE of GOAL_POSITION carrying the servos whose set point changed since
   it was last written (nothing at all when none changed);
2. **read** — sequential READs of PRESENT_POSITION of the servos in this tick's read set (the
   line is half duplex), in ascending id order;
3. **publish** — a :class:`Tick` with what was written and read, and when (the SYNC WRITE's
   end, each reply's arrival: the transactions' real timing, whatever else shared the tick),
   handed to every coroutine awaiting :meth:`ControlLoop.next_tick` and to every tick listener
   (telemetry).

A coroutine that wants a joint read asks for it when it waits: ``await loop.next_tick(read=ids)``
adds ``ids`` to the read set of the next tick to *start*, and returns that tick. Set points
commanded before that call are written by that same tick. So one swing-down step of the paper
(set the next set point, read the femur back) is::

    joints.command(owner, {femur: theta_k})
    tick = await loop.next_tick(read=[femur])
    tick.positions[femur]  # present position right after the write

Reads asked for as *spare* (``next_tick(spare=ids)``: the safety watchdog's liveness READs) are
made only where the tick has room for them: before each, the loop predicts from its measured
READ durations and the host's work between ticks — each as a running mean plus four mean
deviations (:class:`~hexa.clock.DurationEstimate`), so a slow reply or a busy host
seldom exceeds it — whether it and the tick's remaining reads still end before the next
deadline, and skips it otherwise. A tick on a slow port then keeps its period
and the watchdog's rotation waits; where every tick has room (the twin) all are read.

A read that fails after the bus's retries is left out of ``Tick.positions``, counted, and
reported as a :class:`~hexa.events.Fault`; ``max_missed_reads`` consecutive failures of one servo
end the loop with :class:`~hexa.errors.SafeStop`, which every waiter receives.
"""

from __future__ import annotations

import asyncio
import contextlib
import statistics
import types
from collections.abc import Awaitable, Callable, Generator, Iterable, Mapping, Sequence
from collections.abc import Set as AbstractSet
from dataclasses import dataclass, field
from typing import Any, Literal, TypeVar

from hexa import clock, log
from hexa.bus.client import BusOperations
from hexa.errors import BusTimeout, CorruptReply, ProtocolError, SafeStop
from hexa.events import EventBus, Fault, FaultKind
from hexa.protocol.control_table import Register
from hexa.runtime.joints import JointTable
from hexa.runtime.tick_slack import TickSlack

_log = log.get_logger(__name__)
TickListener = Callable[["Tick"], None]
T = TypeVar("T")
BusJob = Callable[[BusOperations], Awaitable[Any]]

@types.coroutine
def _yield() -> Generator[None, None, None]:
    """One yield to the event loop: ``asyncio.sleep(0)`` without its coroutine."""
    yield


MAX_BLOCK = 32
"""Most bytes read per servo with ``present_registers`` (position and the others)."""
MAX_PERIOD_SAMPLES = 100_000
"""Achieved periods kept for the median (a 4 ms loop fills this in 400 s, then decimates)."""


@dataclass(frozen=True, slots=True)
class Tick:
    """What one tick of the loop did."""

    index: int
    """Counts from 0."""
    time: float
    """Loop-clock time the tick started [s]."""
    written: Mapping[int, int]
    """Set points sent by this tick's SYNC WRITE (servo id → ticks); empty if none changed."""
    positions: Mapping[int, int]
    """Present positions read by this tick (servo id → ticks); a failed read is absent."""
    finished: float
    """Loop-clock time the tick's bus traffic ended [s]."""
    written_at: float | None = None
    """Loop-clock time the SYNC WRITE call returned [s] (``None``: nothing written). On the
    twin and on a line whose echo is awaited that is when its last byte reached the servos; a
    UART that queues writes returns at once, the bytes following within their wire time."""
    read_at: Mapping[int, float] = field(default_factory=dict)
    """Loop-clock time each READ's status packet had arrived (servo id → s), measured by the
    bus as it took the reply: the servo sampled its position one return delay and one reply
    wire time earlier (:func:`hexa.bus.timing.sampled_at`)."""
    present: Mapping[str, Mapping[int, int]] = field(default_factory=dict)
    """The loop's other present registers (``present_registers``: Present Current, Present
    Load …), read in the same transaction as each position: register name → servo id →
    value (signed where the register is). Empty when the loop reads positions alone."""


_set_index, _set_time, _set_written, _set_positions, _set_finished, _set_written_at, \
    _set_read_at, _set_present = (
        Tick.__dict__[name].__set__
        for name in ("index", "time", "written", "positions", "finished", "written_at", "read_at",
                     "present")
    )
_NOTHING_ELSE: Mapping[str, Mapping[int, int]] = types.MappingProxyType({})


def _new_tick(
    index: int, time: float, written: Mapping[int, int], positions: Mapping[int, int],
    finished: float, written_at: float | None, read_at: Mapping[int, float],
    present: Mapping[str, Mapping[int, int]] = _NOTHING_ELSE,
) -> Tick:
    """``Tick(index, time, written, positions, finished, written_at, read_at)``: its slots
    filled directly, without the frozen dataclass's ``__init__`` (one a tick)."""
    tick: Tick = object.__new__(Tick)
    _set_index(tick, index)
    _set_time(tick, time)
    _set_written(tick, written)
    _set_positions(tick, positions)
    _set_finished(tick, finished)
    _set_written_at(tick, written_at)
    _set_read_at(tick, read_at)
    _set_present(tick, present)
    return tick


class ControlLoop:
    """Runs the write → read → publish cycle every ``period_s`` over ``bus``.

    Use as ``async with ControlLoop(bus, joints, 0.004) as loop:`` (or :meth:`start` /
    :meth:`stop`). ``events`` receives read faults. Nothing but this loop touches the bus while
    it runs (lifecycle code before and after may use the bus directly).
    """

    def __init__(
        self,
        bus: BusOperations,
        joints: JointTable,
        period_s: float,
        *,
        events: EventBus | None = None,
        max_missed_reads: int = 5,
        position_register: str = "PRESENT_POSITION",
        goal_register: str = "GOAL_POSITION",
        group_read: Literal["fast", "sync", "single"] = "single",
        present_registers: Sequence[str] = (),
        slack: TickSlack | None = None,
    ) -> None:
        if period_s <= 0:
            raise ValueError(f"control period must be positive, got {period_s}")
        self.bus = bus
        self.joints = joints
        self.period_s = period_s
        self.events = events
        self.max_missed_reads = max_missed_reads
        self.group_read = group_read
        """How a tick reads several servos: one FAST SYNC READ, one SYNC READ (Protocol 2.0),
        or one READ each; a group read that fails falls back to single READs that tick."""
        self.present_registers = tuple(present_registers)
        """Registers read with every position, in one block per servo (:attr:`Tick.present`):
        what a contact detector that judges load or current needs."""
        self._block: tuple[int, int, tuple[tuple[str, Register], ...]] | None = None
        """(address, count, registers) of the block read when ``present_registers`` is set."""
        self._position_register = position_register
        self._goal_register = goal_register
        self._goal: Register | None = None
        self._position: Register | None = None
        self._ticker = clock.Ticker(period_s)
        self.slack = slack
        """How a tick's spare time is used on a wall clock (:mod:`hexa.runtime.tick_slack`:
        a spun tail of the wait, collections out of the tick); ``None``: a plain sleep."""
        self._jump: Callable[[float], bool] | None = None
        """The virtual-time loop's ``jump_to`` (``None`` on a wall-clock loop)."""
        self._task: asyncio.Task[None] | None = None
        self._waiters: list[asyncio.Future[Tick]] = []
        self._reads: set[int] = set()
        self._spare: set[int] = set()
        self._read_s = clock.DurationEstimate()
        """How long one READ takes on this bus."""
        self._first_read_s = clock.DurationEstimate()
        """The same for the first READ after a SYNC WRITE (a UART still sending the write
        delays it)."""
        self._host_s = clock.DurationEstimate()
        """How long the host works between a tick's end and the next one."""
        self._finished: float | None = None
        self.spare_skipped = 0
        """Spare reads left out because the tick had no room for them."""
        self._jobs: list[tuple[BusJob, asyncio.Future[Any]]] = []
        self._listeners: list[TickListener] = []
        self._missed: dict[int, int] = {}
        self._periods: list[float] = []
        self._last_start: float | None = None
        self._failure: BaseException | None = None
        self._log_overruns = False
        """Log each overrun at debug (decided once, at start: nothing per tick otherwise)."""
        self._standing_reads: dict[object, int] = {}
        self.ticks = 0
        self.missed_reads = 0
        self.writes = 0
        self.reads = 0

    # -- lifecycle ----------------------------------------------------------------------------

    @property
    def running(self) -> bool:
        return self._task is not None and not self._task.done()

    def start(self) -> None:
        """Start the loop task on the running event loop."""
        if self._task is not None:
            raise RuntimeError("a ControlLoop can be started once")
        if not isinstance(self.bus, BusOperations):
            raise TypeError(
                f"the control loop needs a hexa bus (hexa.bus.client.BusOperations, with "
                f"last_error for the safety watchdog), not {type(self.bus).__name__}"
            )
        loop = asyncio.get_running_loop()
        self._jump = getattr(loop, "jump_to", None)
        self._create_future = loop.create_future
        self._time = loop.time
        self._log_overruns = log.enabled("debug")
        if self._jump is not None:  # virtual time: no wall clock to spin on or to save
            self.slack = None
        if self.slack is not None:
            self.slack.start()
        self._task = loop.create_task(self._run(), name="hexa-control-loop")

    async def stop(self) -> None:
        """Stop after the tick in progress (if any); waiters get ``CancelledError``. Idempotent.

        Re-raises the loop's failure (e.g. :class:`SafeStop`) if it died of one.
        """
        task = self._task
        if task is not None and not task.done():
            task.cancel()
            await asyncio.wait({task})
        self._cancel_waiters()
        if self._failure is not None:
            raise self._failure

    async def __aenter__(self) -> ControlLoop:
        self.start()
        return self

    async def __aexit__(self, exc_type: object, exc: BaseException | None, tb: object) -> None:
        if exc is None:
            await self.stop()
            return
        with contextlib.suppress(Exception):  # the caller's exception wins
            await self.stop()

    def failure(self) -> BaseException | None:
        """Why the loop ended on its own (``None`` while it runs or after a clean stop)."""
        return self._failure

    async def wait_failed(self) -> BaseException:
        """Wait until the loop dies of an error and return it (for a supervisor task)."""
        if self._task is None:
            raise RuntimeError("control loop not started")
        await asyncio.wait({self._task})
        if self._failure is None:
            raise asyncio.CancelledError
        return self._failure

    # -- the coroutines' side -----------------------------------------------------------------

    async def next_tick(self, read: Iterable[int] = (), spare: Iterable[int] = ()) -> Tick:
        """Wait for the next tick to start and finish; ``read`` joins its read set, ``spare``
        its spare reads (read only where the tick has room: see the module).

        Cancelling one waiter never disturbs the others. Raises the loop's failure (e.g.
        :class:`SafeStop`) if it died, ``RuntimeError`` if it is not running.
        """
        waiter = self.tick_future(read)
        if spare:
            self._spare.update(spare)
        try:
            return await waiter
        except BaseException:  # cancelled: leave the others' list as it was, less this one
            if waiter in self._waiters:
                self._waiters.remove(waiter)
            raise

    def tick_future(self, read: Iterable[int] = ()) -> asyncio.Future[Tick]:
        """The future :meth:`next_tick` awaits, to await directly (``await loop.tick_future()``:
        no coroutine around it). ``read`` joins the next tick's read set; raises at once what
        :meth:`next_tick` raises. Cancelled, it disturbs no other waiter: the loop skips it
        (it stays listed until that tick)."""
        if self._failure is not None:
            raise self._failure
        task = self._task
        if task is None or task.done():
            raise RuntimeError("control loop not running")
        if read:
            self._reads.update(read)
        waiter: asyncio.Future[Tick] = self._create_future()
        self._waiters.append(waiter)
        return waiter

    def missed_in_a_row(self, servo_id: int) -> int:
        """How many of ``servo_id``'s latest READs failed in a row (0 after one that answered,
        and for a servo not read yet)."""
        return self._missed.get(servo_id, 0)

    def servo_error(self, servo_id: int) -> int:
        """The error byte of ``servo_id``'s latest status packet (0 before any), e.g. the
        Overload bit of a joint this loop just read."""
        return self.bus.last_error(servo_id)

    async def on_bus(self, job: Callable[[BusOperations], Awaitable[T]]) -> T:
        """Run ``job(bus)`` inside the next tick, after its reads, and return its result.

        For bus traffic other than set points and position reads (torque on/off, settings),
        so that nothing but the loop uses the bus while it runs. Without a running loop the
        job runs at once.
        """
        if self._failure is not None:
            raise self._failure
        if not self.running:
            return await job(self.bus)
        future: asyncio.Future[T] = asyncio.get_running_loop().create_future()
        self._jobs.append((job, future))
        return await future

    async def ticks_for(self, duration_s: float) -> int:
        """Wait ``duration_s`` worth of ticks (at least one); returns how many."""
        n = max(1, round(duration_s / self.period_s))
        for _ in range(n):
            await self.next_tick()
        return n

    def reserve_reads(self, owner: object, reads: int) -> Callable[[], None]:
        """Note that ``owner`` adds ``reads`` READs to every tick (the safety watchdog's
        liveness batch), so a feasibility check counts them (:attr:`standing_reads`);
        returns a function that withdraws the note."""
        self._standing_reads[owner] = reads

        def withdraw() -> None:
            self._standing_reads.pop(owner, None)

        return withdraw

    @property
    def standing_reads(self) -> int:
        """READs others add to every tick besides the ones a gait asks for."""
        return sum(self._standing_reads.values())

    def add_listener(self, listener: TickListener) -> Callable[[], None]:
        """Call ``listener(tick)`` after every tick; returns a function that removes it."""
        self._listeners.append(listener)
        return lambda: self._listeners.remove(listener) if listener in self._listeners else None

    # -- measurements -------------------------------------------------------------------------

    @property
    def overruns(self) -> int:
        """Ticks whose work did not fit in the period (the schedule restarted from then)."""
        return self._ticker.overruns

    @property
    def read_s(self) -> float | None:
        """Mean time of one READ on this bus as the loop measured it (after the first of a
        tick: that one also waits for the SYNC WRITE ahead of it) [s]; ``None`` before one."""
        return self._read_s.mean

    @property
    def host_s(self) -> float | None:
        """Mean time the host works between a tick's end and the next tick (the gait, the
        detector, every coroutine the tick woke) [s]; ``None`` before two ticks."""
        return self._host_s.mean

    def median_period_s(self) -> float | None:
        """Median achieved period between tick starts, ``None`` before two ticks."""
        return statistics.median(self._periods) if self._periods else None

    # -- the loop -----------------------------------------------------------------------------

    async def _run(self) -> None:
        loop = asyncio.get_running_loop()
        ticker, jump, joints, slack = self._ticker, self._jump, self.joints, self.slack
        try:
            while True:
                # What ``await self._ticker.tick()`` does, without its coroutines: the next
                # deadline (an overrun counted), then the sleep clock.sleep_until would take.
                # On a virtual-time loop with nothing else due the clock moves straight to the
                # instant that sleep would wake at, and there is no yield either: the loop
                # iteration its wake-up would take runs nothing but this task.
                t = loop.time()
                finished = self._finished
                if finished is not None:  # the woken coroutines' work since the last tick
                    self._host_s.add(t - finished)
                deadline = ticker.next_deadline(t)
                if deadline is not None:
                    delay = deadline - t
                    if slack is not None:
                        await slack.wait(loop.time, deadline)
                    elif delay > 0 and (jump is None or not jump(t + ((t + delay) - t))):
                        await asyncio.sleep(delay)
                elif self._log_overruns:
                    _log.debug("overrun", tick=self.ticks, overruns=ticker.overruns, t=round(t, 6))
                ticker.ticks += 1
                # the tick: write the changed set points, read the read set, publish
                start = loop.time()
                last = self._last_start
                if last is not None:
                    periods = self._periods
                    periods.append(start - last)
                    if len(periods) >= MAX_PERIOD_SAMPLES:
                        del periods[::2]
                self._last_start = start
                waiters, reads, spare = self._waiters, self._reads, self._spare
                self._waiters, self._reads = [], set()
                if spare:
                    self._spare = set()
                    spare -= reads
                try:
                    written = joints.changed()
                    written_at = None
                    if written:
                        # one SYNC WRITE (sync_write checks and encodes the goals in one
                        # pass; the register is looked up once per loop)
                        reg = self._goal
                        if reg is None:
                            reg = self._goal = self.bus.register(self._goal_register)
                        await self.bus.sync_write(reg, written)
                        written_at = loop.time()
                        joints.mark_written(written)
                        self.writes += 1
                    present = _NOTHING_ELSE
                    if reads or spare:
                        read_at: dict[int, float] = {}
                        if self.present_registers:
                            positions, present = await self._read_blocks(reads, read_at,
                                                                         spare)
                        else:
                            end_by = (t if deadline is None else deadline) + self.period_s
                            positions = await self._read_all(reads, read_at, spare, end_by,
                                                             written_at)
                    else:
                        positions, read_at = {}, {}
                    if self._jobs:
                        await self._run_jobs()
                    tick = _new_tick(self.ticks, start, written, positions, loop.time(),
                                     written_at, read_at, present)
                    self.ticks += 1
                except BaseException:
                    self._waiters = waiters + self._waiters  # failed or cancelled with the rest
                    raise
                for waiter in waiters:
                    if not waiter.done():
                        waiter.set_result(tick)
                if self._listeners:
                    for listener in tuple(self._listeners):
                        listener(tick)
                self._finished = tick.finished
                await _yield()  # let the woken coroutines command the next tick
        except Exception as exc:  # kept for stop() and the waiters, not left in the task
            self._failure = exc
            _log.warning("control_loop_failed", error=str(exc), t=round(loop.time(), 6))
            waiters, self._waiters = self._waiters, []
            waiters += [future for _, future in self._jobs]
            self._jobs = []
            for waiter in waiters:
                if not waiter.done():
                    waiter.set_exception(exc)
        finally:
            if slack is not None:
                slack.stop()  # the collector back on, however the loop ended

    async def _read_all(
        self, reads: set[int], read_at: dict[int, float], spare: AbstractSet[int] = frozenset(),
        end_by: float = float("inf"), written_at: float | None = None,
    ) -> dict[int, int]:
        """This tick's READs, in ascending id order (a failed one left out), each spare one only
        where it and the reads still to come fit before ``end_by`` (:meth:`_room_for`); each
        reply's arrival time goes into ``read_at``."""
        positions: dict[int, int] = {}
        reg = self._position
        if reg is None:
            reg = self._position = self.bus.register(self._position_register)
        if self.group_read != "single" and len(reads) + len(spare) > 1:
            grouped = await self._read_group(sorted(reads | spare), reg, read_at)
            if grouped is not None:
                return grouped
        bus_read, record, now, missed = self.bus.read, self.joints.record, self._time, self._missed
        order = sorted(reads | spare) if spare else sorted(reads)
        left = len(reads)
        first = written_at is not None
        before = now()
        for sid in order:
            if sid in spare:
                if not self._room_for(left, first, before, end_by):
                    self.spare_skipped += 1
                    continue
            else:
                left -= 1
            try:
                value = await bus_read(sid, reg)
            except (BusTimeout, CorruptReply) as exc:
                self._missed_read(sid, exc)
                before = now()
                first = False
                continue
            if missed:
                missed.pop(sid, None)
            self.reads += 1
            at = now()  # clock.now(), on the loop it runs on: the reply has just arrived
            if first:
                self._first_read_s.add(at - before)
                first = False
            else:
                self._read_s.add(at - before)
            before = at
            record(sid, value, at)
            positions[sid] = value
            read_at[sid] = at
        return positions

    def _present_block(self) -> tuple[int, int, tuple[tuple[str, Register], ...]]:
        """The one block of the control table holding the position and every present
        register (looked up once); ``ValueError`` naming them when they lie more than
        :data:`MAX_BLOCK` bytes apart."""
        if self._block is None:
            names = (self._position_register, *self.present_registers)
            regs = tuple((name, self.bus.register(name)) for name in names)
            start = min(r.address for _, r in regs)
            end = max(r.address + r.size for _, r in regs)
            if end - start > MAX_BLOCK:
                raise ValueError(f"{', '.join(names)} span {end - start} bytes: more than "
                                 f"{MAX_BLOCK} to read with each position")
            self._block = (start, end - start, regs)
        return self._block

    async def _read_blocks(
        self, reads: set[int], read_at: dict[int, float], spare: AbstractSet[int] = frozenset(),
    ) -> tuple[dict[int, int], dict[str, dict[int, int]]]:
        """:meth:`_read_all` of the block holding the position and ``present_registers``:
        one group read of the reads and the spare ones, or one READ per servo of the reads
        alone (spare READs left out); the positions, and the other registers' values by
        name."""
        start, count, regs = self._present_block()
        ids = sorted(reads | spare) if spare else sorted(reads)
        blocks: dict[int, bytes] = {}
        if self.group_read != "single" and len(ids) > 1:
            try:
                blocks = dict(await self.bus.sync_read_bytes(
                    start, count, ids, fast=self.group_read == "fast"))
            except (BusTimeout, CorruptReply, ProtocolError):
                blocks = {}
            at = self._time()
            for sid in blocks:
                read_at[sid] = at
        if not blocks:
            if spare:
                self.spare_skipped += len(spare - reads)
            for sid in sorted(reads):
                try:
                    blocks[sid] = await self.bus.read_bytes(sid, start, count)
                except (BusTimeout, CorruptReply) as exc:
                    self._missed_read(sid, exc)
                    continue
                read_at[sid] = self._time()
        positions: dict[int, int] = {}
        present: dict[str, dict[int, int]] = {name: {} for name, _ in regs[1:]}
        record, missed = self.joints.record, self._missed
        for sid, data in blocks.items():
            for index, (name, reg) in enumerate(regs):
                offset = reg.address - start
                value = reg.decode(int.from_bytes(data[offset:offset + reg.size], "little"))
                if index == 0:
                    positions[sid] = value
                    record(sid, value, read_at[sid])
                else:
                    present[name][sid] = value
            if missed:
                missed.pop(sid, None)
        self.reads += len(blocks)
        return positions, present

    def _room_for(self, must_left: int, first: bool, now: float, end_by: float) -> bool:
        """Whether a spare READ now and the ``must_left`` reads after it end, with the host's
        work between ticks, before ``end_by``; ``first``: it follows the tick's SYNC WRITE.
        Each duration counts at its :attr:`~hexa.clock.DurationEstimate.bound`, and the tick
        keeps the slack's reserve free (:attr:`TickSlack.reserve_s`). Before any READ was timed
        there is room."""
        read_s = self._read_s.bound
        first_s = self._first_read_s.bound if first else read_s
        if read_s is None or first_s is None:
            return True
        if self.slack is not None:  # room kept for a reply held up (TickSlack.reserve_s)
            end_by -= self.slack.reserve_s
        return now + first_s + must_left * read_s + (self._host_s.bound or 0.0) <= end_by

    async def _read_group(
        self, ids: list[int], reg: Register, read_at: dict[int, float]
    ) -> dict[int, int] | None:
        """This tick's reads as one SYNC READ or FAST SYNC READ; ``None`` when it failed (the
        caller then reads each servo, which finds and counts the one that is missing)."""
        try:
            data = await self.bus.sync_read_bytes(
                reg.address, reg.size, ids, fast=self.group_read == "fast")
        except (BusTimeout, CorruptReply, ProtocolError):
            return None
        at = self._time()
        record, missed = self.joints.record, self._missed
        positions: dict[int, int] = {}
        for sid in ids:
            value = int.from_bytes(data[sid], "little")
            if missed:
                missed.pop(sid, None)
            record(sid, value, at)
            positions[sid] = value
            read_at[sid] = at
        self.reads += len(ids)
        return positions

    async def _run_jobs(self) -> None:
        jobs, self._jobs = self._jobs, []
        for job, future in jobs:
            if future.done():  # its caller was cancelled
                continue
            try:
                result = await job(self.bus)
            except Exception as exc:  # the caller's error, not the loop's
                future.set_exception(exc)
            else:
                future.set_result(result)

    def _missed_read(self, sid: int, exc: BusTimeout | CorruptReply) -> None:
        """Count a failed READ of ``sid`` and report it; :class:`SafeStop` once it has failed
        ``max_missed_reads`` times in a row."""
        self.missed_reads += 1
        missed = self._missed.get(sid, 0) + 1
        self._missed[sid] = missed
        persistent = missed >= self.max_missed_reads
        self._fault(sid, exc, persistent)
        if persistent:
            leg = self.joints.row(sid).leg
            raise SafeStop(
                f"servo {sid} ({leg}.{self.joints.row(sid).joint}): {missed} reads "
                f"in a row failed: {exc}",
                servo_id=sid,
                leg=leg,
            ) from exc

    def _fault(self, sid: int, exc: Exception, persistent: bool) -> None:
        if self.events is None or self.events.closed:
            return
        row = self.joints.row(sid)
        kind: FaultKind = "timeout" if isinstance(exc, BusTimeout) else "corrupt"
        self.events.publish(
            Fault(
                time=clock.now(), kind=kind, servo_id=sid, leg=row.leg,
                message=str(exc), persistent=persistent,
            )
        )

    def _cancel_waiters(self) -> None:
        waiters, self._waiters = self._waiters, []
        waiters += [future for _, future in self._jobs]
        self._jobs = []
        for waiter in waiters:
            if not waiter.done():
                waiter.cancel()
