"""An asyncio event loop whose clock is simulated time.

The loop's ``time()`` returns virtual seconds. When no callback is ready and the loop would block
in ``select`` until its next timer, it instead advances virtual time straight to that timer,
calling the ``advance`` callback first so the physics steps in lockstep. Sleeps, timeouts and
``call_later`` therefore cost no wall time, a bus transaction takes exactly its wire time, and a
run is deterministic: nothing depends on how fast the host is.

Real file descriptors still work (they are polled without blocking first), so the loop can talk
to threads and pipes; but a loop with nothing scheduled and nothing ready blocks for real.
"""

from __future__ import annotations

import asyncio
import selectors
from collections.abc import Callable, Coroutine
from typing import Any, TypeVar

T = TypeVar("T")

Advance = Callable[[float], None]
"""Called with the new virtual time before the clock moves to it."""


class _VirtualSelector(selectors.DefaultSelector):
    def __init__(self) -> None:
        super().__init__()
        self.loop: VirtualTimeLoop | None = None

    def select(self, timeout: float | None = None) -> list[tuple[selectors.SelectorKey, int]]:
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


def run_virtual(
    main: Coroutine[Any, Any, T], advance: Advance | None = None, start: float = 0.0
) -> T:
    """Run ``main`` to completion on a fresh :class:`VirtualTimeLoop`."""
    with asyncio.Runner(loop_factory=lambda: VirtualTimeLoop(advance, start)) as runner:
        return runner.run(main)
