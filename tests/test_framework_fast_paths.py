"""The framework's per-tick fast paths against their general paths: same results, same order.

Each fast path (the virtual-time loop's own iteration, the control loop's inline ticker, the
fused kinematics and joint-table paths, the SYNC WRITE encoder, the reply-less transaction) is
run next to the general code it replaces, and must agree to the bit.
"""

from __future__ import annotations

import asyncio
import itertools

from hypothesis import given, settings
from hypothesis import strategies as st

from hexa.bus import Bus
from hexa.config.robot import RobotDescription
from hexa.emulator import ServoChain
from hexa.runtime.control_loop import ControlLoop
from hexa.runtime.joints import JointTable
from hexa.sim.virtual_time import VirtualTimeLoop
from hexa.transports.loopback import LoopbackTransport

ROBOT = RobotDescription()

# -- the virtual-time loop ------------------------------------------------------------------

Op = tuple[str, int, float]
ops = st.lists(
    st.tuples(
        st.sampled_from(["soon", "later", "cancel", "sleep", "task"]),
        st.integers(0, 7),
        st.sampled_from([0.0, 1e-10, 0.0005, 0.001, 0.004, 0.004 + 1e-10, 0.01]),
    ),
    max_size=40,
)


def _trace(program: list[Op], debug: bool) -> list[tuple[object, ...]]:
    """Run ``program`` on a VirtualTimeLoop (``debug``: asyncio's own call_soon and loop
    iteration) and return what ran when."""
    trace: list[tuple[object, ...]] = []
    steps: list[float] = []
    loop = VirtualTimeLoop(advance=steps.append)
    loop.set_debug(debug)
    loop.slow_callback_duration = 1e9  # no warnings from the debug loop's bookkeeping

    async def sleeper(name: int, dt: float) -> None:
        await asyncio.sleep(dt)
        trace.append(("woke", name, loop.time()))

    async def main() -> None:
        timers: dict[int, asyncio.TimerHandle] = {}
        tasks = []
        for kind, name, dt in program:
            if kind == "soon":
                loop.call_soon(trace.append, ("soon", name, dt))
            elif kind == "later":
                timers[name] = loop.call_later(dt, trace.append, ("later", name, dt))
            elif kind == "cancel" and name in timers:
                timers.pop(name).cancel()
            elif kind == "sleep":
                await asyncio.sleep(dt)
                trace.append(("slept", name, loop.time()))
            elif kind == "task":
                tasks.append(loop.create_task(sleeper(name, dt)))
        await asyncio.gather(*tasks)
        await asyncio.sleep(0.02)

    try:
        loop.run_until_complete(main())
    finally:
        loop.close()
    return [*trace, ("steps", *steps)]


@settings(max_examples=60, deadline=None)
@given(ops)
def test_virtual_loop_iteration_matches_asyncio(program: list[Op]) -> None:
    assert _trace(program, debug=False) == _trace(program, debug=True)


def test_many_cancelled_timers_are_dropped_as_asyncio_does() -> None:
    program: list[Op] = [("later", i % 8, 0.001 * (i % 5)) for i in range(300)]
    program += [("cancel", i, 0.0) for i in range(8)] + [("sleep", 0, 0.004)]
    assert _trace(program, debug=False) == _trace(program, debug=True)


# -- the control loop -------------------------------------------------------------------------


def _tick_times(jump: bool, work: float) -> tuple[list[float], int]:
    """Tick start times of a control loop whose waiter works ``work`` s of virtual time after
    each tick; ``jump=False`` takes the ticker's plain sleeps (no virtual-clock jumps)."""
    chain = ServoChain.kinematic(ROBOT.servo_ids)

    async def main() -> tuple[list[float], int]:
        aio = asyncio.get_running_loop()
        if not jump:
            aio.jump_to = lambda t: False  # type: ignore[attr-defined]
        joints = JointTable(ROBOT)
        stamps = []
        async with Bus(LoopbackTransport(chain)) as bus, ControlLoop(bus, joints, 0.004) as loop:
            with joints.owned("test", [1, 2]):
                for k in range(30):
                    joints.command("test", {1: 500 + k, 2: 600 - k % 3})
                    reads = ROBOT.servo_ids if k % 9 == 5 else [2] if k % 4 == 0 else []
                    tick = await loop.next_tick(read=reads)  # 18 READs overrun the period
                    stamps.append(tick.time)
                    stamps.append(tick.finished)
                    if k % 7 == 3:
                        await asyncio.sleep(work)
            return stamps, loop.overruns

    loop = VirtualTimeLoop()
    try:
        return loop.run_until_complete(main())
    finally:
        loop.close()


def test_control_loop_ticks_at_the_instants_of_plain_sleeps() -> None:
    for work in (0.0, 0.001, 0.0061):
        assert _tick_times(True, work) == _tick_times(False, work)
    stamps, overruns = _tick_times(True, 0.0061)
    assert overruns > 0 and stamps == sorted(stamps)
    assert all(b > a for a, b in itertools.pairwise(stamps[::2]))
