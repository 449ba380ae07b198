"""How long ``hexa experiment table1 --runs 2 --jobs 2`` takes (the budget: 5 minutes on 2 cores).

Runs exactly that command in a subprocess (into a temporary folder unless ``--out``), prints
its wall time, the CPUs this machine has and the table it wrote, and exits 1 over the budget.
Extra arguments after ``--`` go to the command (e.g. ``-- --executor dask``).

Usage: ``.venv/bin/python benchmarks/bench_table1.py [--runs 2] [--jobs 2] [--out DIR]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BUDGET_S = 300.0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", help="keep the results here (default: a temporary folder)")
    parser.add_argument("extra", nargs="*", help="more options for hexa experiment (after --)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.out or tmp)
        command = [sys.executable, "-m", "hexa.cli.main", "experiment", "table1", "--out",
                   str(out), "--runs", str(args.runs), "--jobs", str(args.jobs), *args.extra]
        start = time.monotonic()
        done = subprocess.run(command, check=False)
        wall = time.monotonic() - start
        if done.returncode != 0:
            print(f"bench_table1: the command failed ({done.returncode})", file=sys.stderr)
            return done.returncode
        doc = json.loads((out / "table1.json").read_text())
    cpus = os.cpu_count()
    print(f"table1 --runs {args.runs} --jobs {args.jobs}: {wall:.1f} s wall on {cpus} CPUs "
          f"(budget {BUDGET_S:.0f} s: {'ok' if wall <= BUDGET_S else 'OVER'})")
    for cell in doc["cells"]:
        t = cell["traverse_time_s"]
        v = cell["velocity_m_s"]
        print(f"  t_con {cell['t_con_ms']:>2} ms  t_des {cell['t_des_s']:.1f} s  "
              f"traverse {'-' if t is None else f'{t:6.1f} s'}  "
              f"velocity {'-' if v is None else f'{100 * v:4.2f} cm/s'}  "
              f"fell {cell['fell']}/{cell['runs']}  incomplete {cell['incomplete']}")
    speedup = doc.get("speedup")
    print(f"  speed-up (48 ms, 1 s) → (4 ms, 0.5 s): "
          f"{'-' if speedup is None else f'{speedup:.2f}x'}")
    return 0 if wall <= BUDGET_S else 1


if __name__ == "__main__":
    sys.exit(main())
