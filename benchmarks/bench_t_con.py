"""Is t_con held over a serial port? ``hexa run CONFIG --port PTY --json`` against ``hexa emulate
--link PTY --ids 1-18`` (its default AX-12A dynamics, wire-timed), as a user runs them,
``--rounds`` times.

Prints one JSON line a round: the run's median period (``t_con_ms``), ``ticks``, ``overruns`` and
their share, ``t_con_held`` (median within 2 % of t_con, at most 1 % of the ticks overrun), the
bus's timeouts, the load average before and after, and ``steal_s``: the processor time the
hypervisor took from this virtual machine during the run (``/proc/stat``; a stolen processor
stalls whatever it was running, the servos' replies included). The emulator is normally
scheduled, as ``hexa emulate`` is; ``--fifo-emulator`` puts it under SCHED_FIFO where
permitted (a servo answers on its own processor: its lateness on a loaded machine is then not
counted against the master).

``--return-delay-us N`` walks a copy of the config with ``bus.return_delay_us: N`` (what ``hexa
run`` writes to the servos at start; ``hexa doctor --fix`` sets 0). ``--set KEY=VALUE`` (dotted,
repeatable) walks a copy with those fields set, e.g. the real-time setup (``--set
realtime.priority=50 --set realtime.gc=slack``); with ``--alternate`` each round walks the
config as it is and then that copy, one after the other (before and after in the same minutes;
each line says which: ``variant``).

Usage: ``.venv/bin/python benchmarks/bench_t_con.py [--config config/sim-rough.yaml]
[--duration 30] [--rounds 3] [--fifo-emulator] [--return-delay-us 0] [--set KEY=VALUE ...]
[--alternate]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

from hexa.bench import machine, pty_emulator, stolen_s

HEXA = [sys.executable, "-m", "hexa.cli.main"]


def one_round(config: str, duration: float, fifo: bool) -> dict[str, object]:
    """One ``hexa run`` against a fresh ``hexa emulate``; what its summary says of the period."""
    with pty_emulator("1-18", realtime=fifo) as link:
        load0, steal0 = os.getloadavg()[0], stolen_s()
        run = subprocess.run([*HEXA, "run", config, "--port", link, "--duration",
                              str(duration), "--json"], capture_output=True, text=True,
                             timeout=duration * 4 + 120)
        load1, steal1 = os.getloadavg()[0], stolen_s()
        scheduling = link.scheduling
    if not run.stdout.strip():  # no summary at all (a usage or config error)
        raise SystemExit(f"hexa run failed: {run.stderr.strip().splitlines()[-1:]}")
    s = json.loads(run.stdout.strip().splitlines()[-1])  # a fault still has its summary
    ticks = s["ticks"] or 1
    return {"t_con_ms": s["t_con_ms"], "ticks": s["ticks"], "overruns": s["overruns"],
            "overrun_share": round(s["overruns"] / ticks, 4), "t_con_held": s["t_con_held"],
            "timeouts": s["bus"]["timeouts"], "reason": s["reason"], "message": s["message"],
            "emulator": scheduling,
            "loadavg_1m_before": round(load0, 2), "loadavg_1m_after": round(load1, 2),
            "steal_s": round(steal1 - steal0, 2)}


def with_fields(config: str, fields: dict[str, object], directory: str, name: str) -> str:
    """A copy of ``config`` in ``directory`` (as ``name``) with its files made absolute and the
    dotted ``fields`` set."""
    source = Path(config).resolve()
    data = yaml.safe_load(source.read_text())
    data["robot"] = str(source.parent / data["robot"])
    if (data.get("calibration") or {}).get("file"):
        data["calibration"]["file"] = str(source.parent / data["calibration"]["file"])
    for key, value in fields.items():
        *sections, last = key.split(".")
        section = data
        for part in sections:
            section = section.setdefault(part, {})
        section[last] = value
    path = Path(directory) / name
    path.write_text(yaml.safe_dump(data))
    return str(path)


def parse_fields(pairs: list[str]) -> dict[str, object]:
    """``KEY=VALUE`` pairs (the value as YAML) by key; exits naming a pair without ``=``."""
    fields: dict[str, object] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise SystemExit(f"bench_t_con: --set {pair!r}: expected KEY=VALUE")
        fields[key] = yaml.safe_load(value)
    return fields


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--config", default="config/sim-rough.yaml")
    parser.add_argument("--duration", type=float, default=30.0, help="walking seconds a round")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--fifo-emulator", action="store_true")
    parser.add_argument("--return-delay-us", type=int, default=None)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--alternate", action="store_true",
                        help="each round: the config as it is, then with --set")
    args = parser.parse_args()
    fields = parse_fields(args.set)
    base: dict[str, object] = ({} if args.return_delay_us is None
                               else {"bus.return_delay_us": args.return_delay_us})
    with tempfile.TemporaryDirectory(prefix="hexa-tcon-config-") as tmp:
        name = Path(args.config).name
        variants = [("set", with_fields(args.config, {**base, **fields}, tmp, "set-" + name))]
        if args.alternate:
            variants.insert(0, ("as-is", with_fields(args.config, base, tmp, name)))
        for _ in range(args.rounds):
            for variant, config in variants:
                figures = one_round(config, args.duration, args.fifo_emulator)
                print(json.dumps({**figures, "variant": variant, "config": args.config,
                                  "return_delay_us": args.return_delay_us, "set": fields,
                                  "duration_s": args.duration, "machine": machine()}),
                      flush=True)


if __name__ == "__main__":
    main()
