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
import heapq
import selectors
from collections import deque
from collections.abc import Callable, Coroutine
from typing import Any, TypeVar

T = TypeVar("T")

Advance = Callable[[float], None]
"""Called with the new virtual time before the clock moves to it."""
SELF_PIPE_POLL_EVERY = 64
"""Iterations between polls of the loop's wake-up pipe when it is the only descriptor."""


class _VirtualSelector(selectors.DefaultSelector):
    def __init__(self) -> None:
        super().__init__()
        self.loop: VirtualTimeLoop | None = None
        self._skipped = 0

    def only_self_pipe(self) -> bool:
        """True when no descriptor but the loop's wake-up pipe is registered."""
        return len(self.get_map()) <= 1

    def select(self, timeout: float | None = None) -> list[tuple[selectors.SelectorKey, int]]:
        if timeout is not None and self.only_self_pipe():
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


class VirtualTimeLoop(asyncio.SelectorEventLoop):
    """A selector event loop that keeps virtual time (see the module docstring)."""

    virtual_time = True
    # asyncio internals this loop reads (BaseEventLoop's own attributes, typed for mypy)
    _ready: deque[asyncio.Handle]
    _scheduled: list[asyncio.TimerHandle]
    _stopping: bool
    _timer_cancelled_count: int
    _selector: selectors.BaseSelector

    def __init__(self, advance: Advance | None = None, start: float = 0.0) -> None:
        selector = _VirtualSelector()
        super().__init__(selector)
        selector.loop = self
        self._now = float(start)
        self._advance = advance
        # Timers due within this of now fire together; keep it far below any wire time.
        self._clock_resolution = 1e-9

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
        if self._ready or self._stopping or not self._selector_only_self_pipe():
            return False
        scheduled = self._scheduled
        while scheduled and scheduled[0].cancelled():  # as _run_once drops them
            self._timer_cancelled_count -= 1
            heapq.heappop(scheduled)._scheduled = False  # type: ignore[attr-defined]
        if scheduled and scheduled[0].when() < t + self._clock_resolution:
            return False
        self.advance_to(t)
        return True

    def _selector_only_self_pipe(self) -> bool:
        selector = self._selector
        return isinstance(selector, _VirtualSelector) and selector.only_self_pipe()


def run_virtual(
    main: Coroutine[Any, Any, T], advance: Advance | None = None, start: float = 0.0
) -> T:
    """Run ``main`` to completion on a fresh :class:`VirtualTimeLoop`."""
    with asyncio.Runner(loop_factory=lambda: VirtualTimeLoop(advance, start)) as runner:
        return runner.run(main)
