"""Bad input × expected behaviour: every bad config and command line is one line on stderr
naming the field, option or file, exit code 2, no traceback.

Configs go through the real ``hexa run`` (``hexa.cli.main.main``, in process; a few as real
subprocesses to see the whole process exit). The config is rejected before the twin is built.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from hexa.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "config" / "robot.yaml"

CONFIG_CASES = [
    # (case, config text, what the one line must name)
    ("wrong type: number", "gait: {t_con_ms: fast}", "gait.t_con_ms: must be a valid number"),
    ("wrong type: list for number", "run: {duration_s: [1, 2]}", "run.duration_s"),
    ("wrong type: section", "gait: 4", "gait: must be a valid dictionary"),
    ("out of range: t_con", "gait: {t_con_ms: -4}", "gait.t_con_ms: must be greater than 0"),
    ("out of range: return delay", "bus: {return_delay_us: 1000}", "bus.return_delay_us"),
    ("out of range: baud", "bus: {baudrate: 0}", "bus.baudrate: must be greater than 0"),
    ("out of range: drop rate", "faults: {drop_rate: 1.5}", "faults.drop_rate"),
    ("out of range: stride", "gait: {stride_m: 2}", "gait.stride_m"),
    ("no run limit", "run: {duration_s: null}", "run: set at least one of"),
    ("unknown key", "gait: {speed: 3}", "gait.speed: unknown field (allowed: name,"),
    ("unknown section", "gaits: {name: tripod}", "gaits: unknown field"),
    ("unknown key, nested", "faults: {silence: [{id: 5, when: 3}]}", "faults.silence[0].when"),
    ("key given twice", "gait: {name: tripod}\ngait: {name: x}", "key 'gait' given twice"),
    ("unknown gait", "gait: {name: moonwalk}", "gait.name: unknown gait 'moonwalk'"),
    ("unknown sink", "plugins: {sinks: [nosuch]}", "plugins.sinks[0]: unknown sink 'nosuch'"),
    ("unknown leveler", "plugins: {leveler: nosuch}", "plugins.leveler: unknown leveler"),
    ("unknown detector", "plugins: {contact_detector: nosuch}", "plugins.contact_detector"),
    ("unknown terrain", "backend: {sim: {terrain: {name: lava}}}", "backend.sim.terrain.name"),
    ("unknown backend", "backend: {kind: ros}", "backend.kind"),
    ("unreachable stance", "gait: {body_height_m: 0.4}", "gait.body_height_m: stance is not"),
    ("fault on unknown servo", "faults: {silence: [{id: 40, at_s: 1}]}", "faults.silence[0].id"),
    ("unknown calibrated leg", "calibration: {epsilon_ticks: {xx: 3}}",
     "calibration.epsilon_ticks: unknown leg 'xx'"),
    ("broken YAML: unclosed", "gait: {t_con_ms: 4", "invalid YAML"),
    ("broken YAML: tab", "gait:\n\tname: x", "line 2, column 1: invalid YAML"),
    ("not a mapping", "- a\n- b", "must be a mapping of sections, not list"),
    ("missing robot file", "robot: nothere.yaml", "nothere.yaml: no such file"),
]


def hexa(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    try:
        code = main(list(args))
    except SystemExit as exc:
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line(code: int, out: str, err: str, *needles: str) -> str:
    assert code == 2, err
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in lines[0]
    return lines[0]


@pytest.mark.parametrize(("case", "text", "needle"), CONFIG_CASES, ids=[c[0] for c in CONFIG_CASES])
def test_bad_config_is_one_line_naming_file_and_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str, text: str, needle: str
) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text + "\n")
    line = assert_one_line(*hexa(capsys, "run", str(path)), needle)
    assert line.startswith("hexa run: error: ")
    if "robot file" not in case:
        assert str(path) in line


def robot_variant(tmp_path: Path, old: str, new: str) -> Path:
    text = ROBOT.read_text()
    assert old in text
    path = tmp_path / "robot-variant.yaml"
    path.write_text(text.replace(old, new, 1))
    config = tmp_path / "run.yaml"
    config.write_text(f"robot: {path.name}\n")
    return config


@pytest.mark.parametrize(
    ("old", "new", "needles"),
    [
        ("coxa:  {id: 4,", "coxa:  {id: 1,", ("servo id 1 used by both lf.coxa and lm.coxa",)),
        ("height: 0.09 ", "height: 0.5 ", ("robot.stance: stance is not reachable",)),
        ("name: lm", "name: lf", ("leg name 'lf' used twice",)),
        ("femur_length: 0.066", "femur_length: -0.066", ("links.femur_length",)),
        ("mount: [0.0, 0.075, 0.0]", "mount: [0.0, 0.075]", ("legs[1].mount",)),
    ],
    ids=["duplicate servo id", "stance too high", "duplicate leg", "negative length",
         "short vector"],
)
def test_bad_robot_description_names_its_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], old: str, new: str,
    needles: tuple[str, ...],
) -> None:
    config = robot_variant(tmp_path, old, new)
    code, out, err = hexa(capsys, "run", str(config))
    where = "run.yaml" if "stance" in needles[0] else "robot-variant.yaml"
    assert_one_line(code, out, err, where, *needles)


CLI_CASES = [
    (["run", "{cfg}", "--duration", "abc"], "--duration"),
    (["run", "{cfg}", "--duration", "-1"], "--duration"),
    (["run"], "CONFIG"),
    (["run", "{missing}"], "no such file"),
    (["run", "{cfg}", "--bogus"], "--bogus"),
    (["run", "{cfg}", "--port", "/dev/does-not-exist"], "/dev/does-not-exist"),
    (["scan"], "--port"),
    (["scan", "--port", "/dev/does-not-exist"], "/dev/does-not-exist"),
    (["scan", "--port", "loopback:1", "--ids", "0-300"], "--ids"),
    (["scan", "--port", "loopback:1", "--ids", "5-1"], "--ids"),
    (["scan", "--port", "loopback:1", "--ids", "a-b"], "--ids"),
    (["scan", "--port", "loopback:1", "--baud", "fast"], "--baud"),
    (["scan", "--port", "loopback:1", "--baud", "-9600"], "--baud"),
    (["emulate", "--link", "{link}", "--baud", "123"], "--baud"),
    (["emulate", "--link", "{link}", "--faults", "drop=2"], "--faults"),
    (["emulate", "--link", "{link}", "--faults", "nonsense"], "--faults"),
    (["emulate", "--link", "{link}", "--seed", "abc"], "--seed"),
    (["emulate"], "--link"),
    (["emulate", "--link", "/nonexistent-dir/tty"], "/nonexistent-dir/tty"),
    (["nosuchcommand"], "nosuchcommand"),
    ([], "COMMAND"),
]


@pytest.mark.parametrize(("args", "needle"), CLI_CASES, ids=[" ".join(a) or "(none)"
                                                              for a, _ in CLI_CASES])
def test_bad_command_line_is_one_line_naming_the_option(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], needle: str
) -> None:
    cfg = tmp_path / "ok.yaml"
    cfg.write_text("run: {duration_s: 1}\n")
    names = {"cfg": str(cfg), "missing": str(tmp_path / "nope.yaml"),
             "link": str(tmp_path / "tty")}
    argv = [a.format(**names) for a in args]
    assert_one_line(*hexa(capsys, *argv), needle)
    assert not (tmp_path / "tty").exists()


@pytest.mark.parametrize(
    ("text", "needle"),
    [(None, "no such file"), ("gait: {t_con_ms: 4", "invalid YAML"), ("gait: {speed: 3}",
                                                                     "gait.speed")],
    ids=["missing file", "broken YAML", "unknown key"],
)
def test_a_real_process_exits_2_with_one_line(tmp_path: Path, text: str | None,
                                              needle: str) -> None:
    path = tmp_path / "c.yaml"
    if text is not None:
        path.write_text(text + "\n")
    result = subprocess.run(
        [sys.executable, "-m", "hexa.cli.main", "run", str(path)],
        capture_output=True, text=True, timeout=60,
    )
    assert_one_line(result.returncode, result.stdout, result.stderr, str(path), needle)
