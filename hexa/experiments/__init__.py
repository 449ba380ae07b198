"""Reproducing the paper on the twin: Figs. 3–5, Table 1 and a t_con × t_des sweep.

``hexa experiment NAME --out DIR`` runs one (see :mod:`hexa.experiments.harness`); each run is a
pure function of its config and seed, shipped to an executor (:mod:`hexa.experiments.runner`).
"""

from __future__ import annotations

from hexa.experiments.harness import EXPERIMENTS, configure, load, replot, run_experiment
from hexa.experiments.runner import (
    EXECUTORS,
    DaskExecutor,
    InlineExecutor,
    PoolExecutor,
    ProgressBar,
    RunSpec,
    execute,
    make_executor,
)

__all__ = [
    "EXECUTORS",
    "EXPERIMENTS",
    "DaskExecutor",
    "InlineExecutor",
    "PoolExecutor",
    "ProgressBar",
    "RunSpec",
    "configure",
    "execute",
    "load",
    "make_executor",
    "replot",
    "run_experiment",
]
