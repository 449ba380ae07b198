"""``hexa bench sim --stand``: the twin standing under the runtime (figures' shape only)."""

from __future__ import annotations

import json

import pytest

from hexa.bench import bench_sim
from hexa.cli.main import main


def test_the_standing_twin_ticks_at_t_con_and_sends_nothing() -> None:
    f = bench_sim(stand=True, seconds=0.4)
    assert f["state"] == "standing"
    assert abs(f["sim_s"] - 0.4) < 0.01
    assert f["transactions"] == 0  # no set point changes: no SYNC WRITE
    assert f["rtf_cpu"] > 0 and f["fell"] is False


def test_the_walking_twin_talks_to_its_servos() -> None:
    f = bench_sim("tripod", seconds=0.4)
    assert f["state"] == "walking"
    assert f["transactions"] > 0.4 / 0.004 * 0.5  # a SYNC WRITE most periods


def test_hexa_bench_sim_stand_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "sim", "--stand", "--seconds", "0.3", "--json"]) == 0
    f = json.loads(capsys.readouterr().out)
    assert f["state"] == "standing" and f["transactions"] == 0 and f["rtf_cpu"] > 0
