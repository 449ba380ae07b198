"""Fault × expected behaviour on the bus: the real Bus over loopback to the emulator with
injected faults, in virtual time (hexa.emulator.faults + hexa.faults).

| fault                          | expected                                                  |
|--------------------------------|-----------------------------------------------------------|
| corrupt 2 % + drop 1 %         | every READ succeeds; retries = corrupt + timeouts attempts |
| delay past the timeout         | the retry of the same READ takes the late reply            |
| late reply, another register   | waited out, never taken for the other register            |
| delay past every attempt       | BusTimeout after 3 attempts                               |
| same READ after a lost one     | its own answer, never the late reply (told by its length) |
| delay within the timeout       | every READ succeeds, later by the delay                   |
| silence id@t                   | BusTimeout naming the servo after 3 attempts; others answer |
| overload / overheat id@t       | error byte carries the flag, Torque Limit 0, shaft stops   |
| overload, Shutdown mask 0      | flag reported, torque kept                                |
| raise_on_error + overload      | ServoError naming the servo and OVERLOAD                  |
"""

from __future__ import annotations

import asyncio

import pytest

from hexa.bus import NO_RETRY, Bus, RetryPolicy
from hexa.emulator import ServoChain
from hexa.emulator.faults import ChainFaults, install_faults
from hexa.errors import BusTimeout, ConfigError, ServoError
from hexa.faults import FaultSpec, TimedFault
from hexa.protocol.errors import ErrorFlag
from hexa.sim.virtual_time import run_virtual
from hexa.transports.loopback import LoopbackTransport

IDS = list(range(1, 19))


def faulty_chain(spec: FaultSpec, ids: list[int] = IDS, seed: int = 1) -> tuple[
    ServoChain, ChainFaults
]:
    chain = ServoChain.kinematic(ids)
    return chain, install_faults(chain, spec, seed=seed)


def test_transient_corruption_and_drops_are_retried_and_counted() -> None:
    chain, faults = faulty_chain(FaultSpec(corrupt_rate=0.02, drop_rate=0.01))
    rounds = 120

    async def main() -> tuple[int, Bus]:
        ok = 0
        async with Bus(LoopbackTransport(chain)) as bus:
            for _ in range(rounds):
                for sid in IDS:
                    assert await bus.read(sid, "PRESENT_POSITION") == 512
                    ok += 1
                await asyncio.sleep(0.004)
        return ok, bus

    ok, bus = run_virtual(main())
    stats = bus.stats
    injected = faults.injected
    assert ok == rounds * len(IDS) == stats.transactions
    assert stats.failures == 0
    assert injected["corrupt"] > 20 and injected["drop"] > 10
    assert stats.corrupt > 0 and stats.timeouts > 0
    # every bad reply cost one failed attempt, and each failed attempt was retried
    assert stats.corrupt + stats.timeouts == injected["corrupt"] + injected["drop"]
    assert stats.retries == stats.corrupt + stats.timeouts


def test_same_seed_same_faults() -> None:
    def run(seed: int) -> tuple[int, int, int]:
        chain, _ = faulty_chain(FaultSpec(corrupt_rate=0.05, drop_rate=0.05), [1, 2], seed)

        async def main() -> Bus:
            async with Bus(LoopbackTransport(chain)) as bus:
                for _ in range(200):
                    await bus.read(1 + _ % 2, "PRESENT_POSITION")
            return bus

        s = run_virtual(main()).stats
        return s.corrupt, s.timeouts, s.retries

    assert run(7) == run(7)
    assert run(7) != run(8)


def test_a_reply_delayed_past_its_timeout_is_taken_by_the_retry() -> None:
    chain, _ = faulty_chain(FaultSpec(delay_ms=5.0), [1])  # timeout 3 ms, reply at 5.6 ms

    async def main() -> Bus:
        async with Bus(LoopbackTransport(chain)) as bus:
            assert await bus.read(1, "PRESENT_POSITION") == 512
        return bus

    stats = run_virtual(main()).stats
    assert (stats.timeouts, stats.retries, stats.failures) == (1, 1, 0)


def test_a_reply_delayed_past_every_attempt_is_a_bus_timeout() -> None:
    chain, _ = faulty_chain(FaultSpec(delay_ms=20.0), [1])

    async def main() -> Bus:
        async with Bus(LoopbackTransport(chain)) as bus:
            with pytest.raises(BusTimeout, match="servo 1") as info:
                await bus.read(1, "PRESENT_POSITION")
            assert info.value.attempts == 3
        return bus

    assert run_virtual(main()).stats.timeouts == 3


def test_a_late_reply_is_never_taken_by_the_next_read_of_the_same_register() -> None:
    # servo 1's replies come 5 ms late (timeout 3 ms): the first READ gives up; the servo then
    # moves. The next READ of the same register must answer with the new position, never take
    # the first READ's late reply (the old one) for its own: it asks for one byte more, so the
    # late reply is told apart by its length and discarded
    chain, _ = faulty_chain(FaultSpec(delay_ms=5.0), [1])

    async def walk() -> tuple[int, int, Bus]:
        async with Bus(LoopbackTransport(chain), retry=NO_RETRY) as bus:
            with pytest.raises(BusTimeout):
                await bus.read(1, "PRESENT_POSITION")
            chain.servo(1).set("PRESENT_POSITION", 600)
            bus.retry = RetryPolicy(max_attempts=3)
            value = await bus.read(1, "PRESENT_POSITION")
            again = await bus.read(1, "PRESENT_POSITION")
            return value, again, bus

    value, again, bus = run_virtual(walk())
    assert (value, again) == (600, 600)
    assert bus.stats.failures == 1 and bus.stats.wrong_id == 0


def test_a_late_reply_is_never_taken_for_another_register() -> None:
    # Every reply comes 5 ms late, past the 3 ms timeout. Protocol 1.0 has no sequence
    # numbers: a retry of the same READ may take the late reply (same answer), but a READ of
    # another register must wait out the earlier request's reply, never return it.
    chain, _ = faulty_chain(FaultSpec(delay_ms=5.0), [1])
    chain.servo(1).set("GOAL_POSITION", 300)

    async def main() -> tuple[list[int], int]:
        async with Bus(LoopbackTransport(chain)) as bus:
            values = [await bus.read(1, name)
                      for name in ("PRESENT_POSITION", "GOAL_POSITION", "PRESENT_POSITION")]
            return values, bus.stats.retries

    values, retries = run_virtual(main())
    assert values == [512, 300, 512]
    assert retries == 3


def test_a_small_delay_within_the_timeout_only_slows_the_reply() -> None:
    chain, _ = faulty_chain(FaultSpec(delay_ms=0.5), [1])

    async def main() -> float:
        async with Bus(LoopbackTransport(chain)) as bus:
            loop = asyncio.get_running_loop()
            t0 = loop.time()
            assert await bus.read(1, "MODEL_NUMBER") == 12
            elapsed = loop.time() - t0
        assert bus.stats.timeouts == 0
        return elapsed

    plain = run_virtual(_one_read_time())
    assert run_virtual(main()) == pytest.approx(plain + 0.5e-3)


async def _one_read_time() -> float:
    async with Bus(LoopbackTransport(ServoChain.kinematic([1]))) as bus:
        loop = asyncio.get_running_loop()
        t0 = loop.time()
        await bus.read(1, "MODEL_NUMBER")
        return loop.time() - t0


def test_silenced_servo_times_out_by_name_while_the_others_answer() -> None:
    chain, faults = faulty_chain(FaultSpec(silence=(TimedFault(5, 0.5),)), [1, 5, 9])

    async def main() -> tuple[BusTimeout, float, Bus]:
        loop = asyncio.get_running_loop()
        async with Bus(LoopbackTransport(chain)) as bus:
            while loop.time() < 0.5:
                for sid in (1, 5, 9):
                    await bus.read(sid, "PRESENT_POSITION")
                await asyncio.sleep(0.01)
            t0 = loop.time()
            with pytest.raises(BusTimeout) as info:
                await bus.read(5, "PRESENT_POSITION")
            took = loop.time() - t0
            for sid in (1, 9):
                assert await bus.read(sid, "PRESENT_POSITION") == 512
            assert (await bus.ping(1)).servo_id == 1
            with pytest.raises(BusTimeout):
                await bus.ping(5)
            return info.value, took, bus

    exc, took, bus = run_virtual(main())
    assert exc.servo_id == 5 and exc.attempts == 3 and str(exc).startswith("servo 5:")
    assert took == pytest.approx(3 * bus.timeout_for(8, 5, 2))
    assert bus.stats.failures == 2 and faults.injected["silent"] == 6


@pytest.mark.parametrize(
    ("kind", "flag"), [("overload", ErrorFlag.OVERLOAD), ("overheat", ErrorFlag.OVERHEATING)]
)
def test_alarm_at_its_time_sets_the_flag_and_shuts_torque_off(kind: str, flag: int) -> None:
    onset = (TimedFault(3, 1.0),)
    spec = FaultSpec(overload=onset) if kind == "overload" else FaultSpec(overheat=onset)
    chain, faults = faulty_chain(spec, [2, 3])

    async def main() -> list[tuple[float, int, int, int]]:
        loop = asyncio.get_running_loop()
        seen = []
        async with Bus(LoopbackTransport(chain)) as bus:
            assert await bus.read(3, "SHUTDOWN") == 36
            await bus.write(3, "GOAL_POSITION", 1000)  # a slow sweep across the range
            await bus.write(3, "MOVING_SPEED", 20)
            await bus.write(3, "TORQUE_ENABLE", 1)
            while loop.time() < 2.0:
                limit = await bus.read(3, "TORQUE_LIMIT")
                seen.append((loop.time(), bus.last_error(3), limit,
                             await bus.read(3, "PRESENT_POSITION")))
                assert bus.last_error(2) == 0 or await bus.read(2, "TORQUE_LIMIT") == 1023
                await asyncio.sleep(0.05)
        return seen

    seen = run_virtual(main())
    before = [s for s in seen if s[0] < 1.0]
    after = [s for s in seen if s[0] >= 1.0]
    assert before and after
    assert all(err == 0 and limit == 1023 for _, err, limit, _ in before)
    assert all(err & flag and limit == 0 for _, err, limit, _ in after)
    assert before[-1][3] < before[0][3] + 200 and before[-1][3] > before[0][3]  # it was moving
    assert len({pos for *_, pos in after}) == 1  # and stopped when the torque went off
    assert chain.servo(2).get("TORQUE_LIMIT") == 1023 and chain.servo(2).error_state() == 0
    assert faults.injected[kind] == 1


def test_alarm_outside_the_shutdown_mask_is_reported_but_keeps_torque() -> None:
    chain, _ = faulty_chain(FaultSpec(overload=(TimedFault(1, 0.1),)), [1])

    async def main() -> tuple[int, int]:
        async with Bus(LoopbackTransport(chain)) as bus:
            await bus.write(1, "SHUTDOWN", 0)
            await asyncio.sleep(0.2)
            limit = await bus.read(1, "TORQUE_LIMIT")
            return bus.last_error(1), limit

    assert run_virtual(main()) == (ErrorFlag.OVERLOAD, 1023)


def test_raise_on_error_turns_the_alarm_into_a_servo_error() -> None:
    chain, _ = faulty_chain(FaultSpec(overload=(TimedFault(4, 0.0),)), [4])

    async def main() -> None:
        async with Bus(LoopbackTransport(chain), raise_on_error=True) as bus:
            with pytest.raises(ServoError, match="servo 4: error OVERLOAD") as info:
                await bus.ping(4)
            assert info.value.flags == ("OVERLOAD",)

    run_virtual(main())


def test_a_write_answered_as_the_alarm_rises_carries_the_flag() -> None:
    chain, _ = faulty_chain(FaultSpec(overheat=(TimedFault(1, 0.0),)), [1])

    async def main() -> int:
        async with Bus(LoopbackTransport(chain)) as bus:
            status = await bus.write(1, "LED", 1)
            assert status is not None
            return status.error

    assert run_virtual(main()) == ErrorFlag.OVERHEATING


def test_timed_fault_on_a_servo_not_on_the_chain_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match=r"faults\.silence\[0\]\.id: servo 30"):
        install_faults(ServoChain.kinematic(IDS), FaultSpec(silence=(TimedFault(30, 1.0),)))
