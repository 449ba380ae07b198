"""Where does a 4 ms tick over a serial port overrun? ``hexa run``'s walk against ``hexa emulate
--link PTY --ids 1-18``, in this process, with every tick's transactions stamped.

The master's side is traced: each deadline the control loop computes (an overrun where there
was none left), each write to the port, each chunk the port's reader callback takes, each
garbage collection, each tick's start and end. Each overrun is then put down to the tick before
it and to what in that tick went over its usual length: a late wake-up (the tick started after
its deadline), a reply timeout, a collection, the SYNC WRITE or a READ (which one: first, second
… in the tick), or the host's work after the tick. Prints one JSON object: the counts per
cause, the median of each part of a tick, the worst overruns with their parts, and ``steal_s``
(processor time the hypervisor took meanwhile, as in ``bench_t_con.py``).

Usage: ``.venv/bin/python benchmarks/trace_t_con.py [--config config/sim-rough.yaml]
[--duration 15] [--set realtime.gc=slack ...] [--fifo-emulator] [--worst 10] [--dump FILE]``
(``--dump``: every tick's parts, one JSON line each, its ``start`` on the monotonic clock).
"""

from __future__ import annotations

import argparse
import bisect
import contextlib
import gc
import json
import os
import statistics
import time
from collections import Counter
from collections.abc import Callable
from typing import Any

import yaml

from hexa import clock
from hexa.bench import machine, pty_emulator, stolen_s
from hexa.runtime.robot import Robot
from hexa.runtime.runner import run, session
from hexa.transports.serial import SerialTransport

Event = tuple[float, str, int]
EVENTS: list[Event] = []
"""(monotonic time, kind, detail): ``w`` a write (bytes), ``r`` bytes received, ``g0``/``g1`` a
collection's start and end (generation), ``d`` a deadline (1: slept for, 0: overrun)."""


PERIOD = [0.004]
EVENT_NAMES: list[str] = []
"""The robot's events (type, and phase where it has one), indexed by the ``e`` events."""


def _instrument_transport() -> None:
    """Stamp every write and every received chunk of every SerialTransport."""
    now, add = time.monotonic, EVENTS.append
    write, readable = SerialTransport.write, SerialTransport._on_readable

    def stamped_write(self: SerialTransport, data: bytes) -> None:
        add((now(), "w", len(self._held) + len(data)))
        if len(data) == 8:  # a READ: its servo
            add((now(), "i", data[2]))
        write(self, data)

    def stamped_readable(self: SerialTransport) -> None:
        receiver = self._receiver
        before = len(receiver.buffer) if receiver is not None else 0
        readable(self)
        after = len(receiver.buffer) if receiver is not None else 0
        add((now(), "r", after - before))

    SerialTransport.write = stamped_write  # type: ignore[method-assign]
    SerialTransport._on_readable = stamped_readable  # type: ignore[method-assign]


def _instrument_gc() -> Callable[[], None]:
    now, add = time.monotonic, EVENTS.append

    def on_gc(phase: str, info: dict[str, Any]) -> None:
        add((now(), "g0" if phase == "start" else "g1", int(info["generation"])))

    gc.callbacks.append(on_gc)
    return lambda: gc.callbacks.remove(on_gc)


def _instrument_loop(robot: Robot, ticks: list[tuple[float, float, int, int]]) -> None:
    """Stamp each deadline the loop computes and each tick (start, end, reads, timeouts)."""
    rec = robot.bus._rec

    def on_tick(tick: Any) -> None:
        ticks.append((tick.time, tick.finished, len(tick.positions), rec.timeouts))

    robot.loop.add_listener(on_tick)

    def on_event(event: Any) -> None:
        phase = getattr(event, "phase", None)
        EVENT_NAMES.append(type(event).__name__ + (f":{phase}" if phase else ""))
        EVENTS.append((time.monotonic(), "e", len(EVENT_NAMES) - 1))

    robot.events.add_tap(on_event)


def _instrument_deadlines() -> None:
    """Stamp each deadline a control loop computes (1: one to sleep until, 0: an overrun)."""
    next_deadline, add = clock.Ticker.next_deadline, EVENTS.append

    def stamped(self: clock.Ticker, t: float) -> float | None:
        deadline = next_deadline(self, t)
        add((t, "d", 0 if deadline is None else 1))
        return deadline

    clock.Ticker.next_deadline = stamped  # type: ignore[method-assign]


def analyse(period: float, ticks: list[tuple[float, float, int, int]],
            worst: int, dump: str | None = None) -> dict[str, Any]:
    """Each overrun put down to the parts of the tick before it (see the module)."""
    events = sorted(EVENTS)
    deadlines = [(t, ok) for t, kind, ok in events if kind == "d"]
    gcs: list[tuple[float, float, int]] = []
    opened: float | None = None
    for t, kind, gen in events:
        if kind == "g0":
            opened = t
        elif kind == "g1" and opened is not None:
            gcs.append((opened, t, gen))
            opened = None
    writes = [(t, n) for t, kind, n in events if kind == "w"]
    reads = [(t, n) for t, kind, n in events if kind == "r"]
    ids = [(t, n) for t, kind, n in events if kind == "i"]
    happened = [(t, n) for t, kind, n in events if kind == "e"]
    # each tick's parts: [wake late, write→first reply, each later reply, end of tick → next]
    parts: list[dict[str, Any]] = []
    id_times = [t for t, _ in ids]
    event_times = [t for t, _ in happened]
    wi = ri = 0
    di = 0
    for index, (start, finished, _, timeouts) in enumerate(ticks[:-1]):
        while di < len(deadlines) and deadlines[di][0] <= start:
            di += 1
        while wi < len(writes) and writes[wi][0] < start:
            wi += 1
        while ri < len(reads) and reads[ri][0] < start:
            ri += 1
        tick_writes = []
        while wi < len(writes) and writes[wi][0] <= finished:
            tick_writes.append(writes[wi])
            wi += 1
        read_ids = [n for _, n in ids[bisect.bisect_left(id_times, start):
                                      bisect.bisect_right(id_times, finished)]]
        replies = []
        while ri < len(reads) and reads[ri][0] <= finished:
            replies.append(reads[ri])
            ri += 1
        nxt = deadlines[di] if di < len(deadlines) else None
        until = nxt[0] if nxt else finished
        tick_events = [EVENT_NAMES[n] for _, n in
                       happened[bisect.bisect_left(event_times, start):
                                bisect.bisect_right(event_times, until)]]
        gc_ms = sum(min(b, nxt[0] if nxt else b) - max(a, start) for a, b, _ in gcs
                    if b > start and a < (nxt[0] if nxt else finished)) * 1e3
        gc_gen = max((g for a, b, g in gcs if b > start and a < (nxt[0] if nxt else finished)),
                     default=-1)
        # transactions: from each write to the last chunk before the next write
        txns = []
        for k, (tw, _) in enumerate(tick_writes):
            until = tick_writes[k + 1][0] if k + 1 < len(tick_writes) else finished
            last = [t for t, _ in replies if tw <= t <= until]
            txns.append(((last[-1] if last else until) - tw) * 1e3)
        prev_timeouts = ticks[index - 1][3] if index else timeouts
        parts.append({
            "tick": index, "start": start,
            "late_wake_ms": 0.0,
            "io_ms": (finished - start) * 1e3,
            "host_ms": ((nxt[0] if nxt else finished) - finished) * 1e3,
            "txn_ms": txns, "ids": read_ids, "events": tick_events,
            "timeouts": timeouts - prev_timeouts,
            "gc_ms": gc_ms, "gc_gen": gc_gen,
            "overran": bool(nxt is not None and nxt[1] == 0),
        })
    # the wake-up: how late a tick started after the deadline it slept until (the schedule
    # restarts at an overrun)
    schedule = None
    for k, p in enumerate(parts):
        if k == 0 or parts[k - 1]["overran"]:
            schedule = p["start"]
            p["late_wake_ms"] = 0.0
            continue
        assert schedule is not None
        schedule += period
        p["late_wake_ms"] = (p["start"] - schedule) * 1e3
    usual = {
        "late_wake_ms": statistics.median(p["late_wake_ms"] for p in parts),
        "io_ms": statistics.median(p["io_ms"] for p in parts),
        "host_ms": statistics.median(p["host_ms"] for p in parts),
    }
    by_count: dict[int, list[float]] = {}
    for p in parts:
        for k, ms in enumerate(p["txn_ms"]):
            by_count.setdefault(k, []).append(ms)
    usual_txn = {k: statistics.median(v) for k, v in sorted(by_count.items()) if len(v) > 50}
    causes: Counter[str] = Counter()
    detail = []
    for p in parts:
        if not p["overran"]:
            continue
        excess = {
            "wake-up": p["late_wake_ms"] - usual["late_wake_ms"],
            "host": p["host_ms"] - usual["host_ms"],
        }
        for k, ms in enumerate(p["txn_ms"]):
            excess[f"txn{k}"] = ms - usual_txn.get(k, ms)
        if p["timeouts"]:
            cause = "timeout"
        elif p["gc_ms"] > 0.3 and p["gc_ms"] >= max(excess.values()) * 0.5:
            cause = f"gc{p['gc_gen']}"
        else:
            cause = max(excess, key=lambda key: excess[key])
            if cause == "host" and p["gc_ms"] > 0:
                cause = f"gc{p['gc_gen']}"
        causes[cause] += 1
        over = p["late_wake_ms"] + p["io_ms"] + p["host_ms"] - period * 1e3
        detail.append({"cause": cause, "over_ms": round(over, 3),
                       **{k: (round(v, 3) if isinstance(v, float) else v)
                          for k, v in p.items() if k not in ("start", "overran")},
                       "txn_ms": [round(x, 3) for x in p["txn_ms"]]})
    detail.sort(key=lambda d: -d["over_ms"])
    if dump is not None:  # every tick's parts, its start on the monotonic clock
        with open(dump, "w") as out:
            for p in parts:
                out.write(json.dumps(p) + "\n")
    return {
        "ticks": len(ticks), "overruns": sum(1 for p in parts if p["overran"]),
        "causes": dict(causes.most_common()),
        "usual_ms": {k: round(v, 3) for k, v in usual.items()},
        "usual_txn_ms": {k: round(v, 3) for k, v in usual_txn.items()},
        "gc": dict(Counter(g for _, _, g in gcs)),
        "gc_ms_max": round(max((b - a for a, b, _ in gcs), default=0.0) * 1e3, 3),
        "worst": detail[:worst],
    }


def _overrides(pairs: list[str], duration: float) -> dict[str, Any]:
    out: dict[str, Any] = {"run.duration_s": duration, "run.distance_m": None,
                           "run.gait_cycles": None}
    for pair in pairs:
        key, _, value = pair.partition("=")
        out[key] = yaml.safe_load(value)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--config", default="config/sim-rough.yaml")
    parser.add_argument("--duration", type=float, default=15.0)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--fifo-emulator", action="store_true")
    parser.add_argument("--worst", type=int, default=10)
    parser.add_argument("--dump", metavar="FILE",
                        help="write every tick's parts to FILE (JSON lines, monotonic start)")
    parser.add_argument("--link", help="a running `hexa emulate --link` (else one is started)")
    args = parser.parse_args()
    _instrument_transport()
    _instrument_deadlines()
    ticks: list[tuple[float, float, int, int]] = []

    async def walk(robot: Robot) -> dict[str, Any]:
        _instrument_loop(robot, ticks)
        PERIOD[0] = robot.loop.period_s
        first = len(ticks)
        remove = _instrument_gc()
        try:
            summary = await session(robot)
        finally:
            remove()
        del ticks[:first]
        return summary.as_dict()

    with (contextlib.nullcontext(args.link) if args.link
          else pty_emulator("1-18", realtime=args.fifo_emulator)) as link:
        load0, stolen0 = os.getloadavg()[0], stolen_s()
        summary = run(walk, args.config, port=link,
                      overrides=_overrides(args.set, args.duration))
        load1, stolen1 = os.getloadavg()[0], stolen_s()
    result = analyse(PERIOD[0], ticks, args.worst, args.dump)
    print(json.dumps({"t_con_ms": summary["t_con_ms"], "summary_ticks": summary["ticks"],
                      "summary_overruns": summary["overruns"],
                      "timeouts": summary["bus"]["timeouts"], "set": args.set,
                      **result, "loadavg_1m_before": round(load0, 2),
                      "loadavg_1m_after": round(load1, 2), "steal_s": round(stolen1 - stolen0, 2),
                      "machine": machine()}))


if __name__ == "__main__":
    main()
