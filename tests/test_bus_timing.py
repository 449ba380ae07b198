"""Wire timing, reply timeouts, retry policy and the latency histogram."""

from __future__ import annotations

import itertools
import json
import math

import pytest

from hexa.bus import (
    BUCKET_EDGES_US,
    BusStats,
    LatencyHistogram,
    RetryPolicy,
    Timing,
    byte_time,
    reply_timeout,
    return_delay_from_register,
    transaction_wire_time,
    wire_time,
)


def test_byte_and_wire_time() -> None:
    assert byte_time(1_000_000) == pytest.approx(10e-6)
    assert wire_time(8, 57_143) == pytest.approx(8 * 10 / 57_143)
    with pytest.raises(ValueError):
        byte_time(0)


def test_reference_read_numbers() -> None:
    """A 2-byte READ: 8 + 8 bytes at 10 µs, plus the return delay (reference: 660 / 160 µs)."""
    assert transaction_wire_time(8, 8, 1_000_000, 500e-6) == pytest.approx(660e-6)
    assert transaction_wire_time(8, 8, 1_000_000, 0.0) == pytest.approx(160e-6)
    assert transaction_wire_time(8, 0, 1_000_000, 500e-6) == pytest.approx(80e-6)
    assert return_delay_from_register(250) == pytest.approx(500e-6)


def test_reply_timeout_formula() -> None:
    assert reply_timeout(8, 8, 1_000_000, 0.0) == pytest.approx(160e-6 * 1.5 + 2e-3)
    assert reply_timeout(8, 8, 1_000_000, 500e-6) == pytest.approx(660e-6 * 1.5 + 2e-3)
    timing = Timing(margin_s=0.0, margin_factor=0.0)
    assert timing.reply_timeout(8, 8, 1_000_000, 0.0) == pytest.approx(160e-6)
    with pytest.raises(ValueError):
        Timing(margin_s=-1.0)


def test_retry_policy() -> None:
    policy = RetryPolicy(max_attempts=2, on_corrupt=False)
    assert policy.should_retry("timeout", 1)
    assert not policy.should_retry("timeout", 2)
    assert not policy.should_retry("corrupt", 1)
    with pytest.raises(ValueError):
        RetryPolicy(max_attempts=0)


def test_histogram_buckets_are_fixed_and_log_spaced() -> None:
    assert BUCKET_EDGES_US[0] == 1.0 and BUCKET_EDGES_US[-1] == pytest.approx(1e7)
    ratios = {round(b / a, 9) for a, b in itertools.pairwise(BUCKET_EDGES_US)}
    assert ratios == {round(10 ** 0.1, 9)}


def test_histogram_quantiles() -> None:
    hist = LatencyHistogram()
    assert hist.median() is None and hist.p99() is None
    for _ in range(98):
        hist.add(200e-6)
    hist.add(3e-3)
    hist.add(50e-3)
    median, p99 = hist.median(), hist.p99()
    assert median is not None and 200e-6 <= median <= 200e-6 * 10 ** 0.1
    assert p99 is not None and 3e-3 <= p99 <= 3e-3 * 10 ** 0.1
    assert hist.quantile(1.0) == pytest.approx(50e-3)
    assert hist.count == 100 and hist.min_s == 200e-6
    with pytest.raises(ValueError):
        hist.quantile(1.5)


def test_single_sample_reports_itself() -> None:
    hist = LatencyHistogram()
    hist.add(123e-6)
    assert hist.median() == pytest.approx(123e-6)


def test_stats_as_dict_is_json() -> None:
    stats = BusStats(transactions=3, timeouts=1, corrupt=2, retries=3)
    stats.latency.add(1e-3)
    data = json.loads(json.dumps(stats.as_dict()))
    assert {k: data[k] for k in ("transactions", "timeouts", "corrupt", "retries")} == {
        "transactions": 3, "timeouts": 1, "corrupt": 2, "retries": 3,
    }
    assert data["latency"]["count"] == 1 and math.isclose(data["latency"]["median_us"], 1000.0)
