"""The bus's short path for the usual reply, and its cached reply timeouts, on the emulated
chain in virtual time: whatever path a reply takes, the caller gets the same answer."""

from __future__ import annotations

import pytest

from hexa.bus import Bus, Timing
from hexa.emulator.chain import ServoChain
from hexa.sim.virtual_time import run_virtual
from hexa.transports.loopback import LoopbackTransport

GOAL = 30


def test_a_reply_whose_parameters_look_like_a_header_is_still_taken() -> None:
    """``FF FF`` inside the parameters: the incremental parser decides, and the answer is
    the same as for any other reply."""

    async def main() -> None:
        chain = ServoChain.kinematic([1, 2])
        chain.servo(2).memory[GOAL : GOAL + 4] = b"\xff\xff\xff\x03"
        async with Bus(LoopbackTransport(chain)) as bus:
            assert await bus.read_bytes(2, GOAL, 4) == b"\xff\xff\xff\x03"
            assert await bus.read_bytes(2, GOAL + 2, 2) == b"\xff\x03"
            assert await bus.read_bytes(1, GOAL, 2) == bytes(chain.servo(1).memory[GOAL : GOAL + 2])
            assert (bus.stats.corrupt, bus.stats.timeouts, bus.stats.transactions) == (0, 0, 3)
            assert bus.stats.bytes_rx == (6 + 4) + (6 + 2) + (6 + 2)

    run_virtual(main())


def test_repeated_reads_reuse_nothing_that_changed() -> None:
    """The cached request and timeout follow the servo's id, address and count, its return
    delay and the bus's timing."""

    async def main() -> None:
        chain = ServoChain.kinematic([1, 2])
        async with Bus(LoopbackTransport(chain)) as bus:
            first = bus.timeout_for(8, 1, 2)
            assert bus.timeout_for(8, 1, 2) == first
            bus.set_return_delay(1, 0.0)
            assert bus.timeout_for(8, 1, 2) == pytest.approx(first - 1.5 * 500e-6)
            bus.timing = Timing(margin_s=0.0, margin_factor=0.0)
            assert bus.timeout_for(8, 1, 2) == pytest.approx(160e-6)
            assert bus.timeout_for(8, 2, 2) == pytest.approx(660e-6)  # 2 keeps its 500 µs
            bus.timing = Timing()
            bus.set_return_delay(1, 500e-6)  # what the emulated servo really waits
            assert bus.timeout_for(8, 1, 2) == first
            for servo_id in (1, 2, 1):
                assert await bus.read(servo_id, "ID") == servo_id
            with pytest.raises(ValueError, match="out of range"):
                await bus.read_bytes(1, 0xFF, 2)

    run_virtual(main())
