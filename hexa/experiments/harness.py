"""From an experiment's config and seed to ``DIR/NAME.json`` and its plots.

An experiment is a module with:

- ``NAME`` and ``DEFAULTS`` (its JSON-able config, ``runs`` among the keys when it repeats);
- ``plan(config, seed) -> list[RunSpec]``: the pure runs to execute (each with its expected
  ``cost`` for the scheduler, and what it ``needs`` run first, e.g. a calibration);
- ``reduce(config, results) -> dict``: the figures, from the runs' results in plan order;
- ``plot(doc, out_dir) -> list[Path]``: PNGs drawn from the written JSON alone.

The JSON holds ``experiment``, ``config``, ``seed`` and the ``runs`` (label and seed of each)
beside the reduced figures, so ``hexa experiment --rerun DIR/NAME.json`` repeats it exactly (at
the same default physics step, recorded as ``physics_dt_s``), and nothing in it depends on which
executor ran it, in what order, or how fast. :func:`run_experiments` runs several as one batch
(``hexa experiment all``).
"""

from __future__ import annotations

import copy
import importlib
import json
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from hexa import __version__
from hexa.config.sim import SimConfig
from hexa.errors import ConfigError
from hexa.experiments.runner import Executor, InlineExecutor, Progress, Result, RunSpec, schedule

EXPERIMENTS = ("fig3", "fig4", "fig5", "table1", "sweep")
"""Every experiment, in the order ``all`` runs them."""


def module(name: str) -> ModuleType:
    """The module of experiment ``name``; :class:`ConfigError` for an unknown one."""
    if name not in EXPERIMENTS:
        raise ConfigError(f"unknown experiment {name!r} (known: {', '.join(EXPERIMENTS)}, all)",
                          field="NAME")
    return importlib.import_module(f"hexa.experiments.{name}")


def derive_seed(seed: int, *keys: int) -> int:
    """A 31-bit seed for sub-run ``keys`` of master ``seed`` (stable across versions)."""
    state = np.random.SeedSequence([seed, *keys]).generate_state(1)[0]
    return int(state) & 0x7FFF_FFFF


def configure(name: str, runs: int | None = None,
              overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Experiment ``name``'s defaults with ``runs`` and top-level ``overrides`` applied."""
    mod = module(name)
    config: dict[str, Any] = copy.deepcopy(mod.DEFAULTS)
    for key, value in (overrides or {}).items():
        if key not in config:
            known = ", ".join(sorted(config))
            raise ConfigError(f"{name} has no setting {key!r} (settings: {known})", field=key)
        config[key] = value
    if runs is not None:
        if runs < 1:
            raise ConfigError(f"{runs} must be at least 1", field="--runs")
        if "runs" not in config:
            raise ConfigError(f"{name} does not repeat runs", field="--runs")
        config["runs"] = runs
    return config


@dataclass(frozen=True, slots=True)
class Job:
    """One experiment to run: its name, config and master seed."""

    name: str
    config: dict[str, Any]
    seed: int = 0


Written = Callable[[Path, dict[str, Any]], None]
"""Called with the JSON's path and the document as each experiment is written."""


def run_experiments(
    jobs: Sequence[Job],
    out_dir: str | Path,
    *,
    executor: Executor | None = None,
    progress: Progress | None = None,
    plots: bool = True,
    written: Written | None = None,
) -> list[tuple[Path, dict[str, Any]]]:
    """Run several experiments as one batch on ``executor`` and write each
    ``out_dir/NAME.json`` (and, with ``plots``, its PNGs) as soon as its last run is in.

    All their runs share the executor's workers (:func:`~hexa.experiments.runner.schedule`:
    the calibrations first, once each, then longest first), so one experiment's last runs do
    not leave the others' waiting. Each experiment is written (its JSON, then its plots) on a
    writer thread, one after the other in the order they complete, while the runs go on:
    drawing never holds up the next run's start. Returns the paths and documents in ``jobs``
    order."""
    planned = [(job, module(job.name).plan(job.config, job.seed)) for job in jobs]
    specs = [spec for _, plan in planned for spec in plan]
    owner = [j for j, (_, plan) in enumerate(planned) for _ in plan]
    first = [sum(len(plan) for _, plan in planned[:j]) for j in range(len(planned))]
    results: list[dict[int, Result]] = [{} for _ in planned]
    out: dict[int, Future[tuple[Path, dict[str, Any]]]] = {}

    def write(j: int) -> tuple[Path, dict[str, Any]]:
        job, plan = planned[j]
        ordered = [results[j][i] for i in range(len(plan))]
        path, doc = _write(job, plan, ordered, Path(out_dir), plots)
        if written is not None:
            written(path, doc)
        return path, doc

    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="hexa-writer") as writer:
        try:
            for j, (_, plan) in enumerate(planned):
                if not plan:
                    out[j] = writer.submit(write, j)
            with executor or InlineExecutor() as ex:
                for i, result in schedule(ex, specs, progress):
                    j = owner[i]
                    results[j][i - first[j]] = result
                    if len(results[j]) == len(planned[j][1]):
                        out[j] = writer.submit(write, j)
                    failed = next((f for f in out.values() if f.done() and f.exception()), None)
                    if failed is not None:
                        failed.result()  # a write that failed fails the batch now
        except BaseException:
            for future in out.values():
                future.cancel()
            raise
    return [out[j].result() for j in range(len(planned))]


def run_experiment(
    name: str,
    out_dir: str | Path,
    *,
    config: dict[str, Any] | None = None,
    seed: int = 0,
    executor: Executor | None = None,
    progress: Progress | None = None,
    plots: bool = True,
) -> tuple[Path, dict[str, Any]]:
    """Run experiment ``name`` (``config`` defaults to :func:`configure`'s), write
    ``out_dir/NAME.json`` and, with ``plots``, its PNGs; returns the path and the document."""
    job = Job(name, configure(name) if config is None else config, seed)
    return run_experiments([job], out_dir, executor=executor, progress=progress,
                           plots=plots)[0]


def _write(job: Job, specs: list[RunSpec], results: list[Result], out: Path,
           plots: bool) -> tuple[Path, dict[str, Any]]:
    mod = module(job.name)
    doc: dict[str, Any] = {
        "experiment": job.name,
        "hexa_version": __version__,
        # the twin's default MuJoCo step when this ran (results depend on it; not in `config`)
        "physics_dt_s": SimConfig().physics_dt,
        "seed": job.seed,
        "config": job.config,
        "runs": [{"label": s.label, "seed": s.seed} for s in specs],
    }
    doc.update(mod.reduce(job.config, results))
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{job.name}.json"
    path.write_text(dumps(doc))
    if plots:
        mod.plot(doc, out)
    return path, doc


def dumps(doc: Mapping[str, Any]) -> str:
    """The canonical JSON text of a document (sorted keys, no NaN)."""
    return json.dumps(doc, indent=1, sort_keys=True, allow_nan=False) + "\n"


def load(path: str | Path) -> dict[str, Any]:
    """A document written by :func:`run_experiment`; :class:`ConfigError` if it is not one."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file", field="--rerun") from None
    except (OSError, json.JSONDecodeError) as exc:
        raise ConfigError(f"{path}: not an experiment JSON ({exc})", field="--rerun") from None
    if not isinstance(doc, dict) or not {"experiment", "config", "seed"} <= set(doc):
        raise ConfigError(f"{path}: lacks experiment/config/seed", field="--rerun")
    module(str(doc["experiment"]))
    return doc


def replot(path: str | Path, out_dir: str | Path | None = None) -> list[Path]:
    """Draw the plots of a written document again (into its own folder by default)."""
    doc = load(path)
    out = Path(out_dir) if out_dir is not None else Path(path).parent
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = module(str(doc["experiment"])).plot(doc, out)
    return files
