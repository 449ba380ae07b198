"""Which failed attempts of a transaction are tried again, and how often."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

Failure = Literal["timeout", "corrupt"]


@dataclass(frozen=True, slots=True)
class RetryPolicy:
    """Up to ``max_attempts`` attempts per transaction (1 = never retry).

    A timed-out attempt is retried when ``on_timeout``, a corrupted one when ``on_corrupt``.
    Retrying a WRITE whose reply was lost writes the same value again, which is harmless.
    """

    max_attempts: int = 3
    on_timeout: bool = True
    on_corrupt: bool = True

    def __post_init__(self) -> None:
        if self.max_attempts < 1:
            raise ValueError(f"max_attempts {self.max_attempts} must be >= 1")

    def should_retry(self, failure: Failure, attempts: int) -> bool:
        """Whether to try again after ``attempts`` attempts, the last of which failed so."""
        if attempts >= self.max_attempts:
            return False
        return self.on_timeout if failure == "timeout" else self.on_corrupt


NO_RETRY = RetryPolicy(max_attempts=1)
