"""Is t_con held over a serial port? ``hexa run CONFIG --port PTY --json`` against ``hexa emulate
--link PTY --ids 1-18`` (kinematic servos, wire-timed), as a user runs them, ``--rounds`` times.

Prints one JSON line a round: the run's median period (``t_con_ms``), ``ticks``, ``overruns`` and
their share, ``t_con_held`` (median within 2 % of t_con, at most 1 % of the ticks overrun), the
bus's timeouts, and the load average before and after. The emulator is normally scheduled, as
``hexa emulate`` is; ``--fifo-emulator`` puts it under SCHED_FIFO where permitted (a servo
answers on its own processor: its lateness on a loaded machine is then not counted against the
master).

Usage: ``.venv/bin/python benchmarks/bench_t_con.py [--config config/sim-rough.yaml]
[--duration 30] [--rounds 3] [--fifo-emulator]``.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

from hexa.bench import machine
from hexa.bench.emulator import prioritise

HEXA = [sys.executable, "-m", "hexa.cli.main"]


def one_round(config: str, duration: float, fifo: bool) -> dict[str, object]:
    """One ``hexa run`` against a fresh ``hexa emulate``; what its summary says of the period."""
    with tempfile.TemporaryDirectory(prefix="hexa-tcon-") as tmp:
        link = str(Path(tmp) / "link")
        emulator = subprocess.Popen([*HEXA, "emulate", "--link", link, "--ids", "1-18"],
                                    stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        try:
            assert emulator.stdout is not None
            emulator.stdout.readline()
            scheduling = prioritise(emulator.pid) if fifo else "normal"
            load0 = os.getloadavg()[0]
            run = subprocess.run([*HEXA, "run", config, "--port", link, "--duration",
                                  str(duration), "--json"], capture_output=True, text=True,
                                 timeout=duration * 4 + 120)
            load1 = os.getloadavg()[0]
        finally:
            emulator.send_signal(signal.SIGINT)
            try:
                emulator.wait(5)
            except subprocess.TimeoutExpired:
                emulator.kill()
                emulator.wait()
            if emulator.stdout is not None:
                emulator.stdout.close()
    if not run.stdout.strip():  # no summary at all (a usage or config error)
        raise SystemExit(f"hexa run failed: {run.stderr.strip().splitlines()[-1:]}")
    s = json.loads(run.stdout.strip().splitlines()[-1])  # a fault still has its summary
    ticks = s["ticks"] or 1
    return {"t_con_ms": s["t_con_ms"], "ticks": s["ticks"], "overruns": s["overruns"],
            "overrun_share": round(s["overruns"] / ticks, 4), "t_con_held": s["t_con_held"],
            "timeouts": s["bus"]["timeouts"], "reason": s["reason"], "message": s["message"],
            "emulator": scheduling,
            "loadavg_1m_before": round(load0, 2), "loadavg_1m_after": round(load1, 2)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--config", default="config/sim-rough.yaml")
    parser.add_argument("--duration", type=float, default=30.0, help="walking seconds a round")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--fifo-emulator", action="store_true")
    args = parser.parse_args()
    for _ in range(args.rounds):
        figures = one_round(args.config, args.duration, args.fifo_emulator)
        print(json.dumps({**figures, "config": args.config, "duration_s": args.duration,
                          "machine": machine()}), flush=True)


if __name__ == "__main__":
    main()
