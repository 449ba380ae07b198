"""The event loop of a real serial bus: asyncio with timers that keep microseconds.

asyncio's default epoll selector rounds every timeout up to a whole millisecond, which
stretches the bus's sub-ms waits (a SYNC WRITE's wire time) to 1 ms and more;
:class:`RealtimeSelector` waits finite timeouts in ``select(2)``. On Linux the thread running
the loop also asks for a timer slack of 1 µs (``prctl(PR_SET_TIMERSLACK)``; the default 50 µs
lets every timed wake-up — the control tick's — come up to 50 µs late). :func:`hexa.run` and
``hexa run --port`` run on :func:`realtime_loop`, as do the benchmarks of a real port.
"""

from __future__ import annotations

import asyncio
import contextlib
import ctypes
import select
import selectors
import sys
from collections.abc import Awaitable
from typing import TypeVar

T = TypeVar("T")

PR_SET_TIMERSLACK = 29
TIMER_SLACK_NS = 1000
"""The timer slack the loop's thread asks for [ns]."""


def tighten_timer_slack(nanoseconds: int = TIMER_SLACK_NS) -> bool:
    """Ask Linux for ``nanoseconds`` of timer slack on the calling thread (how late the kernel
    may fire its timers to batch wake-ups); whether it took. Elsewhere, or refused: ``False``."""
    if not sys.platform.startswith("linux"):
        return False
    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL(None, use_errno=True)
        return int(libc.prctl(PR_SET_TIMERSLACK, ctypes.c_ulong(nanoseconds), 0, 0, 0)) == 0
    return False


EPOLL_WAIT_FROM_S = 0.001
"""A wait this long or longer goes to ``epoll_wait`` for its whole milliseconds [s]: one system
call where the wait ends early (a reply before its deadline's timer), select for the rest."""

_Epoll: type[selectors.BaseSelector] = getattr(selectors, "EpollSelector",
                                               selectors.DefaultSelector)


class RealtimeSelector(_Epoll):  # type: ignore[valid-type,misc]
    """epoll for readiness, select(2) for the sub-millisecond part of a finite wait:
    ``epoll_wait`` counts whole milliseconds, rounding up (a 350 µs timer would fire after
    1 ms). A wait of :data:`EPOLL_WAIT_FROM_S` or more goes to ``epoll_wait`` for its whole
    milliseconds rounded down — one system call, and the usual case on a bus, whose reply
    deadline timer stays armed while replies come early — and the loop comes back for the
    rest; a shorter positive timeout is waited in ``select`` on the epoll descriptor itself,
    which keeps microseconds, and the events are then taken with a zero-timeout
    ``epoll_wait``. Cheaper per loop iteration than a plain :class:`selectors.SelectSelector`
    (no fd sets rebuilt on every call)."""

    def select(self, timeout: float | None = None) -> list[tuple[selectors.SelectorKey, int]]:
        if timeout is not None and timeout >= EPOLL_WAIT_FROM_S:
            # the whole milliseconds of a long wait in epoll_wait alone, one system call (a
            # bus keeps a reply deadline's timer armed: most waits are long and end early);
            # the loop comes back for the rest, which select waits
            whole_ms = max(1, int(timeout * 1e3))
            events: list[tuple[selectors.SelectorKey, int]] = super().select(
                (whole_ms - 0.5) * 1e-3)  # (epoll rounds it up to whole_ms)
            return events
        if timeout is not None and timeout > 0:
            try:
                readable, _, _ = select.select([self.fileno()], [], [], timeout)
            except InterruptedError:
                return []
            if not readable:
                return []
            timeout = 0
        events = super().select(timeout)
        return events  # type: ignore[no-any-return]


def realtime_loop() -> asyncio.AbstractEventLoop:
    """An asyncio loop for a real serial bus whose timers keep microseconds (see above).

    Without epoll (macOS and BSD, whose kqueue waits keep microseconds already; Windows, where
    pyserial-asyncio polls the port on the loop's timers) it is the platform's own loop."""
    if not hasattr(selectors, "EpollSelector"):
        return asyncio.new_event_loop()
    tighten_timer_slack()
    return asyncio.SelectorEventLoop(RealtimeSelector())


def run_realtime(main: Awaitable[T]) -> T:
    """Run ``main`` to completion on a fresh :func:`realtime_loop`."""

    async def wrap() -> T:
        return await main

    with asyncio.Runner(loop_factory=realtime_loop) as runner:
        return runner.run(wrap())
