"""``hexa bench sim --stand``: the twin standing under the runtime (figures' shape only)."""

from __future__ import annotations

from hexa.bench import bench_sim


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
