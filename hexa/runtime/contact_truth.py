"""Contact truth on the twin: every foot strike and swing-down judged against what the twin knows.

The contact detector decides from servo positions alone; the twin knows when a foot touches.
A :class:`ContactJudge` sits beside a twin run (never on hardware, never in the control path):
it sees every event the gait publishes as it is published, and after every control tick it
asks the twin (:meth:`~hexa.runtime.backend.Backend.foot_truth`) about each foot that is
swinging down. Definitions (docs/adaptive.md, "Contact truth"):

- a strike is **true** when, at the instant it was decided (the gait's detector returned it,
  just after the tick whose reads fired it), its foot touched the ground — a MuJoCo contact of
  the foot sphere with a ground geom — or was at most :data:`NEAR_M` from it: from the ground
  under it, or from any ground surface (a block's side: a foot rubbing down a block's side
  touches it on and off from one physics step to the next); else it is **false**. The strikes
  true only by that distance — not touching, more than :data:`NEAR_M` above the ground under
  the foot, within :data:`NEAR_M` of a block's side — are counted apart
  (``true_near_block_side``): they are what a judge of the height above the ground under the
  foot alone would call false;
- a swing-down is **missed** when its foot touched the ground at some tick while it swung down
  and the swing-down ended (``stance``) without a strike (only in a run with a contact
  detector: an open-loop gait's swing-downs end on the ground unstruck by design);
- the **delay** of a true strike is the time from its foot's first touch in that swing-down to
  the strike's decision; the first touch lies between the last tick that saw the foot in the
  air and the first that saw it touching, placed by the foot's height above the ground at the
  two (linear in between). A strike decided while the foot was within :data:`NEAR_M` but not
  yet touching is true and has no delay.

Each :class:`~hexa.events.FootStrike` is published with its :class:`~hexa.events.StrikeTruth`
attached (so the recording carries it), and :meth:`ContactJudge.summary` gives the run
summary's ``contact`` object.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from hexa import clock
from hexa.events import Event, FootStrike, PhaseChange, StrikeTruth

if TYPE_CHECKING:
    from hexa.runtime.backend import Backend
    from hexa.runtime.control_loop import Tick

NEAR_M = 0.003
"""A strike decided with its foot at most this far above the ground counts as true [m]."""


@dataclass(slots=True)
class _SwingDown:
    """One leg's swing-down as the twin saw it."""

    start: float
    last: tuple[float, float] | None = None
    """(loop time, clearance) of the last sample with the foot in the air."""
    touched_at: float | None = None
    """First touch [loop time], interpolated (see the module docstring)."""
    strike: StrikeTruth | None = None


@dataclass(frozen=True, slots=True)
class ContactSummary:
    """A run's strikes against the twin's truth (the summary's ``contact`` object)."""

    strikes: int
    true: int
    false: int
    missed: int
    """Swing-downs whose foot touched the ground and that ended without a strike."""
    delay_ms_median: float | None
    """Median first touch → strike decided over the true strikes that had touched [ms]."""
    delay_ms_p95: float | None
    """Its 95th percentile (nearest rank) [ms]."""
    swing_downs: int = 0
    """Swing-downs that ended (struck or not)."""
    false_leg_touching: int = 0
    """False strikes decided while another part of the leg (its shin) touched the ground."""
    false_touched_before: int = 0
    """False strikes whose foot had touched earlier in the swing-down and left (slid off)."""
    true_near_block_side: int = 0
    """True strikes only by the foot's distance to a block's side: not touching, more than
    ``NEAR_M`` above the ground under it, within ``NEAR_M`` of a block."""
    delays_ms: tuple[float, ...] = field(default=(), repr=False)

    def as_dict(self) -> dict[str, Any]:
        """The JSON object: ``strikes``, ``true``, ``false``, ``missed``, ``delay_ms_median``,
        ``delay_ms_p95``, ``swing_downs``, ``false_leg_touching``, ``false_touched_before``,
        ``true_near_block_side``."""
        out = dataclasses.asdict(self)
        del out["delays_ms"]
        return out


class ContactJudge:
    """Judges a twin run's strikes and swing-downs (see the module docstring).

    Wire :meth:`observe` into the event path (every event the gait publishes goes through it;
    it returns the event to publish) and :meth:`on_tick` onto the control loop's listeners.
    """

    def __init__(self, backend: Backend, near_m: float = NEAR_M, *, detecting: bool = True) -> None:
        self.backend = backend
        self.near_m = near_m
        self.detecting = detecting
        """The run has a contact detector. Without one (the open-loop gaits) every swing-down
        ends on the ground unstruck by design: none is counted missed."""
        self._open: dict[str, _SwingDown] = {}
        self._judged: list[StrikeTruth] = []
        self.missed = 0
        self.swing_downs = 0

    # -- the event path -------------------------------------------------------------------

    def observe(self, event: Event) -> Event:
        """Follow the swing-downs; return a :class:`FootStrike` with its truth attached."""
        if isinstance(event, PhaseChange):
            self._phase(event)
            return event
        if isinstance(event, FootStrike) and event.truth is None:
            truth = self._judge_strike(event.leg)
            if truth is not None:
                return dataclasses.replace(event, truth=truth)
        return event

    def _phase(self, event: PhaseChange) -> None:
        leg = event.leg
        if event.phase == "swing_down":
            self._open[leg] = _SwingDown(event.time)
            return
        down = self._open.pop(leg, None)
        if down is None:
            return
        self.swing_downs += 1
        if down.strike is None and down.touched_at is not None and self.detecting:
            self.missed += 1

    def _judge_strike(self, leg: str) -> StrikeTruth | None:
        now = clock.now()
        foot = self.backend.foot_truth(leg, now)
        if foot is None:
            return None
        down = self._open.get(leg)
        if down is not None and foot.touching and down.touched_at is None:
            down.touched_at = self._first_touch(down, now, foot.clearance_m)
        touched = down.touched_at if down is not None else None
        distance = None
        if not foot.touching and foot.clearance_m > self.near_m:
            distance = self.backend.foot_distance(leg, now)
        beside = distance is not None and distance <= self.near_m
        true = foot.touching or foot.clearance_m <= self.near_m or beside
        delay = None
        if true and touched is not None:
            delay = round((now - touched) * 1e3, 3)
        truth = StrikeTruth(true=true, touching=foot.touching,
                            clearance_m=round(foot.clearance_m, 6), delay_ms=delay,
                            leg_touching=foot.leg_touching, touched_before=touched is not None,
                            distance_m=None if distance is None else round(distance, 6))
        if down is not None:
            down.strike = truth
        self._judged.append(truth)
        return truth

    # -- every tick -----------------------------------------------------------------------

    def on_tick(self, tick: Tick) -> None:
        """Sample the feet that are swinging down (and have not struck yet)."""
        if not self._open:
            return
        now = tick.finished
        for leg, down in self._open.items():
            if down.strike is not None or down.touched_at is not None:
                continue
            foot = self.backend.foot_truth(leg, now)
            if foot is None:
                return
            if foot.touching:
                down.touched_at = self._first_touch(down, now, foot.clearance_m)
            else:
                down.last = (now, foot.clearance_m)

    @staticmethod
    def _first_touch(down: _SwingDown, now: float, clearance: float) -> float:
        """When the foot first touched, between the last sample in the air and ``now``."""
        if down.last is None:
            return now
        t0, c0 = down.last
        c1 = min(clearance, 0.0)
        if c0 <= c1 or now <= t0:
            return now
        return t0 + (now - t0) * c0 / (c0 - c1)

    # -- results --------------------------------------------------------------------------

    def summary(self) -> ContactSummary:
        """The strikes judged so far and the swing-downs ended so far."""
        judged = self._judged
        delays = sorted(t.delay_ms for t in judged if t.delay_ms is not None)
        true = sum(t.true for t in judged)
        return ContactSummary(
            strikes=len(judged), true=true, false=len(judged) - true, missed=self.missed,
            delay_ms_median=round(statistics.median(delays), 3) if delays else None,
            delay_ms_p95=_nearest_rank(delays, 0.95), swing_downs=self.swing_downs,
            false_leg_touching=sum(not t.true and t.leg_touching for t in judged),
            false_touched_before=sum(not t.true and t.touched_before for t in judged),
            true_near_block_side=sum(t.true and t.distance_m is not None for t in judged),
            delays_ms=tuple(delays),
        )


def _nearest_rank(ordered: list[float], q: float) -> float | None:
    """The ``q`` quantile of sorted ``ordered`` by nearest rank (None when empty)."""
    if not ordered:
        return None
    rank = max(1, math.ceil(q * len(ordered) - 1e-9))
    return ordered[rank - 1]


__all__ = ["NEAR_M", "ContactJudge", "ContactSummary"]
