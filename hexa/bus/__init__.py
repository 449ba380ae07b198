"""The bus layer: an asyncio actor owning one half-duplex Dynamixel line."""

from __future__ import annotations

from hexa.bus.actor import Bus
from hexa.bus.client import BusOperations, raise_for_error
from hexa.bus.retry import NO_RETRY, Failure, RetryPolicy
from hexa.bus.stats import BUCKET_EDGES_US, BusStats, LatencyHistogram
from hexa.bus.timing import (
    DEFAULT_MARGIN_FACTOR,
    DEFAULT_MARGIN_S,
    DEFAULT_RETURN_DELAY_S,
    Timing,
    byte_time,
    reply_timeout,
    return_delay_from_register,
    transaction_wire_time,
    wire_time,
)
from hexa.bus.transaction import TransportGuard

__all__ = [
    "BUCKET_EDGES_US",
    "DEFAULT_MARGIN_FACTOR",
    "DEFAULT_MARGIN_S",
    "DEFAULT_RETURN_DELAY_S",
    "NO_RETRY",
    "Bus",
    "BusOperations",
    "BusStats",
    "Failure",
    "LatencyHistogram",
    "RetryPolicy",
    "Timing",
    "TransportGuard",
    "byte_time",
    "raise_for_error",
    "reply_timeout",
    "return_delay_from_register",
    "transaction_wire_time",
    "wire_time",
]
