"""Recording what a replay needs, and ``hexa render`` drawing it offscreen (EGL)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from hexa.config.loader import apply_overrides, validate
from hexa.config.models import HexaConfig
from hexa.errors import ConfigError
from hexa.render import View, load_replay, render
from hexa.runtime import Robot, run
from hexa.telemetry import McapRecorder

PROBE = """
import os
os.environ["MUJOCO_GL"] = "egl"
import mujoco
m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='.1'/></worldbody></mujoco>")
mujoco.Renderer(m, 32, 32).render()
"""


def _egl() -> str | None:
    """Why offscreen EGL rendering is impossible here, or None if it works."""
    probe = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                           timeout=60, check=False)
    if probe.returncode == 0:
        return None
    last = (probe.stderr.strip().splitlines() or ["unknown error"])[-1]
    return ("no EGL offscreen rendering (apt-get install libegl1 libegl-mesa0 "
            f"libgl1-mesa-dri): {last}")


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A short twin run on the mockup, recorded through the runtime's telemetry."""
    path = tmp_path_factory.mktemp("rec") / "run.mcap"
    data = apply_overrides({}, {"backend.sim.terrain.name": "mockup",
                                "backend.sim.terrain.params": {"spawn_at": 0.0},
                                "backend.sim.seed": 3, "telemetry.pose_rate_hz": 50.0})
    config: HexaConfig = validate(HexaConfig, data, "<test>")

    async def main(robot: Robot) -> None:
        await robot.stand_up()
        await robot.walk(duration_s=0.4)

    run(main, config, telemetry=path)
    return path


def test_a_twin_recording_carries_config_and_qpos(recording: Path) -> None:
    replay = load_replay(recording)
    sim = replay.config.backend.sim
    assert (sim.terrain.name, sim.seed) == ("mockup", 3)
    assert replay.qpos.shape[1] == 7 + 18  # trunk free joint, then the hinges
    assert len(replay.times) >= 20  # 50 Hz over the stand-up and the walk
    assert (replay.times[1:] > replay.times[:-1]).all()
    assert replay.qpos[:, 2].min() > 0.05  # the trunk stands above the ground


def test_a_recording_without_twin_state_is_refused_by_name(tmp_path: Path) -> None:
    path = tmp_path / "empty.mcap"
    with McapRecorder(path) as rec:
        rec.write_metadata("config", {"json": HexaConfig().model_dump_json()})
        rec.write_pose(0.0, (0, 0, 0.1, 0, 0, 0))
    with pytest.raises(ConfigError, match="/twin/qpos"):
        load_replay(path)
    with pytest.raises(ConfigError, match="--out"):
        render(path, tmp_path / "x.avi")
    with pytest.raises(ConfigError, match="--width"):
        View(width=33).check()


def test_hexa_render_writes_a_gif_of_the_run(recording: Path, tmp_path: Path) -> None:
    reason = _egl()
    if reason is not None:
        pytest.skip(reason)
    out = tmp_path / "run.gif"
    env = {**os.environ, "MUJOCO_GL": "egl"}
    done = subprocess.run(
        [sys.executable, "-m", "hexa.cli.main", "render", str(recording), "--out", str(out),
         "--fps", "4", "--width", "96", "--height", "64", "--speed", "2"],
        capture_output=True, text=True, timeout=120, env=env, check=False,
    )
    assert done.returncode == 0, done.stderr
    from PIL import Image, ImageStat

    with Image.open(out) as gif:
        frames = int(getattr(gif, "n_frames", 1))
        assert gif.size == (96, 64)
        assert frames >= 2
        gif.seek(frames - 1)
        spread = ImageStat.Stat(gif.convert("L")).stddev[0]
    assert spread > 5  # a scene, not a blank frame
