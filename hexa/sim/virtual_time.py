"""An asyncio event loop whose clock is simulated time.

The loop's ``time()`` returns virtual seconds. When no callback is ready and the loop would block
in ``select`` until its next timer, it instead advances virtual time straight to that timer,
calling the ``advance`` callback first so the physics steps in lockstep. Sleeps, timeouts and
``call_later`` therefore cost no wall time, a bus transaction takes exactly its wire time, and a
run is deterministic: nothing depends on how fast the host is.

Real file descriptors still work (they are polled without blocking first), so the loop can talk
to threads and pipes; but a loop with nothing scheduled and nothing ready blocks for real. When
the loop's own wake-up pipe is the only descriptor, it is polled only every
:data:`SELF_PIPE_POLL_EVERY` iterations (thread wake-ups add their callbacks to the ready queue
directly; the pipe only matters to a blocked loop and to signal handlers).

:meth:`VirtualTimeLoop.jump_to` lets a simulated device (the loopback transport) move the clock
to the instant its reply arrives without a timer and two loop iterations, when nothing else is
due before that instant — exactly what the loop itself would have done, only cheaper.
"""

from __future__ import annotations

import asyncio
import contextvars
import functools
import heapq
import operator
import selectors
import sys
from asyncio import base_events, format_helpers
from collections import deque
from collections.abc import Callable, Coroutine
from typing import Any, TypeVar, TypeVarTuple

T = TypeVar("T")
_Ts = TypeVarTuple("_Ts")

Advance = Callable[[float], None]
"""Called with the new virtual time before the clock moves to it."""
SELF_PIPE_POLL_EVERY = 64
"""Iterations between polls of the loop's wake-up pipe when it is the only descriptor."""
# asyncio's own thresholds, as BaseEventLoop._run_once uses them
_MIN_SCHEDULED: int = getattr(base_events, "_MIN_SCHEDULED_TIMER_HANDLES", 100)
_MIN_CANCELLED: float = getattr(base_events, "_MIN_CANCELLED_TIMER_HANDLES_FRACTION", 0.5)
_MAX_SELECT_TIMEOUT: float = getattr(base_events, "MAXIMUM_SELECT_TIMEOUT", 24 * 3600)
OWN_ITERATION = sys.version_info[:2] == (3, 11)
"""Run the loop's own ``call_soon`` and iteration (written against CPython 3.11's asyncio
internals); on any other Python the loop uses asyncio's, with the same results, only slower."""


class _VirtualSelector(selectors.DefaultSelector):
    def __init__(self) -> None:
        super().__init__()
        self.loop: VirtualTimeLoop | None = None
        self._skipped = 0
        self._fds: dict[int, selectors.SelectorKey] = self._fd_to_key  # type: ignore[attr-defined]
        """The registered descriptors (the selector's own map, read without its view)."""

    def only_self_pipe(self) -> bool:
        """True when no descriptor but the loop's wake-up pipe is registered."""
        return len(self._fds) <= 1

    def select(self, timeout: float | None = None) -> list[tuple[selectors.SelectorKey, int]]:
        if timeout is not None and len(self._fds) <= 1:
            self._skipped += 1
            if self._skipped < SELF_PIPE_POLL_EVERY:
                if timeout > 0:
                    assert self.loop is not None
                    self.loop.advance_to(self.loop.time() + timeout)
                return []
            self._skipped = 0
        events = super().select(0)
        if events or timeout is None or timeout <= 0:
            if not events and timeout is None:
                return super().select(None)  # nothing scheduled: only real I/O can wake us
            return events
        assert self.loop is not None
        self.loop.advance_to(self.loop.time() + timeout)
        return []


class _Handle(asyncio.Handle):
    """A ready callback as ``call_soon`` makes it on a loop not in debug mode: an
    ``asyncio.Handle`` whose fields ``call_soon`` sets itself (no ``__init__`` call, no debug
    lookup)."""

    __slots__ = ()
    # Handle's own fields (declared for mypy; the slots are Handle's)
    _loop: asyncio.AbstractEventLoop
    _callback: Callable[..., object]
    _args: tuple[Any, ...]
    _repr: str | None
    _source_traceback: object
    _context: contextvars.Context


_new_handle = object.__new__
_debug_of = operator.attrgetter("_debug")


def _report(handle: _Handle, exc: BaseException) -> None:
    """What ``Handle._run`` does when its callback raised: tell the loop's exception handler."""
    source = format_helpers._format_callback_source(
        handle._callback, handle._args
    )
    context: dict[str, Any] = {
        "message": f"Exception in callback {source}", "exception": exc, "handle": handle,
    }
    if handle._source_traceback:
        context["source_traceback"] = handle._source_traceback
    handle._loop.call_exception_handler(context)


class VirtualTimeLoop(asyncio.SelectorEventLoop):
    """A selector event loop that keeps virtual time (see the module docstring).

    Outside debug mode, on CPython 3.11 (:data:`OWN_ITERATION`), it runs its own ``call_soon``
    and loop iteration (``_run_once``): the
    same steps in the same order as asyncio's, with the virtual selector's common case (only
    the wake-up pipe, not due for a poll) taken inline — fewer Python calls per iteration.
    """

    virtual_time = True
    # asyncio internals this loop reads (BaseEventLoop's own attributes, typed for mypy)
    _ready: deque[asyncio.Handle]
    _scheduled: list[asyncio.TimerHandle]
    _stopping: bool
    _closed: bool
    _debug: bool
    _timer_cancelled_count: int
    _selector: selectors.BaseSelector

    def __init__(self, advance: Advance | None = None, start: float = 0.0) -> None:
        selector = _VirtualSelector()
        super().__init__(selector)
        selector.loop = self
        self._vselector = selector
        self._now = float(start)
        self._advance = advance
        # Timers due within this of now fire together; keep it far below any wire time.
        self._clock_resolution = 1e-9
        # BaseEventLoop.create_future and get_debug (which every new Future asks) without
        # their Python frames: a control loop makes a waiter future a tick per coroutine
        if OWN_ITERATION:
            self.create_future = functools.partial(asyncio.Future, loop=self)  # type: ignore[method-assign]
            self.get_debug = functools.partial(_debug_of, self)  # type: ignore[method-assign]

    def time(self) -> float:
        return self._now

    def set_advance(self, advance: Advance | None) -> None:
        """Install the callback that steps the world when time moves on."""
        self._advance = advance

    def advance_to(self, t: float) -> None:
        """Move virtual time forward to ``t`` (never backward), stepping the world."""
        if t <= self._now:
            return
        if self._advance is not None:
            self._advance(t)
        self._now = t

    def jump_to(self, t: float) -> bool:
        """Move the clock to ``t`` at once, from inside a callback, if the loop would get
        there next anyway: no callback ready, no timer due before ``t`` (or at it), no
        descriptor but the wake-up pipe, not stopping. Returns whether it moved."""
        if self._ready or self._stopping or len(self._vselector._fds) > 1:
            return False
        scheduled = self._scheduled
        while scheduled and scheduled[0]._cancelled:  # as _run_once drops them
            self._timer_cancelled_count -= 1
            heapq.heappop(scheduled)._scheduled = False  # type: ignore[attr-defined]
        if scheduled and scheduled[0]._when < t + self._clock_resolution:  # type: ignore[attr-defined]
            return False
        if t > self._now:  # advance_to(t)
            if self._advance is not None:
                self._advance(t)
            self._now = t
        return True

    def _selector_only_self_pipe(self) -> bool:
        return self._vselector.only_self_pipe()

    def call_soon(
        self, callback: Callable[[*_Ts], object], *args: *_Ts,
        context: contextvars.Context | None = None,
    ) -> asyncio.Handle:
        if self._closed or self._debug or not OWN_ITERATION:  # asyncio's checks, debug
            return super().call_soon(callback, *args, context=context)
        handle = _new_handle(_Handle)  # Handle.__init__'s fields, set here
        handle._context = contextvars.copy_context() if context is None else context
        handle._loop = self
        handle._callback = callback
        handle._args = args
        handle._cancelled = False
        handle._repr = None
        handle._source_traceback = None
        self._ready.append(handle)
        return handle

    def _run_once(self) -> None:
        """One loop iteration: asyncio's ``BaseEventLoop._run_once`` step for step (drop
        cancelled timers, select, due timers to the ready queue, run what was ready)."""
        if self._debug or not OWN_ITERATION:
            super()._run_once()  # type: ignore[misc]
            return
        scheduled = self._scheduled
        count = len(scheduled)
        if count > _MIN_SCHEDULED and self._timer_cancelled_count / count > _MIN_CANCELLED:
            kept = []
            for timer in scheduled:
                if timer._cancelled:
                    timer._scheduled = False  # type: ignore[attr-defined]
                else:
                    kept.append(timer)
            heapq.heapify(kept)
            self._scheduled = scheduled = kept
            self._timer_cancelled_count = 0
        else:
            while scheduled and scheduled[0]._cancelled:
                self._timer_cancelled_count -= 1
                heapq.heappop(scheduled)._scheduled = False  # type: ignore[attr-defined]
        ready = self._ready
        timeout: float | None = None
        if ready or self._stopping:
            timeout = 0
        elif scheduled:
            when = scheduled[0]._when  # type: ignore[attr-defined]
            timeout = min(max(0, when - self._now), _MAX_SELECT_TIMEOUT)
        selector = self._vselector
        if (timeout is not None and len(selector._fds) <= 1
                and selector._skipped + 1 < SELF_PIPE_POLL_EVERY):
            selector._skipped += 1  # what selector.select(timeout) does in this case
            if timeout > 0:
                self.advance_to(self._now + timeout)
        else:
            self._process_events(selector.select(timeout))  # type: ignore[attr-defined]
        end_time = self._now + self._clock_resolution
        while scheduled:
            timer = scheduled[0]
            if timer._when >= end_time:  # type: ignore[attr-defined]
                break
            timer = heapq.heappop(scheduled)
            timer._scheduled = False  # type: ignore[attr-defined]
            ready.append(timer)
        popleft = ready.popleft
        for _ in range(len(ready)):
            handle = popleft()
            if handle._cancelled:
                continue
            if type(handle) is not _Handle:
                handle._run()
                continue
            try:  # Handle._run, inline
                handle._context.run(handle._callback, *handle._args)
            except (SystemExit, KeyboardInterrupt):
                raise
            except BaseException as exc:
                _report(handle, exc)
        handle = None  # type: ignore[assignment]  # breaks a cycle after an exception


def run_virtual(
    main: Coroutine[Any, Any, T], advance: Advance | None = None, start: float = 0.0
) -> T:
    """Run ``main`` to completion on a fresh :class:`VirtualTimeLoop`."""
    with asyncio.Runner(loop_factory=lambda: VirtualTimeLoop(advance, start)) as runner:
        return runner.run(main)
