"""The mock-up mirrored across its centre line (terrain ``mirror``), which
``benchmarks/track_drift.py --mirror`` walks to set each seed's sideways drift against its
mirror image (docs/adaptive.md, *Heading and track hold*)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hexa.errors import ConfigError
from hexa.sim.terrain import load_terrain


def _built(seed: int, **params: object) -> object:
    terrain = load_terrain("mockup", dict(params))
    terrain.build(mujoco.MjSpec(), None, np.random.default_rng(seed))  # type: ignore[arg-type]
    return terrain


def test_the_mirrored_mockup_is_the_same_seeds_track_mirrored_across_its_centre_line() -> None:
    plain, mirrored = _built(3), _built(3, mirror=True)
    rng = np.random.default_rng(0)
    points = rng.uniform((0.3, -0.4), (2.4, 0.4), (400, 2))
    mirror = [mirrored.height_at(x, y) for x, y in points]  # type: ignore[attr-defined]
    plain_heights = [plain.height_at(x, -y) for x, y in points]  # type: ignore[attr-defined]
    assert mirror == pytest.approx(plain_heights, abs=1e-12)
    assert max(abs(m - plain.height_at(x, y))  # type: ignore[attr-defined]
               for m, (x, y) in zip(mirror, points, strict=True)) > 0.01  # not symmetric itself


def test_a_mirror_that_is_not_true_or_false_names_the_terrain_field() -> None:
    with pytest.raises(ConfigError, match="mirror must be true or false") as caught:
        load_terrain("mockup", {"mirror": "yes"})
    assert caught.value.field == "sim.terrain.params"
