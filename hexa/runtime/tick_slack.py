"""What the control loop does with a tick's spare time on a wall clock: the wait for the next
deadline without a late wake-up, a reserve kept free of spare READs, and the garbage
collector's work where it costs no tick.

``spin_s``: the loop sleeps until ``spin_s`` before the deadline and spins the rest on the
loop's clock (a timed wake-up comes late by the timer slack, the scheduler and — on a virtual
machine — an idle processor's wake-up; the spin absorbs that). The event loop stays the only
thread; nothing else runs during the spin, which never outlasts ``spin_s``.

``reserve_s``: the control loop makes a spare READ (the watchdog's liveness READs) only where
the tick still ends that long before the next deadline, so the room a held-up reply needs is
not filled with READs nobody waits for.

``collect``: at :meth:`TickSlack.start` everything alive (the robot, its plugins, the modules)
is collected once and frozen (``gc.freeze``: later collections never scan it) and automatic
collection is turned off. A collection then runs only in a tick's spare time, before its wait,
where the time to the deadline exceeds what a collection of that generation has taken (its
:class:`~hexa.clock.DurationEstimate` bound; :data:`UNMEASURED_S` before the first), in the
order Python's own thresholds would (generation 1 every ``threshold1`` young ones, generation
2 every ``threshold2`` of those). Should no tick have room for :data:`FORCE_AFTER` thresholds'
worth of allocations, a young collection runs anyway. :meth:`TickSlack.stop` turns automatic
collection back on. (A walk's steady state allocates about as much as it frees: after the
freeze, a walk of seconds over a pty needs no collection at all.)
"""

from __future__ import annotations

import asyncio
import gc
import time
from collections.abc import Callable

from hexa.clock import DurationEstimate

FORCE_AFTER = 20
"""A young collection runs regardless of the slack once this many thresholds of allocations
went uncollected."""
UNMEASURED_S = (0.5e-3, 1e-3, 5e-3)
"""The room a collection of each generation needs before one was timed [s]."""


class TickSlack:
    """A tick's spare time, used as the module says."""

    __slots__ = ("_cost", "_disabled", "_thresholds", "collect", "collections", "reserve_s",
                 "spin_s")

    def __init__(self, spin_s: float = 0.0, collect: bool = False,
                 reserve_s: float = 0.0) -> None:
        if spin_s < 0:
            raise ValueError(f"tick spin must be >= 0 s, got {spin_s}")
        if reserve_s < 0:
            raise ValueError(f"spare reserve must be >= 0 s, got {reserve_s}")
        self.spin_s = spin_s
        self.reserve_s = reserve_s
        """What a tick keeps free of spare READs: room for a reply held up [s]."""
        self.collect = collect
        self.collections = [0, 0, 0]
        """Collections run in the slack (or forced), by generation."""
        self._cost = (DurationEstimate(), DurationEstimate(), DurationEstimate())
        self._thresholds = gc.get_threshold()
        self._disabled = False

    def start(self) -> None:
        """Collect and freeze what is alive, then take collection over (with ``collect``)."""
        if not self.collect or self._disabled:
            return
        gc.collect()
        gc.freeze()
        self._thresholds = gc.get_threshold()
        self._disabled = gc.isenabled()
        gc.disable()

    def stop(self) -> None:
        """Automatic collection back on (if :meth:`start` turned it off)."""
        if self._disabled:
            self._disabled = False
            gc.enable()

    async def wait(self, clock: Callable[[], float], deadline: float) -> None:
        """Collect what is due where it fits, then wait until ``deadline`` on ``clock`` (the
        loop's time): sleep to ``spin_s`` before it, spin the rest."""
        if self._disabled:
            self._collect_due(clock, deadline)
        spin_s = self.spin_s
        remaining = deadline - clock()
        if remaining > spin_s:
            await asyncio.sleep(remaining - spin_s)
        while clock() < deadline:
            pass

    def _collect_due(self, clock: Callable[[], float], deadline: float) -> None:
        young, older, oldest = gc.get_count()
        threshold0, threshold1, threshold2 = self._thresholds
        if young < threshold0:
            return
        generation = 2 if older >= threshold1 and oldest >= threshold2 else (
            1 if older >= threshold1 else 0)
        room = deadline - clock() - self.spin_s
        while generation >= 0:
            bound = self._cost[generation].bound
            if (UNMEASURED_S[generation] if bound is None else bound) <= room:
                break
            generation -= 1
        if generation < 0:
            if young < FORCE_AFTER * threshold0:
                return
            generation = 0
        t0 = time.perf_counter()
        gc.collect(generation)
        self._cost[generation].add(time.perf_counter() - t0)
        self.collections[generation] += 1
