"""Does one swing-down step fit in t_con on this bus? The wire-time budget of a step.

A step of the adaptive gait (paper Section 4, "motion gait") is one SYNC WRITE of the swinging
legs' set points followed by one READ per joint read back, sequentially on the half-duplex line:

    t_step = wire(SYNC WRITE of n_written servos)
             + n_reads × (wire(READ request) + return delay + wire(status reply))

at 10 bits a byte (:func:`hexa.bus.timing.transaction_wire_time`). A step that does not fit in
t_con would silently stretch the control period (the loop counts overruns), so the gait checks
the budget before walking and raises :class:`~hexa.errors.ConfigError` naming ``gait.t_con_ms``
with the smallest period that fits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hexa.bus.timing import transaction_wire_time
from hexa.errors import ConfigError
from hexa.protocol.control_table import AX12A
from hexa.protocol.packet import OVERHEAD

POSITION_BYTES = AX12A["GOAL_POSITION"].size
"""Bytes of a set point (GOAL_POSITION) and of a reading (PRESENT_POSITION)."""
READ_REQUEST_BYTES = OVERHEAD + 2
"""A READ instruction: header, id, length, instruction, address, count, checksum."""
READ_REPLY_BYTES = OVERHEAD + POSITION_BYTES
"""Its status packet carrying one position."""


def sync_write_bytes(n_servos: int, data_bytes: int = POSITION_BYTES) -> int:
    """Bytes of a SYNC WRITE of ``data_bytes`` to ``n_servos`` servos (0 when none)."""
    if n_servos <= 0:
        return 0
    return OVERHEAD + 2 + n_servos * (1 + data_bytes)


@dataclass(frozen=True, slots=True)
class StepBudget:
    """The wire time of one control step and its parts [s]."""

    write_s: float
    read_s: float
    """One READ transaction: request, return delay, reply."""
    n_reads: int

    @property
    def total_s(self) -> float:
        return self.write_s + self.n_reads * self.read_s


def step_budget(
    n_written: int, n_reads: int, baudrate: int, return_delay_s: float
) -> StepBudget:
    """The wire time of a step writing ``n_written`` set points and reading ``n_reads`` joints."""
    write = transaction_wire_time(sync_write_bytes(n_written), 0, baudrate, 0.0)
    read = transaction_wire_time(READ_REQUEST_BYTES, READ_REPLY_BYTES, baudrate, return_delay_s)
    return StepBudget(write, read, n_reads)


def smallest_t_con_ms(budget: StepBudget, resolution_ms: float = 0.5) -> float:
    """The smallest t_con [ms], rounded up to ``resolution_ms``, that holds ``budget``."""
    return math.ceil(budget.total_s * 1e3 / resolution_ms - 1e-9) * resolution_ms


def check_t_con(
    t_con_s: float,
    *,
    n_written: int,
    n_reads: int,
    baudrate: int,
    return_delay_s: float,
    what: str = "a swing-down step",
) -> StepBudget:
    """Return the step's budget, or raise :class:`ConfigError` (field ``gait.t_con_ms``) with
    the smallest feasible t_con when it does not fit in ``t_con_s``."""
    budget = step_budget(n_written, n_reads, baudrate, return_delay_s)
    if budget.total_s > t_con_s + 1e-12:
        raise ConfigError(
            f"{t_con_s * 1e3:g} ms is too short for {what}: SYNC WRITE of {n_written} set "
            f"points ({budget.write_s * 1e3:.2f} ms) + {n_reads} READs × "
            f"{budget.read_s * 1e3:.2f} ms (at {baudrate} bit/s, return delay "
            f"{return_delay_s * 1e6:.0f} µs) = {budget.total_s * 1e3:.2f} ms; the smallest "
            f"feasible t_con is {smallest_t_con_ms(budget):g} ms",
            field="gait.t_con_ms",
        )
    return budget
