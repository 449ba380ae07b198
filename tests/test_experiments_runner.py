"""Executors: the same experiment gives byte-identical JSON inline, in a process pool and on a
Dask LocalCluster; seeds, configuration errors, rerun from the written JSON, the CLI."""

from __future__ import annotations

import io
import json
import threading
from pathlib import Path
from typing import ClassVar

import pytest

from hexa.cli.main import main
from hexa.errors import ConfigError
from hexa.experiments import harness
from hexa.experiments.harness import configure, derive_seed, dumps, load, run_experiment
from hexa.experiments.runner import (
    DaskExecutor,
    InlineExecutor,
    PoolExecutor,
    ProgressBar,
    RunSpec,
    execute,
    make_executor,
)

# a short fig3: two t_con, a 0.3 s swing
FIG3 = {**configure("fig3"), "t_con_ms": [32, 96], "t_des_s": 0.3, "settle_s": 0.1}


def _run(tmp: Path, executor: object, name: str = "fig3") -> str:
    path, _ = run_experiment("fig3", tmp / name, config=FIG3, seed=3,
                             executor=executor, plots=False)  # type: ignore[arg-type]
    return path.read_text()


def test_inline_pool_and_dask_write_identical_json(tmp_path: Path) -> None:
    inline = _run(tmp_path, InlineExecutor(), "inline")
    pool = _run(tmp_path, PoolExecutor(2), "pool")
    dask = _run(tmp_path, DaskExecutor(None, 1, processes=False), "dask")
    assert inline == pool == dask
    doc = json.loads(inline)
    assert doc["seed"] == 3 and doc["config"] == FIG3
    assert [r["label"] for r in doc["runs"]] == ["t_con=32ms", "t_con=96ms"]


def test_results_come_back_in_plan_order_whatever_finishes_first() -> None:
    specs = [RunSpec("hexa.experiments.fig3:run", {**FIG3, "t_con_ms": t}, 0) for t in (96, 32)]
    seen: list[tuple[int, int]] = []
    results = PoolExecutor(2).map(specs, lambda done, total: seen.append((done, total)))
    assert [r["t_con_ms"] for r in results] == [96, 32]
    assert seen[-1] == (2, 2)


def test_a_run_is_a_pure_function_of_config_and_seed() -> None:
    spec = RunSpec("hexa.experiments.fig3:run", {**FIG3, "t_con_ms": 32}, 7)
    assert dumps(execute(spec)) == dumps(execute(spec))


def test_derived_seeds_are_stable_and_distinct() -> None:
    seeds = [derive_seed(0, i) for i in range(20)]
    assert len(set(seeds)) == 20 and all(0 <= s < 2**31 for s in seeds)
    assert derive_seed(0, 1) == derive_seed(0, 1) != derive_seed(1, 1)


def test_bad_choices_are_config_errors_naming_the_option() -> None:
    with pytest.raises(ConfigError, match="--executor"):
        make_executor("cloud")
    with pytest.raises(ConfigError, match="--jobs"):
        make_executor("local", 0)
    with pytest.raises(ConfigError, match="--scheduler"):
        make_executor("local", 2, "tcp://x:8786")
    with pytest.raises(ConfigError, match=r"runs\.fn"):
        execute(RunSpec("hexa.experiments.fig3:nope", {}, 0))
    with pytest.raises(ConfigError, match="fig9"):
        configure("fig9")
    with pytest.raises(ConfigError, match="t_con"):
        configure("fig3", overrides={"t_con": 4})
    assert isinstance(make_executor("local", 1), InlineExecutor)


def test_rerun_from_the_written_json_repeats_it_exactly(tmp_path: Path) -> None:
    first = _run(tmp_path, InlineExecutor(), "a")
    out = tmp_path / "b"
    assert main(["experiment", "--rerun", str(tmp_path / "a" / "fig3.json"),
                 "--out", str(out), "--jobs", "1", "--no-plots"]) == 0
    assert (out / "fig3.json").read_text() == first


def test_rerun_of_several_repeats_each_exactly_in_one_batch(tmp_path: Path) -> None:
    fig4 = {**configure("fig4"), "t_con_ms": [16], "runs": 1, "t_des_s": 0.5, "settle_s": 0.3}
    first = _run(tmp_path, InlineExecutor(), "a")
    run_experiment("fig4", tmp_path / "a", config=fig4, seed=2, plots=False)
    out = tmp_path / "b"
    written = [str(tmp_path / "a" / f"{n}.json") for n in ("fig3", "fig4")]
    assert main(["experiment", "--rerun", *written, "--out", str(out), "--jobs", "2",
                 "--no-plots"]) == 0
    assert (out / "fig3.json").read_text() == first
    assert (out / "fig4.json").read_text() == (tmp_path / "a" / "fig4.json").read_text()
    assert main(["experiment", "--rerun", written[0], written[0], "--out", str(out)]) == 2


def test_cli_writes_json_and_plots(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["experiment", "fig3", "--out", str(tmp_path), "--jobs", "1",
                 "--set", "t_des_s=0.2", "--set", "settle_s=0.1", "--seed", "5"])
    assert code == 0
    assert capsys.readouterr().out.split() == [str(tmp_path / "fig3.json")]
    doc = load(tmp_path / "fig3.json")
    assert doc["seed"] == 5 and doc["config"]["t_des_s"] == 0.2
    assert (tmp_path / "fig3.png").stat().st_size > 10_000


def test_cli_user_errors_exit_2_with_one_line(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["experiment", "fig3", "--out", str(tmp_path), "--runs", "2"]) == 2
    assert main(["experiment", "--rerun", str(tmp_path / "missing.json")]) == 2
    assert main(["experiment", "fig3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("hexa experiment: error:") for line in err)
    assert "--runs" in err[0] and "missing.json" in err[1] and "--out" in err[2]


def test_progress_bar_draws_only_on_a_terminal() -> None:
    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    tty, pipe = Tty(), io.StringIO()
    for stream in (tty, pipe):
        bar = ProgressBar("fig4", stream=stream)
        bar(1, 4)
        bar(4, 4)
    assert "1/4" in tty.getvalue() and tty.getvalue().endswith("\n")
    assert pipe.getvalue() == ""


def test_every_experiment_is_registered() -> None:
    assert harness.EXPERIMENTS == ("fig3", "fig4", "fig5", "table1", "sweep")


EXECUTED: list[str] = []


def _record(config: dict[str, object], seed: int) -> dict[str, object]:
    """A run that notes its label (what the scheduler ran, in order) and returns its config."""
    EXECUTED.append(str(config["label"]))
    return {"label": config["label"], "eps": config.get("eps")}


def _calibrate(config: dict[str, object], seed: int) -> dict[str, object]:
    EXECUTED.append(f"need {config['setup']}")
    return {"eps": f"eps of {config['setup']}"}


def test_each_need_runs_once_first_then_the_costliest_run_that_is_ready() -> None:
    here = f"{__name__}:"
    need_a = RunSpec(here + "_calibrate", {"setup": "a"}, 0)
    need_b = RunSpec(here + "_calibrate", {"setup": "b"}, 0)
    specs = [
        RunSpec(here + "_record", {"label": "cheap a"}, 0, cost=1.0, needs=need_a),
        RunSpec(here + "_record", {"label": "dear b"}, 0, cost=9.0, needs=need_b),
        RunSpec(here + "_record", {"label": "middle"}, 0, cost=5.0),
        RunSpec(here + "_record", {"label": "dear a"}, 0, cost=7.0, needs=need_a),
    ]
    EXECUTED.clear()
    seen: list[tuple[int, int]] = []
    results = InlineExecutor().map(specs, lambda done, total: seen.append((done, total)))
    # a's dependents cost 8, b's 9: b's calibration first; each calibration once
    assert EXECUTED == ["need b", "need a", "dear b", "dear a", "middle", "cheap a"]
    assert [r["label"] for r in results] == ["cheap a", "dear b", "middle", "dear a"]
    assert [r["eps"] for r in results] == ["eps of a", "eps of b", None, "eps of a"]
    assert seen[-1] == (6, 6)
    # a spec with a need executes alone the same way
    assert execute(specs[0]) == results[0]


RAN = threading.Event()


def _mark(config: dict[str, object], seed: int) -> dict[str, object]:
    """A run that says it has run (in this process: the inline executor)."""
    if config["label"] == "late":
        RAN.set()
    return {"label": config["label"]}


def test_an_experiment_is_drawn_while_the_next_runs_go_on(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # "quick" is complete after its one run; its plot waits for the next experiment's run.
    # Drawn in the scheduling loop, that run would start only after the plot gave up.
    here = f"{__name__}:"

    class Quick:
        DEFAULTS: ClassVar[dict[str, object]] = {}

        @staticmethod
        def plan(config: dict[str, object], seed: int) -> list[RunSpec]:
            return [RunSpec(here + "_mark", {"label": "first"}, 0, cost=2.0)]

        @staticmethod
        def reduce(config: dict[str, object],
                   results: list[dict[str, object]]) -> dict[str, object]:
            return {"labels": [r["label"] for r in results]}

        @staticmethod
        def plot(doc: dict[str, object], out: Path) -> list[Path]:
            drawn.append(RAN.wait(timeout=60))
            return []

    class Slow(Quick):
        @staticmethod
        def plan(config: dict[str, object], seed: int) -> list[RunSpec]:
            return [RunSpec(here + "_mark", {"label": "late"}, 0, cost=1.0)]

    drawn: list[bool] = []
    RAN.clear()
    monkeypatch.setattr(harness, "module", {"quick": Quick, "slow": Slow}.__getitem__)
    written = harness.run_experiments(
        [harness.Job("quick", {}), harness.Job("slow", {})], tmp_path, executor=InlineExecutor())
    assert drawn == [True, True]
    assert [doc["labels"] for _, doc in written] == [["first"], ["late"]]
    assert json.loads((tmp_path / "quick.json").read_text())["labels"] == ["first"]


def test_a_plot_that_fails_fails_the_batch(tmp_path: Path,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(doc: dict[str, object], out: Path) -> list[Path]:
        raise RuntimeError("no ink")

    fig3 = harness.module("fig3")
    monkeypatch.setattr(fig3, "plot", broken)
    with pytest.raises(RuntimeError, match="no ink"):
        run_experiment("fig3", tmp_path, config=FIG3, executor=InlineExecutor())
