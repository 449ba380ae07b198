from __future__ import annotations

import asyncio
import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexa import clock
from hexa.bus import Bus
from hexa.bus.client import BusOperations
from hexa.config.robot import RobotDescription
from hexa.emulator import ServoChain
from hexa.errors import SafeStop
from hexa.events import EventBus, Fault
from hexa.runtime.control_loop import ControlLoop, Tick
from hexa.runtime.joints import JointOwnershipError, JointTable
from hexa.runtime.realtime import run_realtime
from hexa.runtime.tick_slack import TickSlack
from hexa.sim.virtual_time import VirtualTimeLoop, run_virtual
from hexa.transports.loopback import LoopbackTransport

ROBOT = RobotDescription()


def _chain() -> ServoChain:
    chain = ServoChain.kinematic(ROBOT.servo_ids)
    for servo in chain.servos:
        servo.set("TORQUE_ENABLE", 1)
    return chain


def test_writes_only_changed_set_points_and_reads_the_read_set() -> None:
    chain = _chain()

    async def main() -> list[Tick]:
        joints = JointTable(ROBOT)
        async with Bus(LoopbackTransport(chain)) as bus, ControlLoop(bus, joints, 0.004) as loop:
            with joints.owned("test", [2, 3]):
                joints.command("test", {2: 600, 3: 400})
                first = await loop.next_tick(read=[2])
                second = await loop.next_tick()
                third = await loop.next_tick(read=[3, 2])
                joints.command("test", {2: 600})  # unchanged: not written again
                fourth = await loop.next_tick()
            return [first, second, third, fourth]

    first, second, third, fourth = run_virtual(main())
    assert dict(first.written) == {2: 600, 3: 400}
    assert set(first.positions) == {2}
    assert second.written == {} and second.positions == {}
    assert set(third.positions) == {2, 3}
    assert fourth.written == {}
    assert third.positions[2] > 512  # moving toward 600
    assert [t.index for t in (first, second, third)] == [first.index, first.index + 1,
                                                         first.index + 2]
    assert chain.servo(2).get("GOAL_POSITION") == 600


def test_period_is_kept_and_measured() -> None:
    async def main() -> tuple[list[float], float | None, int]:
        joints = JointTable(ROBOT)
        async with Bus(LoopbackTransport(_chain())) as bus, ControlLoop(bus, joints, 0.004) as loop:
            stamps = []
            for _ in range(10):
                tick = await loop.next_tick(read=[1, 2, 3])
                stamps.append(tick.time)
            return stamps, loop.median_period_s(), loop.overruns

    stamps, median, overruns = run_virtual(main())
    gaps = [round(b - a, 9) for a, b in itertools.pairwise(stamps)]
    assert gaps == [0.004] * 9
    assert median == pytest.approx(0.004)
    assert overruns == 0


def test_too_many_reads_overrun_the_period() -> None:
    async def main() -> tuple[int, float | None]:
        joints = JointTable(ROBOT)
        # 18 sequential READs at the default 500 µs return delay take ≈ 12 ms > 4 ms
        async with Bus(LoopbackTransport(_chain())) as bus, ControlLoop(bus, joints, 0.004) as loop:
            for _ in range(5):
                await loop.next_tick(read=ROBOT.servo_ids)
            return loop.overruns, loop.median_period_s()

    overruns, median = run_virtual(main())
    assert overruns >= 3
    assert median is not None and median > 0.008


def test_cancelled_waiter_does_not_disturb_others() -> None:
    async def main() -> Tick:
        joints = JointTable(ROBOT)
        async with Bus(LoopbackTransport(_chain())) as bus, ControlLoop(bus, joints, 0.004) as loop:
            a = asyncio.create_task(loop.next_tick())
            b = asyncio.create_task(loop.next_tick())
            await asyncio.sleep(0)
            a.cancel()
            return await b

    assert isinstance(run_virtual(main()), Tick)


def test_missing_servo_faults_then_safe_stops() -> None:
    chain = ServoChain.kinematic([i for i in ROBOT.servo_ids if i != 5])

    async def main() -> tuple[list[Fault], BaseException | None]:
        joints = JointTable(ROBOT)
        events = EventBus()
        faults = events.subscribe(Fault)
        loop = ControlLoop(Bus(LoopbackTransport(chain)), joints, 0.004, events=events)
        async with loop.bus:  # type: ignore[attr-defined]
            loop.start()
            with pytest.raises(SafeStop, match="servo 5"):
                for _ in range(10):
                    await loop.next_tick(read=[5])
            with pytest.raises(SafeStop):
                await loop.stop()
        return faults.drain(), loop.failure()

    faults, failure = run_virtual(main())
    assert len(faults) == 5 and faults[-1].persistent and not faults[0].persistent
    assert faults[0].leg == "lm" and faults[0].kind == "timeout"
    assert isinstance(failure, SafeStop)


def test_stop_cancels_waiters_and_leaves_no_task() -> None:
    async def main() -> int:
        joints = JointTable(ROBOT)
        async with Bus(LoopbackTransport(_chain())) as bus:
            loop = ControlLoop(bus, joints, 0.004)
            loop.start()
            waiter = asyncio.create_task(loop.next_tick())
            await asyncio.sleep(0)
            await loop.stop()
            with pytest.raises(asyncio.CancelledError):
                await waiter
            assert not loop.running
        await asyncio.sleep(0)
        return len(asyncio.all_tasks()) - 1

    assert run_virtual(main()) == 0


def test_one_owner_per_joint() -> None:
    joints = JointTable(ROBOT)
    with joints.owned("swing:lf", joints.leg_ids("lf")):
        with pytest.raises(JointOwnershipError, match=r"lf\.coxa \(servo 1\)"):
            joints.claim("leveler", joints.ids)
        with pytest.raises(JointOwnershipError, match="held by swing:lf"):
            joints.command("leveler", {2: 500})
        joints.command_leg("swing:lf", "lf", (500, 501, 502))
    assert joints.owner_of(2) is None
    assert joints.leg_set_points("lf") == (500, 501, 502)
    assert joints.changed() == {1: 500, 2: 501, 3: 502}


def test_next_tick_needs_a_running_loop() -> None:
    async def main() -> None:
        loop = ControlLoop(None, JointTable(ROBOT), 0.004)  # type: ignore[arg-type]
        with pytest.raises(RuntimeError, match="not running"):
            await loop.next_tick()
        assert clock.now() == 0.0

    run_virtual(main())


class _BusWithoutSafety:
    """A duck-typed bus with reads and writes but no ``last_error``: what the watchdog judges."""

    async def read(self, servo_id: int, register: object) -> int:
        return 512


def test_a_bus_without_the_safety_interface_fails_at_start() -> None:
    async def main() -> None:
        loop = ControlLoop(_BusWithoutSafety(), JointTable(ROBOT), 0.004)  # type: ignore[arg-type]
        with pytest.raises(TypeError, match=r"last_error.*_BusWithoutSafety"):
            loop.start()

    run_virtual(main())


def test_last_error_is_part_of_the_abstract_bus() -> None:
    assert "last_error" in BusOperations.__abstractmethods__


# -- the joint table --------------------------------------------------------------------------

OWNERS = ["a", "b", "leveler"]
ids_ = st.lists(st.sampled_from(ROBOT.servo_ids), min_size=1, max_size=6, unique=True)
table_ops = st.lists(
    st.tuples(st.sampled_from(["claim", "release", "release_all", "command", "leg"]),
              st.sampled_from(OWNERS), ids_, st.sampled_from([leg.name for leg in ROBOT.legs])),
    max_size=30,
)


@settings(max_examples=150, deadline=None)
@given(table_ops)
def test_commands_are_refused_exactly_when_a_row_has_another_owner(
    program: list[tuple[str, str, list[int], str]],
) -> None:
    """The owners' held sets (one subset test a command) agree with the rows' owners."""
    joints = JointTable(ROBOT)
    for step, (kind, owner, ids, leg) in enumerate(program):
        if kind == "claim":
            try:
                joints.claim(owner, ids)
            except JointOwnershipError:
                assert any(joints.owner_of(i) not in (None, owner) for i in ids)
        elif kind == "release":
            joints.release(owner, ids)
        elif kind == "release_all":
            joints.release(owner)
        else:
            targets = list(joints.leg_ids(leg)) if kind == "leg" else ids
            refused = any(joints.owner_of(i) != owner for i in targets)
            before = [joints.set_point(i) for i in ROBOT.servo_ids]
            values = [100 + step + k for k in range(len(targets))]
            try:
                if kind == "leg":
                    joints.command_leg(owner, leg, (values[0], values[1], values[2]))
                else:
                    joints.command(owner, dict(zip(ids, values, strict=True)))
            except JointOwnershipError:
                assert refused
                assert [joints.set_point(i) for i in ROBOT.servo_ids] == before
            else:
                assert not refused
                assert [joints.set_point(i) for i in targets] == values


def test_changed_and_mark_written_follow_the_rows() -> None:
    joints = JointTable(ROBOT)
    with joints.owned("x", joints.ids):
        joints.command("x", {7: 300, 2: 400, 1: 500})
        assert list(joints.changed().items()) == [(1, 500), (2, 400), (7, 300)]  # table order
        joints.mark_written({1: 500, 2: 400})
        assert joints.changed() == {7: 300}
        joints.command_leg("x", "lf", (500, 401, 0))
        assert joints.changed() == {2: 401, 3: 0, 7: 300}
        joints.forget_written()
        assert joints.changed() == {1: 500, 2: 401, 3: 0, 7: 300}



def test_the_owners_version_moves_with_every_change_of_owner() -> None:
    joints = JointTable(ROBOT)
    seen = [joints.owners_version]
    joints.claim("swing:lf", joints.leg_ids("lf"))
    seen.append(joints.owners_version)
    with pytest.raises(JointOwnershipError):
        joints.claim("leveler", joints.ids)  # refused: nothing changed
    seen.append(joints.owners_version)
    joints.release("leveler")  # holds nothing: nothing changed
    seen.append(joints.owners_version)
    joints.release("swing:lf")
    seen.append(joints.owners_version)
    assert seen[1] > seen[0] and seen[2] == seen[3] == seen[1] and seen[4] > seen[3]


# -- the inline ticker and tick futures, against plain sleeps --------------------------------------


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


def test_a_cancelled_tick_future_disturbs_no_other_waiter() -> None:
    """GaitContext.tick hands out the loop's tick future itself (no next_tick coroutine):
    cancelling the task awaiting one leaves the others and the next ticks alone."""

    async def main() -> tuple[int, int, int]:
        joints = JointTable(ROBOT)
        async with Bus(LoopbackTransport(ServoChain.kinematic(ROBOT.servo_ids))) as bus:
            loop = ControlLoop(bus, joints, 0.004)
            with pytest.raises(RuntimeError, match="not running"):
                loop.tick_future()
            async with loop:

                async def wait() -> Tick:
                    return await loop.tick_future(read=[2])

                a, b = asyncio.create_task(wait()), asyncio.create_task(wait())
                await asyncio.sleep(0)
                a.cancel()
                tick = await b
                with pytest.raises(asyncio.CancelledError):
                    await a
                later = await loop.next_tick()
                return tick.index, len(tick.positions), later.index

    index, read, later = run_virtual(main())
    assert read == 1 and later == index + 1



def test_a_published_tick_is_a_frozen_tick() -> None:
    async def main() -> Tick:
        joints = JointTable(ROBOT)
        chain = ServoChain.kinematic(ROBOT.servo_ids)
        async with Bus(LoopbackTransport(chain)) as bus, ControlLoop(bus, joints, 0.004) as loop:
            with joints.owned("test", [1]):
                joints.command("test", {1: 500})
                return await loop.next_tick(read=[2])

    tick = run_virtual(main())
    assert type(tick) is Tick and tick.written == {1: 500} and set(tick.positions) == {2}
    assert tick == Tick(tick.index, tick.time, tick.written, tick.positions, tick.finished,
                        written_at=tick.written_at, read_at=tick.read_at)
    assert tick.written_at is not None and set(tick.read_at) == {2}
    with pytest.raises(AttributeError):
        tick.index = 8  # type: ignore[misc]


def test_spare_reads_fill_the_room_a_tick_has_and_never_overrun_it() -> None:
    # at the default 500 µs return delay a READ takes 0.66 ms on the wire: a 2 ms tick holds
    # three; asked for two and four spare, it reads the two and as many spare as fit (the
    # loop times its READs from the first one on)
    async def main() -> tuple[list[Tick], int, int]:
        joints = JointTable(ROBOT)
        async with Bus(LoopbackTransport(_chain())) as bus, ControlLoop(bus, joints, 0.002) as loop:
            ticks = [await loop.next_tick(read=[1, 2], spare=[3, 4, 5, 6]) for _ in range(20)]
            return ticks, loop.overruns, loop.spare_skipped

    ticks, overruns, skipped = run_virtual(main())
    assert overruns == 0
    for tick in ticks:
        assert list(tick.positions) == [1, 2, 3]
    assert skipped == 3 * 20


def test_spare_reads_leave_the_slack_s_reserve_free() -> None:
    # on a wall clock (the twin has no slack), a reserve of the whole period
    # (realtime.spare_reserve_us) leaves no room for any spare READ once READs are timed, and
    # never drops a READ the tick asked for (nothing here is timed)
    async def main() -> list[Tick]:
        joints = JointTable(ROBOT)
        async with (Bus(LoopbackTransport(_chain())) as bus,
                    ControlLoop(bus, joints, 0.004, slack=TickSlack(reserve_s=0.004)) as loop):
            return [await loop.next_tick(read=[1, 2], spare=[3, 4]) for _ in range(5)]

    ticks = run_realtime(main())
    assert all(list(tick.positions) == [1, 2] for tick in ticks[1:])  # the first: untimed
    with pytest.raises(ValueError, match="spare reserve"):
        TickSlack(reserve_s=-1e-6)


def test_spare_reads_are_all_made_where_the_tick_has_room() -> None:
    async def main() -> list[Tick]:
        joints = JointTable(ROBOT)
        async with Bus(LoopbackTransport(_chain())) as bus, ControlLoop(bus, joints, 0.004) as loop:
            return [await loop.next_tick(read=[7], spare=[1, 7, 12]) for _ in range(10)]

    for tick in run_virtual(main()):
        assert list(tick.positions) == [1, 7, 12]  # one READ of 7, ascending ids
        assert tick.finished - tick.time < 0.004
