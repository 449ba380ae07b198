"""``hexa experiment NAME --out DIR``: reproduce a figure or table of the paper on the twin.

NAME is fig3, fig4, fig5, table1, sweep or all. Writes ``DIR/NAME.json`` (config, seeds and
figures) and its PNG plots. ``--rerun DIR/NAME.json ...`` repeats written experiments from
their recorded config and seed (several as one batch); ``--plot DIR/NAME.json`` redraws its
plots only.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import yaml

from hexa.errors import ConfigError
from hexa.experiments.harness import EXPERIMENTS, Job, configure, load, replot, run_experiments
from hexa.experiments.runner import EXECUTORS, ProgressBar, make_executor


def register(subparsers: Any) -> None:
    parser: argparse.ArgumentParser = subparsers.add_parser(
        "experiment", help="reproduce a figure or table of the paper on the twin",
        description=__doc__.splitlines()[0] if __doc__ else None,
    )
    parser.add_argument("name", nargs="?", metavar="NAME",
                        help=f"one of {', '.join(EXPERIMENTS)}, all")
    parser.add_argument("--out", metavar="DIR", help="folder for NAME.json and the plots")
    parser.add_argument("--runs", type=int, metavar="N",
                        help="repetitions per cell (experiments that repeat)")
    parser.add_argument("--jobs", type=int, metavar="J", help="parallel runs (default: CPUs)")
    parser.add_argument("--executor", default="local", metavar="KIND",
                        help=f"where runs execute: {', '.join(EXECUTORS)} (default local)")
    parser.add_argument("--scheduler", metavar="ADDR",
                        help="Dask scheduler address (default: a LocalCluster)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="master seed (default 0)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override one setting of the experiment (YAML value), repeatable")
    parser.add_argument("--grid", metavar="TCON:TDES",
                        help="sweep only: t_con list [ms] and t_des list [s], e.g. 1,4,16:0.5,1")
    parser.add_argument("--rerun", metavar="JSON", nargs="+", action="extend",
                        help="repeat written experiments exactly (several: as one batch)")
    parser.add_argument("--plot", metavar="JSON", help="redraw the plots of a written experiment")
    parser.add_argument("--no-plots", action="store_true", help="write the JSON only")
    parser.set_defaults(func=run)


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in args.set:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"{item!r} is not KEY=VALUE", field="--set")
        try:
            out[key] = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ConfigError(f"{key}: not a YAML value: {exc}", field="--set") from None
    if args.grid is not None:
        if args.name != "sweep":
            raise ConfigError("only for the sweep experiment", field="--grid")
        out.update(_grid(args.grid))
    return out


def _grid(text: str) -> dict[str, list[float]]:
    t_con, sep, t_des = text.partition(":")
    try:
        grid = {"t_con_ms": [float(v) for v in t_con.split(",")],
                "t_des_s": [float(v) for v in t_des.split(",")]}
    except ValueError:
        grid = {}
    if not sep or not grid or min(grid["t_con_ms"] + grid["t_des_s"]) <= 0:
        raise ConfigError(f"{text!r}: want positive lists TCON_MS:TDES_S, e.g. 1,4,16:0.5,1",
                          field="--grid")
    return grid


def run(args: argparse.Namespace) -> int:
    if args.plot is not None:
        for path in replot(args.plot, args.out):
            print(path)
        return 0
    executor = make_executor(args.executor, args.jobs, args.scheduler)
    if args.rerun is not None:
        docs = [load(path) for path in args.rerun]
        jobs = [Job(str(doc["experiment"]), doc["config"], int(doc["seed"])) for doc in docs]
        if len({job.name for job in jobs}) < len(jobs):
            raise ConfigError("the same experiment twice would write one file", field="--rerun")
        out = Path(args.out) if args.out else Path(args.rerun[0]).parent
    else:
        if args.name is None:
            raise ConfigError("name an experiment, or give --rerun/--plot", field="NAME")
        if args.out is None:
            raise ConfigError("required: the folder to write into", field="--out")
        overrides = _overrides(args)
        if args.name == "all":
            if overrides:
                raise ConfigError("settings differ per experiment: run them one by one",
                                  field="--set")
            jobs = [Job(n, configure(n, args.runs if _repeats(n) else None), args.seed)
                    for n in EXPERIMENTS]
        else:
            jobs = [Job(args.name, configure(args.name, args.runs, overrides), args.seed)]
        out = Path(args.out)
    start = time.monotonic()

    def written(path: Path, doc: dict[str, Any]) -> None:
        print(path, flush=True)
        print(f"hexa experiment {doc['experiment']}: written after "
              f"{time.monotonic() - start:.1f} s on {executor.name}", file=sys.stderr)

    label = jobs[0].name if len(jobs) == 1 else "all"
    run_experiments(jobs, out, executor=executor, progress=ProgressBar(label),
                    plots=not args.no_plots, written=written)
    return 0


def _repeats(name: str) -> bool:
    return "runs" in configure(name)
