"""Running an experiment's runs somewhere: in this process, a local process pool, or Dask.

A *run* is a pure function ``fn(config: dict, seed: int) -> dict`` at module level; a
:class:`RunSpec` names it by ``"module:function"`` plus its JSON-able config and seed, so it can
be pickled to any worker. :func:`execute` resolves and calls it. Every executor returns the
results in the order of the specs, whatever order they finished in, so the experiment's JSON is
the same whichever executor ran it:

- :class:`InlineExecutor` — one after the other in this process (debugging, ``--jobs 1``);
- :class:`PoolExecutor` — a ``spawn`` process pool of ``jobs`` workers (the default);
- :class:`DaskExecutor` — a ``distributed`` cluster at a scheduler address, or a LocalCluster.

Progress is reported through a callback after each finished run (:class:`ProgressBar` draws one
on stderr when it is a terminal).
"""

from __future__ import annotations

import importlib
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from typing import IO, Any, Protocol

from hexa.errors import ConfigError

Result = dict[str, Any]
Progress = Callable[[int, int], None]
"""Called as ``progress(done, total)`` after every finished run."""


@dataclass(frozen=True, slots=True)
class RunSpec:
    """One run to execute: ``fn`` (``"module:function"``) applied to ``config`` and ``seed``."""

    fn: str
    config: dict[str, Any]
    seed: int
    label: str = ""
    """What the run is, for progress and the JSON (e.g. ``"t_con=4ms"``)."""


def resolve(fn: str) -> Callable[[dict[str, Any], int], Result]:
    """The run function named ``"module:function"``; :class:`ConfigError` if there is none."""
    module_name, _, attr = fn.partition(":")
    try:
        target = getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError):
        raise ConfigError(f"no run function {fn!r}", field="runs.fn") from None
    if not callable(target):
        raise ConfigError(f"{fn!r} is not callable", field="runs.fn")
    return target  # type: ignore[no-any-return]


def execute(spec: RunSpec) -> Result:
    """Run one spec here (what every executor's workers call)."""
    return resolve(spec.fn)(dict(spec.config), spec.seed)


class Executor(Protocol):
    """Maps specs to results, in spec order."""

    name: str

    def map(self, specs: Sequence[RunSpec], progress: Progress | None = None) -> list[Result]:
        ...


class InlineExecutor:
    """Every run in this process, one after the other."""

    name = "inline"

    def map(self, specs: Sequence[RunSpec], progress: Progress | None = None) -> list[Result]:
        results = []
        for i, spec in enumerate(specs):
            results.append(execute(spec))
            if progress is not None:
                progress(i + 1, len(specs))
        return results


class PoolExecutor:
    """A local pool of ``jobs`` worker processes (started with ``spawn``: no state inherited)."""

    name = "local"

    def __init__(self, jobs: int | None = None) -> None:
        self.jobs = jobs or os.cpu_count() or 1
        if self.jobs < 1:
            raise ConfigError(f"{self.jobs} must be at least 1", field="--jobs")

    def map(self, specs: Sequence[RunSpec], progress: Progress | None = None) -> list[Result]:
        if not specs:
            return []
        context = multiprocessing.get_context("spawn")
        workers = min(self.jobs, len(specs))
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures = [pool.submit(execute, spec) for spec in specs]
            _await_all(futures, progress)
            return [f.result() for f in futures]


def _await_all(futures: Sequence[Future[Result]], progress: Progress | None) -> None:
    pending = set(futures)
    while pending:
        done, pending = wait(pending, return_when=FIRST_COMPLETED)
        for f in done:
            f.result()  # a failed run fails the experiment now, not at the end
        if progress is not None:
            progress(len(futures) - len(pending), len(futures))


class DaskExecutor:
    """Runs on a Dask ``distributed`` cluster: the scheduler at ``address``, or a LocalCluster
    of ``jobs`` single-threaded workers (``processes=False`` keeps them in this process)."""

    name = "dask"

    def __init__(
        self, address: str | None = None, jobs: int | None = None, *, processes: bool = True
    ) -> None:
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise ConfigError(
                "needs the 'distributed' package: pip install 'hexa[dask]'", field="--executor"
            ) from None
        self.address = address
        self.jobs = jobs or os.cpu_count() or 1
        self.processes = processes

    def map(self, specs: Sequence[RunSpec], progress: Progress | None = None) -> list[Result]:
        # distributed is untyped: its calls go through Any
        import distributed

        dd: Any = distributed
        Client, LocalCluster, as_completed = dd.Client, dd.LocalCluster, dd.as_completed

        if not specs:
            return []
        cluster = None
        if self.address is None:
            cluster = LocalCluster(
                n_workers=min(self.jobs, len(specs)), threads_per_worker=1,
                processes=self.processes, dashboard_address=None,
            )
            client = Client(cluster)
        else:
            try:
                client = Client(self.address, timeout=10)
            except (OSError, TimeoutError) as exc:
                raise ConfigError(f"cannot reach {self.address}: {exc}",
                                  field="--scheduler") from None
        try:
            futures = [client.submit(execute, spec, pure=False) for spec in specs]
            for done, future in enumerate(as_completed(futures), start=1):
                future.result()
                if progress is not None:
                    progress(done, len(specs))
            return [f.result() for f in futures]
        finally:
            client.close()
            if cluster is not None:
                cluster.close()


EXECUTORS = ("local", "dask", "inline")


def make_executor(name: str, jobs: int | None = None, scheduler: str | None = None) -> Executor:
    """The executor called ``name`` (see :data:`EXECUTORS`); ``local`` with one job runs
    inline. :class:`ConfigError` naming the option for a bad choice."""
    if jobs is not None and jobs < 1:
        raise ConfigError(f"{jobs} must be at least 1", field="--jobs")
    if scheduler is not None and name != "dask":
        raise ConfigError("only with --executor dask", field="--scheduler")
    if name == "inline" or (name == "local" and jobs == 1):
        return InlineExecutor()
    if name == "local":
        return PoolExecutor(jobs)
    if name == "dask":
        return DaskExecutor(scheduler, jobs)
    raise ConfigError(f"unknown executor {name!r} (known: {', '.join(EXECUTORS)})",
                      field="--executor")


@dataclass(slots=True)
class ProgressBar:
    """A one-line progress bar on ``stream`` (stderr), drawn only when it is a terminal."""

    label: str
    stream: IO[str] = field(default_factory=lambda: sys.stderr)
    width: int = 30
    enabled: bool | None = None
    _start: float = field(default_factory=time.monotonic)

    def __post_init__(self) -> None:
        if self.enabled is None:
            self.enabled = self.stream.isatty()

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or total <= 0:
            return
        filled = round(self.width * done / total)
        elapsed = time.monotonic() - self._start
        eta = elapsed / done * (total - done) if done else 0.0
        bar = "#" * filled + "." * (self.width - filled)
        self.stream.write(
            f"\r{self.label} [{bar}] {done}/{total} runs  {elapsed:5.0f}s elapsed, ~{eta:.0f}s left"
        )
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()
