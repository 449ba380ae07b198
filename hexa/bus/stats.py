"""Bus statistics: counters and a latency histogram, snapshotted on demand.

The actor updates a :class:`StatsRecorder` in place (a few integer additions per
transaction); ``bus.stats`` hands out a frozen :class:`BusStats` copy.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass, field
from typing import Any

BUCKETS_PER_DECADE = 10
DECADES = 7
BUCKET_EDGES_US: tuple[float, ...] = tuple(
    10.0 ** (k / BUCKETS_PER_DECADE) for k in range(BUCKETS_PER_DECADE * DECADES + 1)
)
"""Fixed log-spaced bucket edges, 1 µs … 10 s, ten a decade (±12 % resolution)."""


class LatencyHistogram:
    """Counts of latencies in fixed log-spaced µs buckets, with exact count/sum/min/max.

    Bucket ``0`` holds latencies below 1 µs, bucket ``i`` holds
    ``[BUCKET_EDGES_US[i-1], BUCKET_EDGES_US[i])``, the last one everything from 10 s.
    """

    __slots__ = ("count", "counts", "max_s", "min_s", "total_s")

    def __init__(self) -> None:
        self.counts = [0] * (len(BUCKET_EDGES_US) + 1)
        self.count = 0
        self.total_s = 0.0
        self.min_s = math.inf
        self.max_s = 0.0

    def add(self, seconds: float) -> None:
        self.counts[bisect_right(BUCKET_EDGES_US, seconds * 1e6)] += 1
        self.count += 1
        self.total_s += seconds
        if seconds < self.min_s:
            self.min_s = seconds
        if seconds > self.max_s:
            self.max_s = seconds

    def copy(self) -> LatencyHistogram:
        other = LatencyHistogram()
        other.counts = self.counts.copy()
        other.count, other.total_s = self.count, self.total_s
        other.min_s, other.max_s = self.min_s, self.max_s
        return other

    def quantile(self, q: float) -> float | None:
        """Upper edge (seconds) of the bucket holding quantile ``q`` (0..1); ``None`` if empty.

        Clamped to the exact maximum, so a single sample reports itself.
        """
        if not 0.0 <= q <= 1.0:
            raise ValueError(f"quantile {q} outside 0..1")
        if not self.count:
            return None
        rank = max(1, math.ceil(q * self.count))
        seen = 0
        for i, n in enumerate(self.counts):
            seen += n
            if seen >= rank:
                upper = BUCKET_EDGES_US[i] * 1e-6 if i < len(BUCKET_EDGES_US) else math.inf
                return min(upper, self.max_s)
        return self.max_s  # pragma: no cover - counts always sum to count

    def median(self) -> float | None:
        return self.quantile(0.5)

    def p99(self) -> float | None:
        return self.quantile(0.99)

    def mean(self) -> float | None:
        return self.total_s / self.count if self.count else None

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly summary in µs, plus the non-empty buckets by upper edge."""

        def us(x: float | None) -> float | None:
            return None if x is None else round(x * 1e6, 3)

        buckets = {
            (f"{BUCKET_EDGES_US[i]:.4g}" if i < len(BUCKET_EDGES_US) else "inf"): n
            for i, n in enumerate(self.counts)
            if n
        }
        return {
            "count": self.count,
            "mean_us": us(self.mean()),
            "min_us": us(self.min_s if self.count else None),
            "median_us": us(self.median()),
            "p99_us": us(self.p99()),
            "max_us": us(self.max_s if self.count else None),
            "buckets_us": buckets,
        }


@dataclass(frozen=True, slots=True)
class BusStats:
    """A snapshot of a bus's counters.

    ``transactions`` counts every transaction executed (succeeded or failed);
    ``timeouts`` and ``corrupt`` count failed *attempts*; ``retries`` the extra attempts;
    ``failures`` the transactions that raised :class:`~hexa.errors.BusTimeout` or
    :class:`~hexa.errors.CorruptReply`; ``wrong_id`` status packets from another servo;
    ``servo_errors`` replies with error bits set. ``latency`` holds the duration of each
    successful transaction, first write to result.
    """

    transactions: int = 0
    bytes_tx: int = 0
    bytes_rx: int = 0
    timeouts: int = 0
    corrupt: int = 0
    retries: int = 0
    failures: int = 0
    wrong_id: int = 0
    servo_errors: int = 0
    latency: LatencyHistogram = field(default_factory=LatencyHistogram)

    def as_dict(self) -> dict[str, Any]:
        return {
            "transactions": self.transactions,
            "bytes_tx": self.bytes_tx,
            "bytes_rx": self.bytes_rx,
            "timeouts": self.timeouts,
            "corrupt": self.corrupt,
            "retries": self.retries,
            "failures": self.failures,
            "wrong_id": self.wrong_id,
            "servo_errors": self.servo_errors,
            "latency": self.latency.as_dict(),
        }


LATENCY_BATCH = 1024
"""Latencies a :class:`StatsRecorder` keeps in :attr:`StatsRecorder.latencies` before it
counts them into its histogram."""


class StatsRecorder:
    """The actor's live, mutable counters.

    A latency goes into :attr:`latency` (``latency.add``) or, on the idle-bus READ, is appended
    to :attr:`latencies`, which :meth:`fold` counts into the histogram once
    :data:`LATENCY_BATCH` have gathered and before every :meth:`snapshot` (a list append a
    READ instead of a bucket search)."""

    __slots__ = (
        "bytes_rx",
        "bytes_tx",
        "corrupt",
        "failures",
        "latencies",
        "latency",
        "retries",
        "servo_errors",
        "timeouts",
        "transactions",
        "wrong_id",
    )

    def __init__(self) -> None:
        self.transactions = self.bytes_tx = self.bytes_rx = 0
        self.timeouts = self.corrupt = self.retries = self.failures = 0
        self.wrong_id = self.servo_errors = 0
        self.latency = LatencyHistogram()
        self.latencies: list[float] = []
        """Latencies [s] not yet counted in :attr:`latency`."""

    def fold(self) -> None:
        """Count :attr:`latencies` into the histogram."""
        add = self.latency.add
        for seconds in self.latencies:
            add(seconds)
        self.latencies.clear()

    def snapshot(self) -> BusStats:
        if self.latencies:
            self.fold()
        return BusStats(
            transactions=self.transactions,
            bytes_tx=self.bytes_tx,
            bytes_rx=self.bytes_rx,
            timeouts=self.timeouts,
            corrupt=self.corrupt,
            retries=self.retries,
            failures=self.failures,
            wrong_id=self.wrong_id,
            servo_errors=self.servo_errors,
            latency=self.latency.copy(),
        )
