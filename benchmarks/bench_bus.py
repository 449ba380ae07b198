"""READ round trip through hexa vs DynamixelSDK on one port (what ``hexa bench bus`` runs).

Without ``--port`` a wire-timed ``hexa emulate`` pty is started (under SCHED_FIFO where
permitted, see :func:`hexa.bench.emulator.pty_emulator`; ``--normal-emulator`` leaves it normally
scheduled); ``--return-delay`` sets its servos' Return Delay Time first (default: leave the
datasheet's 250 = 500 µs). ``--peer sdk-style`` serves the READs from
``tests/peers/sdk_style_peer.py`` instead: a Protocol 1.0 peer hexa did not write, answering at
once with no wire timing (normally scheduled).

Usage: ``.venv/bin/python benchmarks/bench_bus.py [--port PATH | --peer sdk-style]
[--count 1000] [--return-delay 0] [--bus-wait sleep|spin|hybrid]``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

from hexa.bench import bench_bus, machine, pty_emulator
from hexa.bus import Bus
from hexa.protocol.packet import BROADCAST_ID
from hexa.runtime.realtime import run_realtime
from hexa.transports.serial import SerialTransport


async def _set_return_delay(port: str, value: int) -> None:
    async with Bus(SerialTransport(port)) as bus:
        await bus.write(BROADCAST_ID, "RETURN_DELAY_TIME", value)


PEER = Path(__file__).resolve().parents[1] / "tests" / "peers" / "sdk_style_peer.py"


@contextlib.contextmanager
def sdk_style_peer(ids: int = 18) -> Iterator[str]:
    """``tests/peers/sdk_style_peer.py`` serving servos 1..``ids`` on a fresh pty; its link."""
    with tempfile.TemporaryDirectory(prefix="hexa-peer-") as tmp:
        link = str(Path(tmp) / "link")
        proc = subprocess.Popen([sys.executable, str(PEER), link, str(ids)],
                                stdout=subprocess.PIPE, text=True)
        try:
            assert proc.stdout is not None
            proc.stdout.readline()
            yield link
        finally:
            proc.kill()
            proc.wait()
            if proc.stdout is not None:
                proc.stdout.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--port")
    parser.add_argument("--count", type=int, default=1000)
    parser.add_argument("--return-delay", type=int, default=None)
    parser.add_argument("--normal-emulator", action="store_true")
    parser.add_argument("--peer", choices=["emulate", "sdk-style"], default="emulate")
    parser.add_argument("--bus-wait", choices=["sleep", "spin", "hybrid"], default="sleep")
    args = parser.parse_args()
    with contextlib.ExitStack() as stack:
        if args.port:
            port = args.port
        elif args.peer == "sdk-style":
            port = stack.enter_context(sdk_style_peer())
        else:
            port = stack.enter_context(pty_emulator("1-18", realtime=not args.normal_emulator))
        if args.return_delay is not None:
            run_realtime(_set_return_delay(port, args.return_delay))
        figures = bench_bus(port, count=args.count, wait=args.bus_wait)
        emulator = (getattr(port, "scheduling", "given port") if args.peer == "emulate"
                    else "sdk-style peer, normal")
    print(json.dumps({**figures, "return_delay": args.return_delay, "emulator": emulator,
                      "machine": machine()}))


if __name__ == "__main__":
    main()
