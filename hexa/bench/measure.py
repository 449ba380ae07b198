"""What every benchmark records: round-trip samples and the machine they ran on."""

from __future__ import annotations

import contextlib
import os
import statistics
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass(slots=True)
class Latencies:
    """Round-trip times of one kind of transaction [s], and how many failed."""

    samples: list[float] = field(default_factory=list)
    failures: int = 0

    def note(self, elapsed: float | None) -> None:
        """One transaction: its round trip [s], or ``None`` when it failed."""
        if elapsed is None:
            self.failures += 1
        else:
            self.samples.append(elapsed)

    def percentile(self, q: float) -> float:
        """The ``q`` quantile (0..1) in microseconds; ``nan`` without samples."""
        if not self.samples:
            return float("nan")
        ordered = sorted(self.samples)
        return ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))] * 1e6

    @property
    def median_us(self) -> float:
        return statistics.median(self.samples) * 1e6 if self.samples else float("nan")

    @property
    def p99_us(self) -> float:
        return self.percentile(0.99)


def machine() -> dict[str, Any]:
    """What the figures ran on: CPU model, cores, Python, load average."""
    model = "unknown"
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return {"cpu": model, "cores": os.cpu_count(), "python": sys.version.split()[0],
            "loadavg_1m": round(load[0], 2)}


def stolen_s() -> float:
    """Processor time the hypervisor has taken from this machine since boot, all processors
    together (``steal`` in ``/proc/stat``) [s]: while stolen, a virtual processor runs nothing,
    a servo emulator's reply or the pty's hand-over of it included. 0 where there is no count
    (bare metal, not Linux)."""
    with contextlib.suppress(OSError, IndexError, ValueError):
        fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()
        if fields[0] == "cpu":
            return int(fields[8]) / os.sysconf("SC_CLK_TCK")
    return 0.0
