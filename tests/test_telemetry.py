from __future__ import annotations

import io
import json
import logging
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader

from hexa.config.robot import RobotDescription
from hexa.errors import ConfigError
from hexa.events import EventBus, FootStrike, PhaseChange
from hexa.log import configure, get_logger
from hexa.plugins import PluginManager
from hexa.telemetry import McapRecorder, Recording, SinkGroup, record_events, summarize
from hexa.telemetry.recorder import Sink, quaternion

ROBOT = RobotDescription()


def strike(t: float) -> FootStrike:
    return FootStrike(
        time=t, leg="lf", servo_id=2, position=600.0, expected=620.0, error=20.0, threshold=8.0
    )


def fill(rec: McapRecorder, steps: int = 100) -> None:
    rec.write_metadata("config", {"gait": "tripod"})
    for k in range(steps):
        t = k * 0.01
        for sid in (1, 2, 3):
            rec.write_servo(t, sid, set_point=512 + k, position=510.0 + k)
        rec.write_pose(t, (0.001 * k, 0.0, 0.09, 0.0, 0.0, 0.0))
        rec.write_imu(t, (0.0, 0.0, 9.81), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
        if k % 10 == 0:
            rec.write_bus_stats(t, {"transactions": k, "timeouts": 0, "corrupt": 1, "retries": 1})
    rec.write_event(strike(0.5))
    rec.write_event(PhaseChange(time=0.6, leg="lf", phase="stance"))


def test_recording_is_standard_mcap_with_json_schemas(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    with McapRecorder(path, robot=ROBOT) as rec:
        fill(rec)
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        assert {s.encoding for s in summary.schemas.values()} == {"jsonschema"}
        assert {c.message_encoding for c in summary.channels.values()} == {"json"}
        topics = {c.topic for c in summary.channels.values()}
        assert topics == {"/servo/1", "/servo/2", "/servo/3", "/trunk/pose", "/imu",
                          "/bus/stats", "/events"}
        for schema in summary.schemas.values():
            assert json.loads(schema.data)["type"] == "object"
        servo2 = [json.loads(m.data) for _, c, m in reader.iter_messages(topics=["/servo/2"])]
    assert servo2[0] == {"id": 2, "leg": "lf", "joint": "femur", "set_point": 512,
                         "position": 510.0, "error": -2.0}
    assert len(servo2) == 100


def test_summary_counts_channels_events_bus_and_distance(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    with McapRecorder(path, robot=ROBOT) as rec:
        fill(rec)
    s = summarize(path)
    assert s["complete"] is True
    assert s["channels"]["/servo/1"] == 100 and s["channels"]["/bus/stats"] == 10
    assert s["events"] == {"FootStrike": 1, "PhaseChange": 1}
    assert s["duration_s"] == pytest.approx(0.99)
    assert s["bus"]["transactions"] == 90
    assert s["distance_m"] == pytest.approx(0.099)
    assert s["metadata"] == ["config"]


def test_rates_thin_channels_but_never_events(tmp_path: Path) -> None:
    path = tmp_path / "thin.mcap"
    with McapRecorder(path, rates={"servo": 10.0, "pose": 20.0, "imu": None}) as rec:
        fill(rec)
        for _k in range(5):
            rec.write_event(strike(0.9))
    s = summarize(path)
    assert s["channels"]["/servo/1"] == 10
    assert s["channels"]["/trunk/pose"] == 20
    assert s["channels"]["/imu"] == 100
    assert s["events"]["FootStrike"] == 6


WRITER = """
import sys
from hexa.telemetry import McapRecorder
rec = McapRecorder(sys.argv[1], chunk_size=1024, flush_interval_s=1e9)
n = 0
for k in range(2000):
    rec.write_servo(k * 0.004, 1 + k % 18, set_point=512.0, position=500.0 + k % 7)
    n += 1
print(n, flush=True)
sys.stdin.read()
"""


def test_killed_writer_loses_at_most_the_last_chunk(tmp_path: Path) -> None:
    path = tmp_path / "crash.mcap"
    child = subprocess.Popen(
        [sys.executable, "-c", WRITER, str(path)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout is not None
        written = int(child.stdout.readline())
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
    recording = Recording(path)
    times = [m.time for m in recording.messages()]
    assert recording.complete is False
    per_chunk = 1024 // 60 + 2  # a servo message is about 60 bytes on the wire
    assert written - per_chunk <= len(times) <= written
    assert times == sorted(times)
    assert summarize(path)["complete"] is False


def test_torn_last_chunk_is_skipped(tmp_path: Path) -> None:
    path = tmp_path / "torn.mcap"
    rec = McapRecorder(path, chunk_size=512)
    for k in range(300):
        rec.write_servo(k * 0.01, 1, set_point=512.0, position=512.0)
    rec.close()
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    last = summary.chunk_indexes[-1]
    path.write_bytes(path.read_bytes()[: last.chunk_start_offset + last.chunk_length // 2])
    recording = Recording(path)
    count = sum(1 for _ in recording.messages())
    assert 0 < count < 300 and not recording.complete and recording.error


def test_not_an_mcap_file(tmp_path: Path) -> None:
    bogus = tmp_path / "x.mcap"
    bogus.write_text("hello world, not mcap at all")
    with pytest.raises(ConfigError, match="not an MCAP file"):
        summarize(bogus)
    with pytest.raises(ConfigError, match="no such file"):
        summarize(tmp_path / "missing.mcap")


async def test_events_from_the_bus_reach_every_sink(tmp_path: Path) -> None:
    import asyncio

    a, b = McapRecorder(tmp_path / "a.mcap"), McapRecorder(tmp_path / "b.mcap")
    group = SinkGroup([a, b])
    assert isinstance(a, Sink) and isinstance(group, Sink)
    bus = EventBus()
    task = asyncio.create_task(record_events(bus.subscribe(), group))
    bus.publish(strike(1.0))
    bus.publish(PhaseChange(time=1.1, leg="lf", phase="swing_up"))
    bus.close()
    await task
    group.write_pose(1.2, (0, 0, 0.09, 0, 0, 0))
    group.close()
    for name in ("a.mcap", "b.mcap"):
        assert summarize(tmp_path / name)["events"] == {"FootStrike": 1, "PhaseChange": 1}


def test_mcap_sink_plugin_is_registered(tmp_path: Path) -> None:
    pm = PluginManager()
    _factory, dist = pm.registry("sink")["mcap"]
    assert dist == "hexa"
    sink = pm.create("sink", "mcap", path=tmp_path / "p.mcap", robot=ROBOT)
    sink.write_event(strike(0.0))
    sink.close()
    assert summarize(tmp_path / "p.mcap")["events"] == {"FootStrike": 1}


def test_quaternion_of_yaw() -> None:
    x, y, z, w = quaternion(0.0, 0.0, 1.0)
    assert (x, y) == (0.0, 0.0) and z == pytest.approx(0.4794255) and w == pytest.approx(0.8775826)


def test_cli_summary(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from hexa.cli.main import main

    path = tmp_path / "run.mcap"
    with McapRecorder(path, robot=ROBOT) as rec:
        fill(rec)
    assert main(["telemetry", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["events"]["FootStrike"] == 1
    assert main(["telemetry", str(path)]) == 0
    out = capsys.readouterr().out
    assert "distance" in out and "/servo/1" in out and "FootStrike" in out
    assert main(["telemetry", str(tmp_path / "nope.mcap")]) == 2
    assert "nope.mcap: no such file" in capsys.readouterr().err


def test_log_json_lines_off_a_terminal() -> None:
    stream = io.StringIO()
    configure(logging.INFO, stream=stream)
    log = get_logger("hexa.test", run=3)
    log.info("stood_up", height_m=0.09)
    log.debug("hidden")
    line = json.loads(stream.getvalue().strip())
    assert line["event"] == "stood_up" and line["height_m"] == 0.09 and line["run"] == 3
    assert line["level"] == "info" and line["logger"] == "hexa.test"


def test_log_console_renderer_when_asked() -> None:
    stream = io.StringIO()
    configure("debug", fmt="console", stream=stream)
    get_logger("x").debug("walking", speed=0.01)
    text = stream.getvalue()
    assert "walking" in text and "speed" in text and not text.lstrip().startswith("{")
    configure(stream=io.StringIO())
