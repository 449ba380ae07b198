"""How long the whole reproduction takes, and how it scales with workers.

Runs ``hexa experiment all --out DIR`` (the paper's 10 traversals per Table 1 cell) once per
executor setting, one after the other in this one run — ``--jobs 1`` (inline), ``--jobs 2``
(the process pool) and ``--executor dask --scheduler ADDR`` against a Dask LocalCluster this
script starts on 127.0.0.1 (``--dask-workers`` single-threaded worker processes) — and prints,
for each: the wall time, the CPU time its processes used (this process's children, the Dask
workers included), the machine's 1-minute load average before and after, and when each
experiment's JSON was written. Every setting must write the same five JSON files byte for byte
(and the same as ``--reference DIR`` when given); the script says so and exits 1 if not.

``--each`` runs every experiment alone, inline, instead: the CPU time of each (which experiment
the reproduction spends its time in).

Usage::

    .venv/bin/python benchmarks/bench_experiments.py [--settings 1,2,dask] [--runs N]
        [--dask-workers 2] [--reference DIR] [--keep DIR] [--json]
    .venv/bin/python benchmarks/bench_experiments.py --each [--runs N]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

EXPERIMENTS = ("fig3", "fig4", "fig5", "table1", "sweep")
BUDGET_S = 60.0
"""The target for ``--jobs 2`` on 2 cores (issue 19)."""


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _load() -> float:
    return os.getloadavg()[0]


def _run(command: list[str]) -> tuple[float, float, dict[str, float], str]:
    """Wall time, children's CPU time, per-experiment "written after" times, stderr."""
    cpu0, start = _children_cpu(), time.monotonic()
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    wall, cpu = time.monotonic() - start, _children_cpu() - cpu0
    if done.returncode != 0:
        sys.stderr.write(done.stderr)
        raise SystemExit(f"bench_experiments: {' '.join(command)} failed ({done.returncode})")
    written = {m[0]: float(m[1]) for m in re.findall(
        r"hexa experiment (\w+): written after ([0-9.]+) s", done.stderr)}
    return wall, cpu, written, done.stderr


def _command(out: Path, runs: int | None, *extra: str) -> list[str]:
    command = [sys.executable, "-m", "hexa.cli.main", "experiment", "all", "--out", str(out),
               "--no-plots", *extra]
    return command if runs is None else [*command, "--runs", str(runs)]


def _same(a: Path, b: Path) -> list[str]:
    """The experiments whose JSON differs between folders ``a`` and ``b``."""
    return [n for n in EXPERIMENTS
            if (a / f"{n}.json").read_bytes() != (b / f"{n}.json").read_bytes()]


def _dask_cluster(workers: int) -> Any:
    import distributed

    dd: Any = distributed  # untyped
    return dd.LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None,
    )


def settings_run(args: argparse.Namespace, root: Path) -> dict[str, Any]:
    rows: list[dict[str, Any]] = []
    folders: list[Path] = []
    for setting in args.settings.split(","):
        out = root / setting
        cluster = None
        cpu0 = _children_cpu()
        if setting == "dask":
            cluster = _dask_cluster(args.dask_workers)
            extra = ["--executor", "dask", "--scheduler", str(cluster.scheduler_address)]
            label = f"dask LocalCluster, {args.dask_workers} workers (--scheduler)"
        else:
            extra = ["--jobs", setting]
            label = f"--jobs {setting}"
        load0 = _load()
        try:
            wall, cpu, written, _ = _run(_command(out, args.runs, *extra))
        finally:
            if cluster is not None:
                cluster.close()
        if cluster is not None:  # the workers' CPU counts once they have exited
            cpu = _children_cpu() - cpu0
        rows.append({"setting": setting, "label": label, "wall_s": round(wall, 1),
                     "cpu_s": round(cpu, 1), "loadavg_1m": [round(load0, 2), round(_load(), 2)],
                     "written_after_s": written})
        folders.append(out)
    differ = sorted({n for f in folders[1:] for n in _same(folders[0], f)})
    if args.reference:
        differ = sorted(set(differ) | set(_same(Path(args.reference), folders[0])))
    return {"rows": rows, "cpus": os.cpu_count(), "runs": args.runs, "differ": differ}


def each_run(args: argparse.Namespace, root: Path) -> dict[str, Any]:
    rows = []
    for name in EXPERIMENTS:
        command = [sys.executable, "-m", "hexa.cli.main", "experiment", name, "--out",
                   str(root / name), "--no-plots", "--jobs", "1"]
        if args.runs is not None and name in ("fig4", "table1"):
            command += ["--runs", str(args.runs)]
        load0 = _load()
        wall, cpu, _, _ = _run(command)
        rows.append({"experiment": name, "wall_s": round(wall, 1), "cpu_s": round(cpu, 1),
                     "loadavg_1m": [round(load0, 2), round(_load(), 2)]})
    return {"each": rows, "cpus": os.cpu_count(), "runs": args.runs}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--settings", default="1,2,dask",
                        help="comma-separated: a job count, or dask (default 1,2,dask)")
    parser.add_argument("--runs", type=int, help="repetitions per cell (default: the paper's)")
    parser.add_argument("--dask-workers", type=int, default=2)
    parser.add_argument("--reference", help="a folder of the same five JSON files to match")
    parser.add_argument("--keep", help="write the results here (default: a temporary folder)")
    parser.add_argument("--each", action="store_true",
                        help="each experiment alone, inline: its CPU time")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(args.keep or tmp)
        doc = each_run(args, root) if args.each else settings_run(args, root)
    if args.json:
        print(json.dumps(doc, indent=1))
    elif args.each:
        total = sum(r["cpu_s"] for r in doc["each"])
        for r in doc["each"]:
            share = 100 * r["cpu_s"] / total
            print(f"{r['experiment']:>7}: {r['cpu_s']:7.1f} s CPU ({share:4.1f} %)"
                  f"  {r['wall_s']:7.1f} s wall  load {r['loadavg_1m'][0]}–{r['loadavg_1m'][1]}")
        print(f"  total: {total:.1f} s CPU")
    else:
        base = doc["rows"][0]["wall_s"]
        for r in doc["rows"]:
            times = " ".join(f"{k} {v:.0f}" for k, v in r["written_after_s"].items())
            print(f"{r['label']:>42}: {r['wall_s']:6.1f} s wall ({base / r['wall_s']:.2f}x), "
                  f"{r['cpu_s']:6.1f} s CPU, load {r['loadavg_1m'][0]}–{r['loadavg_1m'][1]}"
                  f"  [written after: {times}]")
        print(f"  {doc['cpus']} CPUs; target for --jobs 2: {BUDGET_S:.0f} s")
        print("  results identical in every setting" if not doc["differ"]
              else f"  RESULTS DIFFER: {', '.join(doc['differ'])}")
    return 1 if doc.get("differ") else 0


if __name__ == "__main__":
    sys.exit(main())
