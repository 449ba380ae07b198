"""Is t_con held? The achieved control period against the configured one.

The feasibility check (:mod:`hexa.gaits.feasibility`) counts wire time; what a tick really
takes on a serial port also has the host's share (the event loop's wake-ups, every
transaction's framing, the gait's work). So a run measures: t_con is *held* when the median
achieved period is within :data:`PERIOD_TOLERANCE` of t_con and at most
:data:`OVERRUN_SHARE` of the ticks overran. :class:`PeriodWatch` says so early in a walk (a
``t_con_not_held`` warning after :data:`CHECK_AFTER_S` of ticks); the summary says so at the end.
"""

from __future__ import annotations

import itertools
import statistics
from collections.abc import Callable
from typing import TYPE_CHECKING

from hexa import log

if TYPE_CHECKING:
    from hexa.runtime.control_loop import ControlLoop, Tick

_log = log.get_logger(__name__)

PERIOD_TOLERANCE = 0.02
"""The median period may exceed t_con by this share (4 ms: 4.08 ms)."""
OVERRUN_SHARE = 0.01
"""At most this share of the ticks may overrun."""
CHECK_AFTER_S = 1.0
"""Ticks measured before the early verdict [s of t_con]."""
def period_held(t_con_s: float, median_s: float | None, ticks: int, overruns: int) -> bool | None:
    """True when the period is held (see the module), ``None`` before two ticks."""
    if median_s is None or ticks < 2:
        return None
    return median_s <= t_con_s * (1 + PERIOD_TOLERANCE) and overruns <= OVERRUN_SHARE * ticks


def describe(t_con_s: float, median_s: float, ticks: int, overruns: int) -> str:
    """One line: the configured and achieved period, the overruns among the ticks."""
    return (f"t_con {t_con_s * 1e3:g} ms not held: median period {median_s * 1e3:.2f} ms, "
            f"{overruns} overruns in {ticks} ticks")


class PeriodWatch:
    """Measures the first :data:`CHECK_AFTER_S` of ticks after :meth:`attach` and warns once
    (``t_con_not_held``) when t_con is not held; ``verdict`` is then that line (else ``""``)."""

    def __init__(self, loop: ControlLoop, after_s: float = CHECK_AFTER_S) -> None:
        self.loop = loop
        self.after = max(2, round(after_s / loop.period_s))
        self.verdict = ""
        self._times: list[float] = []
        self._overruns0 = 0
        self._remove: Callable[[], None] | None = None

    def attach(self) -> None:
        self._overruns0 = self.loop.overruns
        self._remove = self.loop.add_listener(self._on_tick)

    def detach(self) -> None:
        if self._remove is not None:
            self._remove()
            self._remove = None

    def _on_tick(self, tick: Tick) -> None:
        times = self._times
        if len(times) >= self.after:  # judged (not removed here: the loop is calling us)
            return
        times.append(tick.time)
        if len(times) < self.after:
            return
        periods = [b - a for a, b in itertools.pairwise(times)]
        median = statistics.median(periods)
        overruns = self.loop.overruns - self._overruns0
        t_con = self.loop.period_s
        if not period_held(t_con, median, len(times), overruns):
            self.verdict = describe(t_con, median, len(times), overruns)
            read_s, host_s = self.loop.read_s, self.loop.host_s
            _log.warning("t_con_not_held", t_con_ms=round(t_con * 1e3, 3),
                         median_period_ms=round(median * 1e3, 3), overruns=overruns,
                         ticks=len(times),
                         read_ms=None if read_s is None else round(read_s * 1e3, 3),
                         host_ms=None if host_s is None else round(host_s * 1e3, 3),
                         hint="docs/performance.md: t_con on a serial port")
