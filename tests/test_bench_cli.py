"""hexa bench: the JSON each kind prints, its keys and that the figures are sane (no timing
targets are asserted: benchmarks print figures, tests check their shape)."""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from hexa.bench import pty_emulator, step_floor_us, swing_servos
from hexa.cli.main import main


@pytest.fixture(scope="module")
def link() -> Iterator[str]:
    """``hexa emulate`` in its own process (wire-timed, under SCHED_FIFO where permitted, as
    the benchmarks run it): it answers on time whatever else the machine runs, and every
    master reads the port once more at its timeout, so a reply that came in time counts."""
    with pty_emulator("1-18") as path:
        yield path


def _json(argv: list[str], capsys: pytest.CaptureFixture[str]) -> dict[str, Any]:
    assert main([*argv, "--json"]) == 0
    result: dict[str, Any] = json.loads(capsys.readouterr().out)
    assert result["machine"]["cores"] >= 1
    return result


def test_wire_floor_counts_the_bytes() -> None:
    written, femurs = swing_servos("tripod")
    assert (len(written), len(femurs)) == (9, 3)
    # SYNC WRITE 8 + 3*9 = 35 bytes, 3 READs of 8 + 8 bytes, 10 us a byte at 1 Mbaud
    assert step_floor_us(9, 3, 1_000_000) == pytest.approx(830.0)
    written, femurs = swing_servos("pentapod")
    assert step_floor_us(len(written), len(femurs), 1_000_000) == pytest.approx(330.0)


def test_bench_bus_json(link: str, capsys: pytest.CaptureFixture[str]) -> None:
    f = _json(["bench", "bus", "--port", link, "--count", "8", "--id", "3", "--cpu-seconds",
               "0.1"], capsys)
    for key in ("hexa_median_us", "hexa_p99_us", "sdk_median_us", "sdk_p99_us", "ratio"):
        assert math.isfinite(f[key]) and f[key] > 0, key
    assert f["ratio"] == pytest.approx(f["hexa_median_us"] / f["sdk_median_us"])
    assert f["hexa_p99_us"] >= f["hexa_median_us"] and f["sdk_p99_us"] >= f["sdk_median_us"]
    assert f["count"] == 8 and f["wire_floor_us"] == pytest.approx(160.0)
    for master in ("bare", "bare_async"):  # the reference masters ran in the same blocks
        _reference_figures(f, master, "median_us", "p99_us")


def test_bench_bus_reports_every_bus_wait_and_picks_one(
    link: str, capsys: pytest.CaptureFixture[str]
) -> None:
    f = _json(["bench", "bus", "--port", link, "--count", "8", "--id", "3", "--bus-wait", "spin",
               "--cpu-seconds", "0.1"], capsys)
    assert f["bus_wait"] == "spin" and set(f["modes"]) == {"sleep", "spin", "hybrid"}
    for mode in f["modes"].values():
        assert {"median_us", "p99_us", "failures", "ratio", "idle_cpu", "busy_cpu"} <= set(mode)
        assert mode["idle_cpu"] >= 0 and mode["busy_cpu"] >= 0
    spin = f["modes"]["spin"]
    for key, mine in (("hexa_median_us", "median_us"), ("hexa_p99_us", "p99_us"),
                      ("ratio", "ratio")):
        assert repr(f[key]) == repr(spin[mine]), key  # nan when every READ failed: the same


def test_bench_cycle_json_on_a_given_port(link: str, capsys: pytest.CaptureFixture[str]) -> None:
    f = _json(["bench", "cycle", "--gait", "pentapod", "--count", "10", "--port", link], capsys)
    assert f["wire_floor_us"] == pytest.approx(330.0)
    assert f["ratio"] == pytest.approx(f["t_con_us"] / f["wire_floor_us"])
    # a step whose READ failed on a loaded machine is counted in failures (warm-up steps too),
    # not timed
    assert 0 < f["count"] <= 10 <= f["count"] + f["failures"]
    assert f["t_con_p99_us"] >= f["t_con_us"] > 0
    for master in ("bare", "bare_async"):  # the reference masters ran in the same blocks
        _reference_figures(f, master, "t_con_us", "ratio")
    assert f["bus_wait"] == "sleep" and set(f["modes"]) == {"sleep", "spin", "hybrid"}
    assert f["modes"]["sleep"]["t_con_us"] == f["t_con_us"]
    for mode in f["modes"].values():
        assert {"t_con_us", "t_con_p99_us", "failures", "ratio"} <= set(mode)


def test_bench_cycle_starts_its_own_emulator(capsys: pytest.CaptureFixture[str]) -> None:
    f = _json(["bench", "cycle", "--count", "5"], capsys)
    assert (f["gait"], f["servos_written"], f["femurs_read"]) == ("tripod", 9, 3)
    # the wire-timed emulator keeps wire time: no step beats the bytes it moves, whoever
    # the master (the reference masters write the READ right behind the SYNC WRITE too)
    assert f["t_con_us"] >= 0.9 * f["wire_floor_us"] == pytest.approx(0.9 * 830)
    for master in ("bare", "bare_async"):
        _reference_figures(f, master, "t_con_us", "ratio")
        assert f[f"{master}_t_con_us"] >= 0.9 * 830, master


@pytest.mark.parametrize(("baud", "floor_us"), [(1_000_000, 1080.0), (4_000_000, 270.0)])
def test_bench_cycle_of_a_protocol2_robot(
    capsys: pytest.CaptureFixture[str], baud: int, floor_us: float
) -> None:
    robot = str(Path(__file__).resolve().parents[1] / "config" / "robot-xl430.yaml")
    f = _json(["bench", "cycle", "--robot", robot, "--count", "5", "--baud", str(baud)], capsys)
    assert (f["protocol"], f["model"], f["group_read"]) == (2, "xl430-w250", "fast")
    assert (f["servos_written"], f["femurs_read"], f["baudrate"]) == (9, 3, baud)
    # SYNC WRITE of 9 four-byte set points (10 + 4 + 9 x 5 bytes) + one FAST SYNC READ of 3
    # femurs (request 10 + 4 + 3, reply 8 + 3 x 8): 108 bytes
    assert f["wire_floor_us"] == pytest.approx(floor_us)
    assert f["t_con_us"] >= 0.9 * floor_us and f["ratio"] == pytest.approx(
        f["t_con_us"] / floor_us)


def _reference_figures(f: dict[str, Any], master: str, median: str, other: str) -> None:
    """A reference master's figures are there and describe replies it got (never NaN)."""
    assert isinstance(f[f"{master}_failures"], int) and f[f"{master}_failures"] >= 0
    value = f[f"{master}_{median}"]
    assert math.isfinite(value) and value > 0, master
    if other == "p99_us":
        assert f[f"{master}_p99_us"] >= value
    if other == "ratio":
        assert f[f"{master}_ratio"] == pytest.approx(value / f["wire_floor_us"])


def test_bench_sim_json(capsys: pytest.CaptureFixture[str]) -> None:
    f = _json(["bench", "sim", "--gait", "tripod", "--seconds", "0.3"], capsys)
    assert f["rtf"] > 0 and f["rtf_cpu"] > 0
    assert f["sim_s"] >= 0.3 and f["ticks"] > 0 and f["fell"] is False


@pytest.mark.parametrize("argv", [
    ["bench", "bus", "--port", "/dev/null", "--count", "0"],
    ["bench", "bus", "--port", "/dev/hexa-no-such-port", "--count", "2"],
    ["bench", "sim", "--seconds", "-1"],
])
def test_user_errors_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    assert "error" in capsys.readouterr().err


def test_swing_servos_follow_the_gait_order() -> None:
    from hexa.config.loader import load_config

    quadruped = load_config(Path(__file__).resolve().parents[1] / "config" / "sim-quadruped.yaml")
    written, femurs = swing_servos("crawl", quadruped.robot)
    assert (len(written), len(femurs)) == (3, 1)
    octopod = load_config(Path(__file__).resolve().parents[1] / "config" / "sim-octopod.yaml")
    written, femurs = swing_servos("tripod", octopod.robot)
    assert (len(written), len(femurs)) == (12, 4)
