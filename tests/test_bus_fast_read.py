"""``Bus.read``'s one-coroutine READ (``hexa.bus.fast_read``) against the general path
(``BusOperations.read`` → ``read_bytes`` → ``transact`` → ``_execute``): the same values,
errors, instants, counters and error bytes, with corrupt, lost, late and overloaded replies,
a caller cancelled mid-way, and callers queued behind each other."""

from __future__ import annotations

import asyncio

import pytest

from hexa.bus import Bus
from hexa.bus.client import BusOperations
from hexa.bus.retry import NO_RETRY, RetryPolicy
from hexa.emulator import ServoChain
from hexa.emulator.faults import install_faults
from hexa.faults import FaultSpec, TimedFault
from hexa.protocol.control_table import AX12A
from hexa.sim.virtual_time import run_virtual
from hexa.transports.loopback import LoopbackTransport

IDS = [1, 2, 3, 4]
Trace = list[tuple[object, ...]]


async def _read(bus: Bus, fast: bool, sid: int, reg: object, raise_on_error: bool | None) -> int:
    if fast:
        return await bus.read(sid, reg, raise_on_error=raise_on_error)  # type: ignore[arg-type]
    return await BusOperations.read(bus, sid, reg, raise_on_error=raise_on_error)  # type: ignore[arg-type]


def _stats(bus: Bus) -> tuple[object, ...]:
    s = bus.stats
    lat = s.latency
    return (s.transactions, s.bytes_tx, s.bytes_rx, s.timeouts, s.corrupt, s.retries,
            s.failures, s.servo_errors, s.wrong_id, lat.counts, lat.count, lat.total_s,
            lat.min_s, lat.max_s, {i: bus.last_error(i) for i in IDS})


class QueueingLoopback(LoopbackTransport):
    """A loopback that queues writes like a UART: a READ after a SYNC WRITE goes on the wire
    when the SYNC WRITE's bytes are out."""

    queues_writes = True


def _faulty_reads(
    fast: bool, spec: FaultSpec, raise_on_error: bool, queued: bool = False,
    retry: RetryPolicy | None = None,
) -> Trace:
    """200 READs of Present Position (and a few of other registers) through ``spec``'s
    faults (``queued``: a SYNC WRITE before every third, on a transport that queues writes):
    what each gave or raised, and when."""
    chain = ServoChain.kinematic(IDS)
    install_faults(chain, spec, seed=7)
    transport = (QueueingLoopback if queued else LoopbackTransport)(chain)

    async def main() -> Trace:
        loop = asyncio.get_running_loop()
        trace: Trace = []
        async with Bus(transport, raise_on_error=raise_on_error, retry=retry) as bus:
            regs = [AX12A["PRESENT_POSITION"], AX12A["PRESENT_TEMPERATURE"], "present_load"]
            for i in range(200):
                # two READs of each servo in turn, the second mostly of another register (a
                # different request, which waits out a late reply to the first)
                sid, reg = IDS[(i // 2) % 4], regs[(i // 2) % 3] if i % 2 else regs[0]
                if queued and not i % 3:
                    await bus.sync_write("GOAL_POSITION", {1: 500 + i, 3: 600 - i})
                try:
                    value: object = await _read(bus, fast, sid, reg, None)
                except Exception as exc:
                    value = (type(exc).__name__, str(exc))
                trace.append((i, value, loop.time(), bus.last_error(sid)))
            trace.append(_stats(bus))
        return trace

    return run_virtual(main())


@pytest.mark.parametrize("raise_on_error", [False, True])
@pytest.mark.parametrize(
    "spec",
    [
        FaultSpec(),
        FaultSpec(corrupt_rate=0.08, drop_rate=0.05),
        FaultSpec(corrupt_rate=0.02, drop_rate=0.02, delay_ms=1.5),
        FaultSpec(drop_rate=0.5),
        FaultSpec(overload=(TimedFault(2, 0.01),), corrupt_rate=0.03),
    ],
)
def test_the_fast_read_gives_what_the_general_path_gives(
    spec: FaultSpec, raise_on_error: bool
) -> None:
    general = _faulty_reads(False, spec, raise_on_error)
    assert len(general) == 201
    assert _faulty_reads(True, spec, raise_on_error) == general


@pytest.mark.parametrize("queued", [False, True])
@pytest.mark.parametrize("retry", [None, NO_RETRY])
def test_the_fast_read_after_queued_writes_and_without_retries_is_the_general_one(
    queued: bool, retry: RetryPolicy | None
) -> None:
    spec = FaultSpec(corrupt_rate=0.05, drop_rate=0.1, delay_ms=0.4)
    general = _faulty_reads(False, spec, False, queued, retry)
    assert _faulty_reads(True, spec, False, queued, retry) == general


def _cancelled_and_queued(fast: bool) -> Trace:
    """A READ cancelled while its reply crosses the line, then two callers at once (the
    second queues behind the first), then a READ of a servo whose reply was lost."""
    chain = ServoChain.kinematic(IDS)
    install_faults(chain, FaultSpec(silence=(TimedFault(4, 0.0),)), seed=3)

    async def main() -> Trace:
        loop = asyncio.get_running_loop()
        trace: Trace = []
        async with Bus(LoopbackTransport(chain)) as bus:
            reader = asyncio.create_task(_read(bus, fast, 1, AX12A["PRESENT_POSITION"], None))
            await asyncio.sleep(5e-6)
            reader.cancel()
            with pytest.raises(asyncio.CancelledError):
                await reader
            both = await asyncio.gather(
                _read(bus, fast, 2, AX12A["PRESENT_POSITION"], None),
                _read(bus, fast, 3, AX12A["MODEL_NUMBER"], None),
            )
            trace.append((both, loop.time()))
            for sid in (4, 1):
                try:
                    trace.append((await _read(bus, fast, sid, AX12A["ID"], None), loop.time()))
                except Exception as exc:
                    trace.append((type(exc).__name__, str(exc), loop.time()))
            trace.append(_stats(bus))
        return trace

    return run_virtual(main())


def test_a_cancelled_or_queued_fast_read_is_the_general_one() -> None:
    general = _cancelled_and_queued(False)
    assert general[0][0] == [_position(2), 12] and general[1][0] == "BusTimeout"
    assert _cancelled_and_queued(True) == general


def _position(sid: int) -> int:
    """Present Position of a fresh kinematic servo ``sid``."""
    chain = ServoChain.kinematic([sid])

    async def main() -> int:
        async with Bus(LoopbackTransport(chain)) as bus:
            return await BusOperations.read(bus, sid, "PRESENT_POSITION")

    return run_virtual(main())
