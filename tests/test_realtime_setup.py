"""The real-time setup of a run on a serial port (the ``realtime`` config section,
``hexa run --rt-priority``): bad values are one-line errors, each part is asked of the kernel and
a refusal only logged, the latency request held for the run and given up after, the tick's slack
(collections out of the tick, a spun tail of the wait) over a real pty, and the twin untouched
by it."""

from __future__ import annotations

import asyncio
import gc
import os
import struct
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from hexa.cli.main import main
from hexa.config.models import RealtimeConfig
from hexa.runtime import host_setup
from hexa.runtime.realtime import run_realtime
from hexa.runtime.robot import Robot
from hexa.runtime.runner import run, session
from hexa.runtime.tick_slack import TickSlack

ROOT = Path(__file__).resolve().parents[1]
FLAT = str(ROOT / "config" / "sim-flat.yaml")
ROUGH = str(ROOT / "config" / "sim-rough.yaml")
HEXA = [sys.executable, "-m", "hexa.cli.main"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--rt-priority", "high"], "--rt-priority: 'high' is not a whole number"),
        (["--rt-priority", "150"], "--rt-priority: 150 is not a priority from 0 to 99"),
    ],
)
def test_a_bad_priority_is_one_line_exit_2(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", FLAT, *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


@pytest.mark.parametrize(
    ("section", "field"),
    [("{priority: 100}", "realtime.priority"), ("{cpus: [-1]}", "realtime.cpus"),
     ("{gc: never}", "realtime.gc"), ("{tick_spin_us: 5000}", "realtime.tick_spin_us"),
     ("{cpu_latency_us: -1}", "realtime.cpu_latency_us"),
     ("{spare_reserve_us: -5}", "realtime.spare_reserve_us")],
)
def test_a_bad_realtime_field_is_named(section: str, field: str, tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"realtime: {section}\n")
    assert main(["run", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert field in err and len(err.splitlines()) == 1


def test_the_defaults_ask_the_kernel_for_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    asked: list[str] = []
    monkeypatch.setattr(os, "sched_setscheduler", lambda *a: asked.append("fifo"))
    monkeypatch.setattr(os, "sched_setaffinity", lambda *a: asked.append("cpus"))
    assert host_setup.apply(RealtimeConfig()) == [] and asked == []


def test_each_part_is_asked_and_said(monkeypatch: pytest.MonkeyPatch) -> None:
    asked: list[tuple[Any, ...]] = []
    monkeypatch.setattr(os, "sched_setscheduler", lambda *a: asked.append(("fifo", *a)))
    monkeypatch.setattr(os, "sched_setaffinity", lambda *a: asked.append(("cpus", *a)))
    took = host_setup.apply(RealtimeConfig(priority=50, cpus=[0]))
    assert took == ["SCHED_FIFO 50", "cpus 0"]
    assert asked[0][:3] == ("fifo", 0, os.SCHED_FIFO) and asked[0][3].sched_priority == 50
    assert asked[1] == ("cpus", 0, [0])


def test_a_refused_part_is_logged_and_the_run_goes_on(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: object) -> None:
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    monkeypatch.setattr(os, "sched_setaffinity", refuse)
    assert host_setup.apply(RealtimeConfig(priority=50, cpus=[0])) == []


def test_the_latency_request_is_held_for_the_run_and_given_up_after(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the PM QoS device stood in for by a file: the request is the value as a native int,
    # written once and held open until release (closing it is what ends the request)
    device = tmp_path / "cpu_dma_latency"
    device.write_bytes(b"")
    monkeypatch.setattr(host_setup, "CPU_LATENCY_DEVICE", str(device))
    opened: list[int] = []
    real_open = os.open
    monkeypatch.setattr(os, "open", lambda *a: opened.append(real_open(*a)) or opened[-1])
    took = host_setup.apply(RealtimeConfig(cpu_latency_us=0))
    assert took == ["cpu latency 0 us"]
    assert device.read_bytes() == struct.pack("i", 0)
    os.fstat(opened[0])  # still open: the request holds
    host_setup.release()
    with pytest.raises(OSError):
        os.fstat(opened[0])
    host_setup.release()  # idempotent


def test_a_latency_request_without_the_device_is_logged_and_the_run_goes_on(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(host_setup, "CPU_LATENCY_DEVICE", str(tmp_path / "absent"))
    assert host_setup.apply(RealtimeConfig(cpu_latency_us=0)) == []


@pytest.fixture
def collector() -> Iterator[None]:
    """Whatever a test does to the collector, it is on and unfrozen after."""
    yield
    gc.enable()
    gc.unfreeze()


def test_collections_run_in_the_slack_and_not_where_there_is_none(collector: None) -> None:
    slack = TickSlack(collect=True)

    async def main() -> tuple[bool, list[int], list[int]]:
        loop = asyncio.get_running_loop()
        slack.start()
        disabled = not gc.isenabled() and gc.get_freeze_count() > 0
        garbage = [[] for _ in range(2 * gc.get_threshold()[0])]
        await slack.wait(loop.time, loop.time() - 1.0)  # overran: no room at all
        none = list(slack.collections)
        await slack.wait(loop.time, loop.time() + 0.01)  # 10 ms of room
        del garbage
        return disabled, none, list(slack.collections)

    disabled, none, room = run_realtime(main())
    assert disabled and none == [0, 0, 0] and room[0] == 1
    slack.stop()
    assert gc.isenabled()


def test_the_spun_wait_never_ends_before_its_deadline() -> None:
    slack = TickSlack(spin_s=200e-6)

    async def main() -> list[float]:
        loop = asyncio.get_running_loop()
        early = []
        for delay in (0.0001, 0.0005, 0.0023, 0.004):
            deadline = loop.time() + delay
            await slack.wait(loop.time, deadline)
            early.append(loop.time() - deadline)
        return early

    assert all(lateness >= 0 for lateness in run_realtime(main()))


def test_a_negative_spin_is_refused() -> None:
    with pytest.raises(ValueError, match="tick spin"):
        TickSlack(spin_s=-1e-6)


def test_the_twin_walks_the_same_with_or_without_the_section() -> None:
    limits = {"run.duration_s": 1.2, "run.distance_m": None, "run.gait_cycles": None}
    plain = run(session, FLAT, overrides=limits).as_dict()
    rt = run(session, FLAT, overrides={**limits, "realtime.gc": "slack",
                                       "realtime.tick_spin_us": 200}).as_dict()
    for summary in (plain, rt):
        del summary["wall_time_s"]
    assert rt == plain
    assert gc.isenabled()


def test_a_walk_over_a_pty_with_the_tick_slack(tmp_path: Path, collector: None) -> None:
    # `hexa run --port` of the adaptive gait against `hexa emulate`, its collections moved into
    # the ticks' spare time (the start-up's objects frozen: a walk of a few seconds then needs
    # none) and each wait's tail spun: the walk runs and ends as usual and the collector is
    # back on after (nothing here is timed)
    link = str(tmp_path / "ttyRT")
    proc = subprocess.Popen([*HEXA, "emulate", "--link", link, "--ids", "1-18"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    seen: dict[str, Any] = {}

    async def walk(robot: Robot) -> Any:
        seen["collector"] = (gc.isenabled(), gc.get_freeze_count() > 0)
        summary = await session(robot)
        seen["slack"] = robot.loop.slack
        return summary

    try:
        assert link in proc.stdout.readline()
        summary = run(walk, ROUGH, port=link, overrides={
            "run.duration_s": 2.0, "run.distance_m": None, "run.gait_cycles": None,
            "bus.timeout_margin_ms": 20.0, "bus.retries": 4,  # a loaded machine: no fault
            "realtime.gc": "slack", "realtime.tick_spin_us": 100})
    finally:
        proc.terminate()
        proc.wait(10)
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()
    assert summary.reason == "done" and summary.ticks > 100
    assert isinstance(seen["slack"], TickSlack)
    assert seen["collector"] == (False, True)  # off and frozen while the loop runs ...
    assert gc.isenabled()  # ... and on again after
