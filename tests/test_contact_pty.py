"""``hexa run --port PTY`` of the adaptive gait against ``hexa emulate``: a robot held in the air
strikes nothing; on the real-time twin (``--world``) it strikes only where the twin's foot
touched. Real serial stack, real pty, wall clock: asserted on outcomes, never on latencies."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader

ROOT = Path(__file__).resolve().parent.parent
ROUGH = ROOT / "config" / "sim-rough.yaml"
HEXA = [sys.executable, "-m", "hexa.cli.main"]
LEGS = ("lf", "lm", "lr", "rf", "rm", "rr")


def _config(tmp_path: Path) -> Path:
    """``config/sim-rough.yaml`` with a 20 ms reply margin: on a loaded machine the emulator
    process may answer late, and a late reply must not end the run (nothing here is timed)."""
    import yaml

    data = yaml.safe_load(ROUGH.read_text())
    data["robot"] = str(ROOT / "config" / data["robot"])
    data["calibration"]["file"] = str(ROOT / "config" / data["calibration"]["file"])
    data.setdefault("bus", {}).update({"timeout_margin_ms": 20.0, "retries": 4})
    path = tmp_path / "sim-rough-pty.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _run(link: str, tmp_path: Path, duration_s: float) -> tuple[dict[str, Any], list[dict]]:
    """``hexa run config/sim-rough.yaml --port LINK``: its JSON summary and recorded events."""
    mcap = tmp_path / "run.mcap"
    result = subprocess.run(
        [*HEXA, "run", str(_config(tmp_path)), "--port", link, "--duration", str(duration_s),
         "--telemetry", str(mcap), "--json"],
        capture_output=True, text=True, timeout=180,
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout.strip().splitlines()[-1])
    with mcap.open("rb") as f:
        events = [json.loads(m.data) for _, _, m in make_reader(f).iter_messages(
            topics=["/events"])]
    return summary, events


def _swing_downs(events: list[dict]) -> list[tuple[str, list[str]]]:
    """Each ended swing-down: (leg, the types of the events between its start and its end)."""
    open_: dict[str, list[str]] = {}
    ended = []
    for e in events:
        leg = e.get("leg")
        if e["type"] == "PhaseChange" and e["phase"] == "swing_down":
            open_[leg] = []
        elif e["type"] == "PhaseChange" and leg in open_:
            ended.append((leg, open_.pop(leg)))
        elif leg in open_:
            open_[leg].append(e["type"])
    return ended


@pytest.fixture
def air_link(tmp_path: Path) -> Iterator[str]:
    """``hexa emulate --link PTY --ids 1-18``: servos with no leg and no ground behind them."""
    link = str(tmp_path / "ttyAIR")
    proc = subprocess.Popen([*HEXA, "emulate", "--link", link, "--ids", "1-18"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    try:
        assert link in proc.stdout.readline()
        yield link
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=10)


def test_a_robot_held_in_the_air_strikes_nothing(air_link: str, tmp_path: Path) -> None:
    summary, events = _run(air_link, tmp_path, 6.0)
    assert summary["backend"] == "serial" and "contact" not in summary
    assert summary["foot_strikes"] == 0
    assert not [e for e in events if e["type"] == "FootStrike"]
    ended = _swing_downs(events)
    assert len(ended) >= 3  # at least one tripod step
    assert all("NoGround" in types for _, types in ended)


class _TwinFeet:
    """Samples the real-time twin's feet (monotonic time, touching, clearance) in a thread."""

    def __init__(self, twin: Any, lock: threading.Lock) -> None:
        self.twin, self.lock = twin, lock
        self.samples: list[tuple[float, dict[str, tuple[bool, float]]]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        world = self.twin.twin.world
        while not self._stop.wait(0.002):
            with self.lock:
                feet = {leg: world.foot_truth(leg) for leg in LEGS}
            self.samples.append((time.monotonic(), feet))

    def __enter__(self) -> _TwinFeet:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()

    def near_ground(self, leg: str, t: float, window_s: float, near_m: float) -> bool:
        """The foot touched, or came within ``near_m``, within ``window_s`` of time ``t``."""
        return any(
            feet[leg][0] or feet[leg][1] <= near_m
            for at, feet in self.samples if abs(at - t) <= window_s
        )


def test_on_the_real_time_twin_strikes_are_where_its_feet_touched(tmp_path: Path) -> None:
    from hexa.emulator.pty import PtyEmulator
    from hexa.sim.realtime import RealtimeTwin

    twin = RealtimeTwin.from_config(ROUGH)
    link = str(tmp_path / "ttyTWIN")
    with PtyEmulator(twin.chain, link) as emulator:
        twin.start(emulator.lock)
        try:
            with _TwinFeet(twin, emulator.lock) as feet:
                summary, events = _run(link, tmp_path, 6.0)
        finally:
            twin.stop()
    strikes = [e for e in events if e["type"] == "FootStrike"]
    assert summary["foot_strikes"] == len(strikes) >= 3
    assert "contact" not in summary  # the run itself is on a serial port: no truth there
    # the strike's tick started at its time (the loop's monotonic clock): the twin's foot was
    # on the ground, or within 1 cm of it, within 50 ms of it (a mid-air strike is 6 cm up)
    for strike in strikes:
        assert feet.near_ground(strike["leg"], strike["time"], 0.05, 0.01), strike
