"""The bus's fast path: a caller on an idle bus runs its transaction in its own task.

Against the emulated chain on the loopback transport, in virtual time: a caller cancelled
mid-transaction leaves the rest to the actor (the reply is still consumed and counted), others
queue behind the caller holding the bus, and the transport guard follows the holder.
"""

from __future__ import annotations

import asyncio

import pytest

from hexa.bus import Bus
from hexa.emulator.chain import ServoChain
from hexa.emulator.servo import EmulatedServo
from hexa.emulator.shaft import KinematicShaft
from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import encode_instruction
from hexa.sim.virtual_time import run_virtual
from hexa.transports.loopback import LoopbackTransport

STATUS_2_BYTES = 8
"""A status packet carrying 2 parameters."""


def _chain() -> ServoChain:
    """Servos 1, 2, 3 at positions 100, 200, 300 (1 Mbaud, datasheet return delay 500 µs)."""
    servos = [EmulatedServo(i, position=100 * i) for i in (1, 2, 3)]
    KinematicShaft(servos)
    return ServoChain(servos, 1_000_000)


def test_a_caller_cancelled_mid_read_leaves_the_rest_to_the_actor() -> None:
    async def main() -> None:
        async with Bus(LoopbackTransport(_chain())) as bus:
            gone = asyncio.create_task(bus.read(1, "PRESENT_POSITION"))
            await asyncio.sleep(100e-6)  # its request is on the wire, the reply not yet back
            gone.cancel()
            assert await bus.read(2, "PRESENT_POSITION") == 200
            with pytest.raises(asyncio.CancelledError):
                await gone
            stats = bus.stats
        # servo 1's reply was waited for and consumed by the actor, not flushed or mistaken
        assert stats.transactions == 2 and stats.failures == 0 and stats.wrong_id == 0
        assert stats.bytes_rx == 2 * STATUS_2_BYTES

    run_virtual(main())


def test_callers_queue_behind_the_one_holding_the_bus_in_order() -> None:
    async def main() -> None:
        transport = LoopbackTransport(_chain())
        written: list[bytes] = []
        write = transport.write

        def recording_write(data: bytes) -> None:
            written.append(bytes(data))
            write(data)

        transport.write = recording_write  # type: ignore[method-assign]
        async with Bus(transport) as bus:
            values = await asyncio.gather(
                *(bus.read(i, "PRESENT_POSITION") for i in (3, 1, 2, 3))
            )
        assert values == [300, 100, 200, 300]
        ids = [packet[2] for packet in written]
        assert ids == [3, 1, 2, 3]
        assert bus.stats.transactions == 4

    run_virtual(main())


def test_the_guard_refuses_other_tasks_while_a_caller_holds_the_bus() -> None:
    async def main() -> None:
        async with Bus(LoopbackTransport(_chain())) as bus:
            holder = asyncio.create_task(bus.read(1, "PRESENT_POSITION"))
            await asyncio.sleep(100e-6)
            with pytest.raises(RuntimeError, match="belongs to its bus actor"):
                bus.transport.write(encode_instruction(2, Instruction.PING))
            assert await holder == 100
            with pytest.raises(RuntimeError, match="belongs to its bus actor"):
                bus.transport.reset_input()  # idle again: the actor owns it, not this task

    run_virtual(main())
