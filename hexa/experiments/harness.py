"""From an experiment's config and seed to ``DIR/NAME.json`` and its plots.

An experiment is a module with:

- ``NAME`` and ``DEFAULTS`` (its JSON-able config, ``runs`` among the keys when it repeats);
- ``plan(config, seed) -> list[RunSpec]``: the pure runs to execute;
- ``reduce(config, results) -> dict``: the figures, from the runs' results in plan order;
- ``plot(doc, out_dir) -> list[Path]``: PNGs drawn from the written JSON alone.

The JSON holds ``experiment``, ``config``, ``seed`` and the ``runs`` (label and seed of each)
beside the reduced figures, so ``hexa experiment --rerun DIR/NAME.json`` repeats it exactly (at
the same default physics step, recorded as ``physics_dt_s``), and nothing in it depends on which
executor ran it or how fast.
"""

from __future__ import annotations

import copy
import importlib
import json
from collections.abc import Mapping
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from hexa import __version__
from hexa.config.sim import SimConfig
from hexa.errors import ConfigError
from hexa.experiments.runner import Executor, InlineExecutor, Progress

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
    mod = module(name)
    config = configure(name) if config is None else config
    specs = mod.plan(config, seed)
    results = (executor or InlineExecutor()).map(specs, progress)
    doc: dict[str, Any] = {
        "experiment": name,
        "hexa_version": __version__,
        # the twin's default MuJoCo step when this ran (results depend on it; not in `config`)
        "physics_dt_s": SimConfig().physics_dt,
        "seed": seed,
        "config": config,
        "runs": [{"label": s.label, "seed": s.seed} for s in specs],
    }
    doc.update(mod.reduce(config, results))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name}.json"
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
