"""Does one swing-down step fit in t_con on this bus? The wire-time budget of a step.

A step of the adaptive gait (paper Section 4, "motion gait") is one SYNC WRITE of the swinging
legs' set points followed by the reads of the joints read back, on the half-duplex line. With
one READ each (Protocol 1.0, or ``bus.group_read: single``):

    t_step = wire(SYNC WRITE of n_written servos)
             + (n_reads + other_reads) × (wire(READ request) + return delay + wire(status reply))

where ``other_reads`` are the READs the tick carries for others (the safety watchdog's
liveness batch: :attr:`hexa.runtime.control_loop.ControlLoop.standing_reads`), so the budget
is the one the tick really has on the wire.

With Protocol 2.0 the reads are one transaction: a SYNC READ (one request, then every servo's
status packet, each after its return delay) or a FAST SYNC READ (one request, one return delay,
one status packet carrying every servo's block):

    sync:  wire(SYNC READ request) + n_reads × (return delay + wire(status reply))
    fast:  wire(FAST SYNC READ request) + return delay + wire(1 + n_reads × (data + 4) + 7)

at 10 bits a byte (:func:`hexa.bus.timing.transaction_wire_time`). A step that does not fit in
t_con would silently stretch the control period (the loop counts overruns), so the gait checks
the budget before walking and raises :class:`~hexa.errors.ConfigError` naming ``gait.t_con_ms``
with the smallest period that fits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from hexa.bus.timing import transaction_wire_time
from hexa.errors import ConfigError
from hexa.protocol.codec import PROTOCOL1, Codec
from hexa.protocol.control_table import AX12A
from hexa.protocol.packet import OVERHEAD

GroupRead = Literal["fast", "sync", "single"]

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
    group_s: float | None = None
    """The one SYNC READ / FAST SYNC READ of all ``n_reads`` joints, when the step reads so."""
    group_read: GroupRead = "single"
    other_reads: int = 0
    """READs the tick carries for others (the watchdog's), each a single READ."""

    @property
    def reads_s(self) -> float:
        """The step's reads together."""
        return self.group_s if self.group_s is not None else self.n_reads * self.read_s

    @property
    def total_s(self) -> float:
        return self.write_s + self.reads_s + self.other_reads * self.read_s


def step_budget(
    n_written: int, n_reads: int, baudrate: int, return_delay_s: float, *,
    codec: Codec = PROTOCOL1, group_read: GroupRead = "single", position_bytes: int | None = None,
    other_reads: int = 0,
) -> StepBudget:
    """The wire time of a step writing ``n_written`` set points and reading ``n_reads`` joints
    (``position_bytes`` each; default: the AX-12A's 2 on Protocol 1.0, the X series' 4 on
    2.0), reading them as ``group_read`` says when there are two or more, in a tick that also
    carries ``other_reads`` single READs for others."""
    size = position_bytes or (POSITION_BYTES if codec is PROTOCOL1 else 4)
    if codec is PROTOCOL1 and size == POSITION_BYTES:
        write = transaction_wire_time(sync_write_bytes(n_written), 0, baudrate, 0.0)
        read = transaction_wire_time(READ_REQUEST_BYTES, READ_REPLY_BYTES, baudrate,
                                     return_delay_s)
    else:
        sync = codec.instruction_length(2 * codec.address_bytes + n_written * (1 + size))
        write = transaction_wire_time(sync if n_written else 0, 0, baudrate, 0.0)
        request = codec.instruction_length(2 * codec.address_bytes)
        read = transaction_wire_time(request, codec.status_length(size), baudrate,
                                     return_delay_s)
    group = None if n_reads < 2 or group_read == "single" else group_read
    if group is None:
        return StepBudget(write, read, n_reads, other_reads=other_reads)
    request = codec.instruction_length(2 * codec.address_bytes + n_reads)
    if group == "sync":
        group_s = transaction_wire_time(request, n_reads * codec.status_length(size), baudrate,
                                        n_reads * return_delay_s)
    else:
        reply = codec.status_length(codec.fast_reply_params([size] * n_reads))
        group_s = transaction_wire_time(request, reply, baudrate, return_delay_s)
    return StepBudget(write, read, n_reads, group_s, group, other_reads)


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
    codec: Codec = PROTOCOL1,
    group_read: GroupRead = "single",
    other_reads: int = 0,
) -> StepBudget:
    """Return the step's budget, or raise :class:`ConfigError` (field ``gait.t_con_ms``) with
    the smallest feasible t_con when it does not fit in ``t_con_s`` beside ``other_reads``
    READs the tick carries for others (the watchdog's)."""
    budget = step_budget(n_written, n_reads, baudrate, return_delay_s, codec=codec,
                         group_read=group_read, other_reads=other_reads)
    if budget.total_s > t_con_s + 1e-12:
        reads = (f"{n_reads} READs × {budget.read_s * 1e3:.2f} ms" if budget.group_s is None
                 else f"one {'FAST ' if budget.group_read == 'fast' else ''}SYNC READ of "
                 f"{n_reads} ({budget.group_s * 1e3:.2f} ms)")
        if other_reads:
            reads += f" + {other_reads} watchdog READs × {budget.read_s * 1e3:.2f} ms"
        raise ConfigError(
            f"{t_con_s * 1e3:g} ms is too short for {what}: SYNC WRITE of {n_written} set "
            f"points ({budget.write_s * 1e3:.2f} ms) + {reads} (at {baudrate} bit/s, return delay "
            f"{return_delay_s * 1e6:.0f} µs) = {budget.total_s * 1e3:.2f} ms; the smallest "
            f"feasible t_con is {smallest_t_con_ms(budget):g} ms",
            field="gait.t_con_ms",
        )
    return budget
