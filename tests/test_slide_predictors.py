"""``benchmarks/slide_predictors.py`` judges a fit on held-out steps (docs/adaptive.md, *Heading
and track hold*): a predictor that carries the slide scores R² 1 and leaves nothing of it, one
that does not scores about 0 and leaves it all."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
import slide_predictors


def _rows(seed0: int, rng: np.random.Generator) -> list[dict[str, float]]:
    rows = []
    for k in range(400):
        slope = float(rng.normal(0.0, 0.05))
        row = {name: float(rng.normal()) for name in slide_predictors.ROBOT}
        row.update(seed=seed0 + k // 40, cross_slope=slope, slide=0.1 * slope + 0.001,
                   feet_spread=float(rng.normal()))
        rows.append(row)
    return rows


def test_a_predictor_that_carries_the_slide_explains_it_and_noise_does_not() -> None:
    rng = np.random.default_rng(0)
    result = slide_predictors.judge(_rows(10, rng), _rows(0, rng))
    assert result["cross_slope"]["r2"] > 0.999
    assert result["cross_slope"]["rms_left_cm"] < 0.01
    assert abs(result["feet_spread"]["r2"]) < 0.05
    assert result["feet_spread"]["rms_left_cm"] > 0.5 * result["rms_true_cm"]
    assert sorted(result["true_cm"]) == list(range(10))
