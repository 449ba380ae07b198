"""Running an experiment's runs somewhere: in this process, a local process pool, or Dask.

A *run* is a pure function ``fn(config: dict, seed: int) -> dict`` at module level; a
:class:`RunSpec` names it by ``"module:function"`` plus its JSON-able config and seed, so it can
be pickled to any worker. :func:`execute` resolves and calls it. A spec may *need* another
(``needs``: e.g. the contact-threshold calibration a walk's setup calls for): that one runs
first, once for every spec that needs the same, and its result is merged into the config of
the specs that need it. :func:`schedule` keeps every worker busy with the most expensive run
that is ready (``cost``: the plan's estimate, longest first, so no long run starts last), and
hands back each result as it comes; :meth:`Executor.map` returns them in the order of the
specs, whatever order they finished in, so the experiment's JSON is the same whichever
executor ran it and in whatever order:

- :class:`InlineExecutor` — one after the other in this process (debugging, ``--jobs 1``);
- :class:`PoolExecutor` — a ``spawn`` process pool of ``jobs`` workers (the default);
- :class:`DaskExecutor` — a ``distributed`` cluster at a scheduler address, or a LocalCluster.

An executor is a context manager: its workers start on first use and stay up until it is
closed, so ``hexa experiment all`` starts them once for all five experiments (and a worker's
caches — a calibration it made, the modules it imported — serve every run it is given).
Progress is reported through a callback after each finished run (:class:`ProgressBar` draws
one on stderr when it is a terminal).
"""

from __future__ import annotations

import heapq
import importlib
import json
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field, replace
from types import TracebackType
from typing import IO, Any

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
    cost: float = 1.0
    """Expected CPU time, relative to the other runs (scheduling only: never in a result)."""
    needs: RunSpec | None = None
    """A run whose result (a dict) is merged into ``config`` before this one executes."""

    def key(self) -> str:
        """What makes two specs the same run: function, config and seed."""
        return json.dumps([self.fn, self.config, self.seed], sort_keys=True)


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
    """Run one spec here (what every executor's workers call); a spec that ``needs`` another
    runs that one here first."""
    if spec.needs is not None:
        spec = replace(spec, config={**spec.config, **execute(spec.needs)}, needs=None)
    return resolve(spec.fn)(dict(spec.config), spec.seed)


class Executor:
    """Runs specs on workers it owns: a context manager, reusable after :meth:`close` (the
    workers start again when next used). Subclasses give :meth:`submit`."""

    name = "?"

    def slots(self) -> int:
        """Runs that can execute at once (workers × threads)."""
        return 1

    def submit(self, spec: RunSpec) -> Future[Result]:
        """Start one spec (its ``needs`` already merged); its result comes in the future."""
        raise NotImplementedError

    def close(self) -> None:
        """Stop the workers."""

    def map(self, specs: Sequence[RunSpec], progress: Progress | None = None) -> list[Result]:
        """Every spec's result, in spec order (run as :func:`schedule` runs them)."""
        results: list[Result | None] = [None] * len(specs)
        for i, result in schedule(self, specs, progress):
            results[i] = result
        return results  # type: ignore[return-value]

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def schedule(executor: Executor, specs: Sequence[RunSpec],
             progress: Progress | None = None) -> Iterator[tuple[int, Result]]:
    """Run ``specs`` on ``executor``, yielding ``(index, result)`` as each finishes.

    Each distinct ``needs`` runs once, before the specs that need it (those whose dependents
    cost most first); then, whenever a worker is free, it gets the most expensive spec that is
    ready (ties in spec order). At most :meth:`Executor.slots` runs are in flight, so a spec
    that became ready late still overtakes cheaper ones planned before it. A failed run fails
    the whole call at once."""
    needs: dict[str, RunSpec] = {}
    waiting: dict[str, list[int]] = {}
    resolved: dict[int, RunSpec] = {}
    for i, spec in enumerate(specs):
        if spec.needs is None:
            resolved[i] = spec
        else:
            key = spec.needs.key()
            needs.setdefault(key, spec.needs)
            waiting.setdefault(key, []).append(i)
    total = len(needs) + len(specs)
    ready: list[tuple[float, int, str | int]] = []  # (−cost, tie-break, need key | spec index)
    for n, (key, need) in enumerate(needs.items()):
        dependents = sum(specs[i].cost for i in waiting[key])
        heapq.heappush(ready, (-dependents - need.cost, -len(needs) + n, key))
    for i in resolved:
        heapq.heappush(ready, (-specs[i].cost, i, i))
    running: dict[Future[Result], str | int] = {}
    done = 0
    try:
        while ready or running:
            while ready and len(running) < max(1, executor.slots()):
                what = heapq.heappop(ready)[2]
                spec = needs[what] if isinstance(what, str) else resolved[what]
                running[executor.submit(spec)] = what
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                what = running.pop(future)
                result = future.result()  # a failed run fails the experiment now
                done += 1
                if isinstance(what, str):
                    for i in waiting[what]:
                        spec = specs[i]
                        resolved[i] = replace(spec, config={**spec.config, **result}, needs=None)
                        heapq.heappush(ready, (-spec.cost, i, i))
                else:
                    yield what, result
                if progress is not None:
                    progress(done, total)
    finally:
        for future in running:
            future.cancel()


class InlineExecutor(Executor):
    """Every run in this process, one after the other (a run executes when submitted)."""

    name = "inline"

    def submit(self, spec: RunSpec) -> Future[Result]:
        future: Future[Result] = Future()
        try:
            future.set_result(execute(spec))
        except BaseException as exc:  # the caller's future.result() raises it
            future.set_exception(exc)
        return future


class PoolExecutor(Executor):
    """A local pool of ``jobs`` worker processes (started with ``spawn``: no state inherited),
    started on first use and kept until :meth:`close`."""

    name = "local"

    def __init__(self, jobs: int | None = None) -> None:
        self.jobs = jobs or os.cpu_count() or 1
        if self.jobs < 1:
            raise ConfigError(f"{self.jobs} must be at least 1", field="--jobs")
        self._pool: ProcessPoolExecutor | None = None

    def slots(self) -> int:
        return self.jobs

    def submit(self, spec: RunSpec) -> Future[Result]:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(
                max_workers=self.jobs, mp_context=multiprocessing.get_context("spawn"))
        return self._pool.submit(execute, spec)

    def close(self) -> None:
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor(Executor):
    """Runs on a Dask ``distributed`` cluster: the scheduler at ``address``, or a LocalCluster
    of ``jobs`` single-threaded workers (``processes=False`` keeps them in this process).
    Connected on first use, until :meth:`close`; as many runs in flight as the cluster has
    worker threads."""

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
        self._client: Any = None
        self._cluster: Any = None
        self._futures: Any = None
        self._slots = 1

    def _connect(self) -> None:
        # distributed is untyped: its calls go through Any
        import distributed

        dd: Any = distributed
        if self.address is None:
            self._cluster = dd.LocalCluster(
                n_workers=self.jobs, threads_per_worker=1, processes=self.processes,
                dashboard_address=None,
            )
            self._client = dd.Client(self._cluster)
        else:
            try:
                self._client = dd.Client(self.address, timeout=10)
            except (OSError, TimeoutError) as exc:
                raise ConfigError(f"cannot reach {self.address}: {exc}",
                                  field="--scheduler") from None
        self._futures = self._client.get_executor(pure=False)
        self._slots = max(1, int(sum(self._client.nthreads().values())))

    def slots(self) -> int:
        if self._client is None:
            self._connect()
        return self._slots

    def submit(self, spec: RunSpec) -> Future[Result]:
        if self._client is None:
            self._connect()
        future: Future[Result] = self._futures.submit(execute, spec)
        return future

    def close(self) -> None:
        client, cluster = self._client, self._cluster
        self._client = self._cluster = self._futures = None
        if client is not None:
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
