"""Why a spinning master can lose on a pty: where a READ's round trip goes, master by master.

A timestamping peer in its own process answers every 8-byte READ on a pty after ``--delay``
seconds (sleeping, then spinning its last 150 µs, as ``hexa emulate`` does) and notes, on the
machine's monotonic clock, when each request arrived and when its reply was written. The master
notes when it wrote each request and when the whole reply was in. So each round trip splits into
request → peer (the pty's delivery of the request), the peer's own time, and reply → master (the
pty's delivery of the reply and the master's wake-up). Masters: ``sleep`` (the least asyncio
master: a reader callback, a future and a timer a READ) and ``spin`` (polling the port with a
non-blocking ``os.read`` without sleeping), one after the other for each delay, ``--reads``
READs each with 0.3 ms between them.

Usage: ``.venv/bin/python benchmarks/bench_reply_delivery.py [--delays 0,0.0003,0.00066]
[--reads 400] [--normal-peer]``.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from hexa.bench import machine
from hexa.bench.bare import AsyncPort, open_raw
from hexa.bench.emulator import prioritise
from hexa.runtime.realtime import run_realtime

REQUEST = bytes((0xFF, 0xFF, 1, 4, 2, 36, 2, 0xD2))  # READ of servo 1's Present Position
REPLY = bytes((0xFF, 0xFF, 1, 4, 0, 0, 2, 0xF8))
PEER = '''
import json, os, select, signal, sys, time, tty
link, out, delay = sys.argv[1], sys.argv[2], float(sys.argv[3])
master, slave = os.openpty(); tty.setraw(slave); os.symlink(os.ttyname(slave), link)
print(link, flush=True)
notes = []
def dump(*_):
    with open(out, "w") as f:
        json.dump(notes, f)
    os._exit(0)
signal.signal(signal.SIGTERM, dump)
poller = select.poll(); poller.register(master, select.POLLIN)
got = b""
while True:
    poller.poll()
    arrived = time.perf_counter()
    got += os.read(master, 256)
    if len(got) < 8:
        continue
    got = b""
    due = arrived + delay
    while (left := due - time.perf_counter()) > 0:
        if left > 150e-6:
            time.sleep(left - 150e-6)
    os.write(master, REPLY)
    notes.append((arrived, time.perf_counter()))
'''.replace("REPLY", repr(REPLY))
GAP_S = 0.0003


def spin_master(port: str, n: int) -> list[tuple[float, float]]:
    fd = open_raw(port, 1_000_000)
    out = []
    try:
        for _ in range(n):
            t0 = time.perf_counter()
            os.write(fd, REQUEST)
            got = b""
            while len(got) < len(REPLY):
                with contextlib.suppress(BlockingIOError):
                    got += os.read(fd, 64)
            out.append((t0, time.perf_counter()))
            time.sleep(GAP_S)
    finally:
        os.close(fd)
    return out


async def sleep_master(port: str, n: int) -> list[tuple[float, float]]:
    link = AsyncPort(port, 1_000_000)
    out = []
    try:
        for _ in range(n):
            t0 = time.perf_counter()
            await link.request(REQUEST)
            out.append((t0, time.perf_counter()))
            await asyncio.sleep(GAP_S)
    finally:
        link.close()
    return out


def measure(master: str, delay: float, n: int, fifo: bool) -> dict[str, object]:
    with tempfile.TemporaryDirectory(prefix="hexa-delivery-") as tmp:
        link, notes = str(Path(tmp) / "link"), Path(tmp) / "notes.json"
        peer = subprocess.Popen([sys.executable, "-c", PEER, link, str(notes), str(delay)],
                                stdout=subprocess.PIPE, text=True)
        assert peer.stdout is not None
        peer.stdout.readline()
        scheduling = prioritise(peer.pid) if fifo else "normal"
        try:
            ours = (spin_master(link, n) if master == "spin"
                    else run_realtime(sleep_master(link, n)))
        finally:
            peer.send_signal(signal.SIGTERM)
            peer.wait()
            peer.stdout.close()
        theirs = json.loads(notes.read_text())
    ours, theirs = ours[20:], theirs[20:]  # warm-up
    pairs = list(zip(ours, theirs, strict=True))

    def median(xs: list[float]) -> float:
        return round(statistics.median(xs) * 1e6, 1)

    return {
        "master": master, "delay_us": round(delay * 1e6), "peer": scheduling,
        "round_trip_us": median([t1 - t0 for t0, t1 in ours]),
        "request_to_peer_us": median([a - t0 for (t0, _), (a, _) in pairs]),
        "peer_us": median([w - a for a, w in theirs]),
        "reply_to_master_us": median([t1 - w for (_, t1), (_, w) in pairs]),
        "loadavg_1m": round(os.getloadavg()[0], 2),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--delays", default="0,0.0003,0.00066",
                        help="peer's answer delays [s], comma-separated (0.00066: a READ's "
                             "wire time at the AX-12A's default 500 µs return delay)")
    parser.add_argument("--reads", type=int, default=400)
    parser.add_argument("--normal-peer", action="store_true",
                        help="leave the peer normally scheduled (default: SCHED_FIFO where "
                             "permitted, like the benchmarks' emulator)")
    args = parser.parse_args()
    for delay in (float(d) for d in args.delays.split(",")):
        for master in ("sleep", "spin"):
            figures = measure(master, delay, args.reads, not args.normal_peer)
            print(json.dumps({**figures, "machine": machine()}), flush=True)


if __name__ == "__main__":
    main()
