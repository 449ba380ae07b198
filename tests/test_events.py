from __future__ import annotations

import asyncio

import pytest

from hexa.events import (
    Event,
    EventBus,
    EventBusClosed,
    Fault,
    FootStrike,
    LevelingDone,
    PhaseChange,
)


def strike(t: float, leg: str = "lf") -> FootStrike:
    return FootStrike(
        time=t, leg=leg, servo_id=2, position=500.0, expected=520.0, error=20.0, threshold=8.0
    )


async def test_subscribers_get_only_their_types_in_order() -> None:
    bus = EventBus()
    with bus.subscribe(FootStrike) as strikes, bus.subscribe() as everything:
        bus.publish(strike(0.1))
        bus.publish(PhaseChange(time=0.2, leg="lf", phase="stance"))
        bus.publish(strike(0.3, "rm"))
        assert [s.leg for s in strikes.drain()] == ["lf", "rm"]
        assert [e.type_name for e in everything.drain()] == [
            "FootStrike", "PhaseChange", "FootStrike"
        ]
    assert bus.subscribers == 0


async def test_several_types_and_subclass_matching() -> None:
    bus = EventBus()
    sub = bus.subscribe(FootStrike, Fault)
    assert bus.publish(LevelingDone(time=1.0, pose=(0, 0, 0.09, 0, 0, 0))) == 0
    assert bus.publish(Fault(time=1.1, kind="silent", servo_id=5, leg="lm", message="x")) == 1
    assert [e.type_name for e in sub.drain()] == ["Fault"]
    base = bus.subscribe(Event)
    bus.publish(strike(2.0))
    assert len(base) == 1


async def test_closing_the_bus_ends_iteration_after_buffer_drains() -> None:
    bus = EventBus()
    sub = bus.subscribe(FootStrike)
    received: list[float] = []

    async def consume() -> None:
        async for s in sub:
            received.append(s.time)

    task = asyncio.create_task(consume())
    for t in (1.0, 2.0, 3.0):
        bus.publish(strike(t))
    await asyncio.sleep(0)
    bus.publish(strike(4.0))
    bus.close()
    await asyncio.wait_for(task, 1.0)
    assert received == [1.0, 2.0, 3.0, 4.0]
    with pytest.raises(EventBusClosed):
        bus.publish(strike(5.0))
    with pytest.raises(EventBusClosed):
        bus.subscribe()


async def test_closing_a_subscription_wakes_its_reader() -> None:
    bus = EventBus()
    sub = bus.subscribe()
    task = asyncio.create_task(sub.receive())
    await asyncio.sleep(0)
    sub.close()
    with pytest.raises(StopAsyncIteration):
        await task
    assert bus.subscribers == 0
    assert bus.publish(strike(0.0)) == 0


async def test_cancelled_waiter_loses_no_event() -> None:
    bus = EventBus()
    sub = bus.subscribe(FootStrike)
    waiter = asyncio.create_task(sub.receive())
    await asyncio.sleep(0)
    waiter.cancel()
    with pytest.raises(asyncio.CancelledError):
        await waiter
    bus.publish(strike(7.0))
    assert (await sub.receive()).time == 7.0


async def test_publish_never_blocks_and_full_buffer_drops_oldest() -> None:
    bus = EventBus(maxsize=3)
    slow = bus.subscribe(FootStrike)
    roomy = bus.subscribe(FootStrike, maxsize=100)
    for t in range(10):
        bus.publish(strike(float(t)))
    assert [s.time for s in slow.drain()] == [7.0, 8.0, 9.0]
    assert slow.dropped == 7
    assert len(roomy) == 10 and roomy.dropped == 0
    assert bus.published == 10


async def test_events_are_frozen_and_serialise() -> None:
    s = strike(1.5)
    with pytest.raises(AttributeError):
        s.leg = "rr"  # type: ignore[misc]
    d = s.as_dict()
    assert d["type"] == "FootStrike" and d["leg"] == "lf" and d["threshold"] == 8.0
    f = Fault(time=0.0, kind="overload", servo_id=3, leg="lf", message="m", persistent=True)
    assert f.as_dict()["kind"] == "overload"


def test_bad_maxsize() -> None:
    with pytest.raises(ValueError, match="maxsize"):
        EventBus().subscribe(maxsize=0)
