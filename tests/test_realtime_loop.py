"""The realtime loop's selector: epoll for readiness, select(2) for a finite wait; its thread's
timer slack."""

from __future__ import annotations

import asyncio
import os
import selectors
import time
from pathlib import Path

import pytest

from hexa.runtime.realtime import TIMER_SLACK_NS, RealtimeSelector, run_realtime


def test_events_come_back_for_a_finite_zero_and_endless_wait() -> None:
    r, w = os.pipe()
    try:
        with RealtimeSelector() as selector:
            selector.register(r, selectors.EVENT_READ, "pipe")
            assert selector.select(0) == []
            assert selector.select(0.0005) == []  # nothing to read: the wait times out
            t0 = time.monotonic()
            # a long wait: its whole milliseconds in epoll_wait, ending no later than asked
            assert selector.select(0.0025) == []
            assert time.monotonic() - t0 >= 0.0019
            os.write(w, b"x")
            for timeout in (0.0005, 0.0025, 0, None):
                ((key, events),) = selector.select(timeout)
                assert (key.data, events) == ("pipe", selectors.EVENT_READ)
    finally:
        os.close(r)
        os.close(w)


def test_the_loop_fires_sub_millisecond_timers_in_order_and_wakes_on_a_descriptor() -> None:
    async def main() -> list[str]:
        loop = asyncio.get_running_loop()
        order: list[str] = []
        r, w = os.pipe()
        readable: asyncio.Future[bytes] = loop.create_future()

        def on_readable() -> None:
            if not readable.done():
                readable.set_result(os.read(r, 1))

        loop.add_reader(r, on_readable)
        try:
            loop.call_later(0.0003, order.append, "300us")
            loop.call_later(0.0001, order.append, "100us")
            await asyncio.sleep(0.0005)
            loop.call_soon(os.write, w, b"y")
            assert await readable == b"y"
        finally:
            loop.remove_reader(r)
            os.close(r)
            os.close(w)
        return order

    assert run_realtime(main()) == ["100us", "300us"]


def test_a_timer_past_a_millisecond_never_fires_early() -> None:
    # the whole milliseconds in epoll_wait (rounded down), the rest in select
    async def main() -> list[float]:
        loop = asyncio.get_running_loop()
        late = []
        for delay in (0.0027, 0.001, 0.0015, 0.0049):
            t0 = loop.time()
            await asyncio.sleep(delay)
            late.append(loop.time() - t0 - delay)
        return late

    assert all(lateness >= -1e-6 for lateness in run_realtime(main()))


@pytest.mark.skipif(not Path("/proc/self/timerslack_ns").exists(),
                    reason="Linux timer slack")
def test_the_realtime_loop_runs_with_a_tight_timer_slack() -> None:
    async def slack() -> int:
        return int(Path("/proc/self/timerslack_ns").read_text())

    assert run_realtime(slack()) == TIMER_SLACK_NS == 1000
