"""The one place hexa reads time: the running event loop's clock.

On hardware the loop is asyncio's own (monotonic wall time). On the twin it is a
:class:`hexa.sim.virtual_time.VirtualTimeLoop`, whose ``time()`` is simulated time that jumps
ahead (stepping physics) whenever every task is waiting. Code above the transport therefore calls
:func:`now` and :func:`sleep_until`, never ``time.time()`` or ``time.perf_counter()``, and runs
unchanged on both. :class:`Ticker` keeps a control period's deadlines on it and
:class:`DurationEstimate` how long something takes on it.
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import dataclass, field


def now() -> float:
    """Seconds on the running loop's clock (virtual on the twin)."""
    return asyncio.get_running_loop().time()


def is_virtual() -> bool:
    """True when the running loop keeps virtual (simulated) time."""
    return bool(getattr(asyncio.get_running_loop(), "virtual_time", False))


async def sleep_until(deadline: float) -> None:
    """Sleep until the loop clock reaches ``deadline`` (returns at once if it has).

    On a virtual-time loop with nothing else due first, the clock is moved straight to the
    instant the loop itself would wake this sleep at (``VirtualTimeLoop.jump_to``) and the
    task only yields once: the same time and order of events, without a timer and a second
    loop iteration.
    """
    loop = asyncio.get_running_loop()
    t = loop.time()
    delay = deadline - t
    if delay <= 0:
        return
    jump = getattr(loop, "jump_to", None)
    if jump is not None and jump(t + ((t + delay) - t)):  # what the loop's select would reach
        await asyncio.sleep(0)
        return
    await asyncio.sleep(delay)


def wall() -> float:
    """Wall-clock seconds, for reporting how long a run took — never for control."""
    return time.perf_counter()


@dataclass(slots=True)
class Ticker:
    """Fixed-period deadlines for a control loop, counting overruns instead of drifting.

    ``await ticker.tick()`` sleeps until the next deadline ``start + k * period``. When the
    work overran a deadline, the schedule restarts from now and the overrun is counted.
    """

    period: float
    start: float = field(default=-1.0)
    overruns: int = 0
    ticks: int = 0
    _next: float = 0.0

    def __post_init__(self) -> None:
        if self.period <= 0:
            raise ValueError(f"period must be positive, got {self.period}")

    def next_deadline(self, t: float) -> float | None:
        """Move the schedule on from loop time ``t``: the next deadline to sleep until, or
        ``None`` when the work overran it (counted; the schedule restarts from ``t``)."""
        if self.start < 0:
            self.start = t
            self._next = t
        self._next += self.period
        if self._next < t:
            self.overruns += 1
            self._next = t
            return None
        return self._next

    async def tick(self) -> float:
        deadline = self.next_deadline(now())
        if deadline is not None:
            await sleep_until(deadline)
        self.ticks += 1
        return self._next


MEAN_WEIGHT = 0.1
"""Weight of a new sample in a :class:`DurationEstimate`'s mean."""
DEVIATION_WEIGHT = 0.25
"""... and in its mean deviation."""
DEVIATIONS = 4.0
"""Mean deviations above the mean that :attr:`DurationEstimate.bound` allows for."""


class DurationEstimate:
    """A running estimate of how long something on this machine takes (a READ, the host's
    work between ticks): exponential averages of the duration and of its deviation from that
    mean, as TCP estimates a round trip. :attr:`bound` (the mean plus :data:`DEVIATIONS`
    deviations) is what a tick plans with: a mean alone is exceeded by half the samples, so a
    plan made on it overruns whenever the port or the host is slower than usual."""

    __slots__ = ("deviation", "mean")

    def __init__(self) -> None:
        self.mean: float | None = None
        """``None`` before the first sample."""
        self.deviation = 0.0

    def add(self, seconds: float) -> None:
        mean = self.mean
        if mean is None:
            self.mean = seconds
            return
        error = seconds - mean
        self.mean = mean + MEAN_WEIGHT * error
        self.deviation += DEVIATION_WEIGHT * (abs(error) - self.deviation)

    @property
    def bound(self) -> float | None:
        """What a sample seldom exceeds [s]; ``None`` before the first."""
        mean = self.mean
        return None if mean is None else mean + DEVIATIONS * self.deviation
