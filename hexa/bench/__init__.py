"""Benchmarks behind ``hexa bench``: bus latency against DynamixelSDK (:mod:`.bus`), the
control step against the wire floor (:mod:`.cycle`), the twin's real-time factor
(:mod:`.sim`), and the reference masters they are compared with (:mod:`.bare`).

Every function measures in one run and returns plain figures (microseconds, ratios); nothing
here asserts a target. This package sits on top of the library: only the command line
(``hexa bench``) and ``benchmarks/`` import it.
"""

from __future__ import annotations

from hexa.bench.bus import bench_bus, bus_cpu, hexa_reads, sdk_reads
from hexa.bench.cycle import bench_cycle, control_steps, step_floor_us, swing_servos
from hexa.bench.emulator import pty_emulator
from hexa.bench.measure import Latencies, machine, stolen_s
from hexa.bench.sim import bench_sim

__all__ = [
    "Latencies", "bench_bus", "bench_cycle", "bench_sim", "bus_cpu", "control_steps",
    "hexa_reads", "machine", "pty_emulator", "sdk_reads", "step_floor_us", "stolen_s",
    "swing_servos",
]
