from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml

from hexa.config import HexaConfig, RobotDescription, load_config
from hexa.config.loader import check_plugin_names
from hexa.errors import ConfigError
from hexa.plugins import PluginManager

CONFIG_DIR = Path(__file__).resolve().parents[1] / "config"


def write(tmp_path: Path, text: str, name: str = "x.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def error_of(path: Path, **kw: object) -> str:
    with pytest.raises(ConfigError) as info:
        load_config(path, **kw)  # type: ignore[arg-type]
    message = str(info.value)
    assert "\n" not in message
    return message


@pytest.fixture
def examples(tmp_path: Path) -> Path:
    """A copy of config/: the example configs, the shared robot description and the
    calibration files they reference."""
    for path in CONFIG_DIR.glob("*.yaml"):
        shutil.copy(path, tmp_path / path.name)
    return tmp_path


def test_examples_load(examples: Path) -> None:
    flat = load_config(examples / "sim-flat.yaml")
    assert flat.backend.kind == "sim" and flat.gait.name == "tripod"
    assert flat.backend.sim.terrain.name == "flat"
    rough = load_config(examples / "sim-rough.yaml")
    assert rough.gait.name == "adaptive" and rough.gait.params["order"] == "tripod"
    assert rough.gait.t_con_ms == 4.0 and rough.gait.t_des_s == 0.5
    assert rough.run.distance_m == 2.1
    hw = load_config(examples / "hardware.yaml")
    assert hw.backend.kind == "serial" and hw.backend.serial.port == "/dev/ttyUSB0"
    assert hw.serial_baudrate == 1_000_000
    assert flat.robot == rough.robot == hw.robot


def test_empty_file_is_all_defaults(tmp_path: Path) -> None:
    config = load_config(write(tmp_path, ""))
    assert config == HexaConfig()
    assert config.run.duration_s == 30.0 and config.bus.baudrate == 1_000_000
    assert config.body_height_m == config.robot.stance.height


def test_out_of_range_names_file_and_field(tmp_path: Path) -> None:
    path = write(tmp_path, "gait:\n  t_con_ms: 0\n")
    assert error_of(path) == f"{path}: gait.t_con_ms: must be greater than 0"
    path = write(tmp_path, "faults: {drop_rate: 1.5}\n")
    assert error_of(path) == f"{path}: faults.drop_rate: must be less than or equal to 1"


def test_wrong_type(tmp_path: Path) -> None:
    message = error_of(write(tmp_path, "gait: {stride_m: far}\n"))
    assert "gait.stride_m: must be a valid number" in message and "'far'" in message
    message = error_of(write(tmp_path, "backend: {kind: usb}\n"))
    assert "backend.kind: must be 'sim' or 'serial', got 'usb'" in message


def test_unknown_key_lists_allowed(tmp_path: Path) -> None:
    message = error_of(write(tmp_path, "gait: {name: tripod, strid_m: 0.1}\n"))
    assert "gait.strid_m: unknown field (allowed: name, t_con_ms" in message
    assert "x.yaml: colour: unknown field" in error_of(write(tmp_path, "colour: red\n"))


def test_missing_file_and_broken_yaml(tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    assert error_of(missing) == f"{missing}: no such file"
    message = error_of(write(tmp_path, "gait:\n  name: tripod\n bad: [1\n"))
    assert "x.yaml: line 3" in message and "invalid YAML" in message
    message = error_of(write(tmp_path, "gait: {name: a}\ngait: {name: b}\n"))
    assert "key 'gait' given twice (line 2)" in message
    assert "must be a mapping of sections" in error_of(write(tmp_path, "- 1\n- 2\n"))


def test_duplicate_servo_ids(tmp_path: Path) -> None:
    robot = RobotDescription().model_dump(mode="json")
    robot["legs"][1]["coxa"]["id"] = 1
    write(tmp_path, yaml.safe_dump(robot), "robot.yaml")
    message = error_of(write(tmp_path, "robot: robot.yaml\n"))
    assert message.startswith(f"{tmp_path / 'robot.yaml'}: ")
    assert "servo id 1 used by both lf.coxa and lm.coxa" in message


def test_robot_file_errors_name_the_robot_file(tmp_path: Path) -> None:
    write(tmp_path, "links: {femur_length: -1}\n", "robot.yaml")
    message = error_of(write(tmp_path, "robot: robot.yaml\n"))
    assert message == f"{tmp_path / 'robot.yaml'}: links.femur_length: must be greater than 0"
    assert "robot-missing.yaml: no such file" in error_of(
        write(tmp_path, "robot: robot-missing.yaml\n")
    )


def test_inline_robot_error_path(tmp_path: Path) -> None:
    message = error_of(write(tmp_path, "robot:\n  stance: {height: 0}\n"))
    assert "robot.stance.height: must be greater than 0" in message


def test_fault_ids_must_be_in_the_robot(tmp_path: Path) -> None:
    path = write(tmp_path, "faults:\n  silence: [{id: 5, at_s: 3}, {id: 99, at_s: 1}]\n")
    assert error_of(path) == f"{path}: faults.silence[1].id: servo 99 is not in the robot"
    config = load_config(write(tmp_path, "faults: {silence: [{id: 5, at_s: 3.0}]}\n"))
    spec = config.faults.to_spec()
    assert spec.silence[0].id == 5 and spec.silence[0].at_s == 3.0 and spec.active


def test_unreachable_stance(tmp_path: Path) -> None:
    message = error_of(write(tmp_path, "robot: {stance: {height: 0.3, radius: 0.3}}\n"))
    assert "robot.stance: stance is not reachable: leg lf: target" in message
    message = error_of(write(tmp_path, "gait: {body_height_m: 0.25}\n"))
    assert "gait.body_height_m: stance is not reachable" in message


def test_run_needs_a_limit(tmp_path: Path) -> None:
    message = error_of(write(tmp_path, "run: {duration_s: null}\n"))
    assert "run: set at least one of duration_s, distance_m, gait_cycles" in message


def test_overrides_apply_before_validation(tmp_path: Path) -> None:
    path = write(tmp_path, "run: {duration_s: 5}\n")
    config = load_config(
        path, {"run.duration_s": 12.5, "backend.kind": "serial", "backend.serial.port": "/dev/x"}
    )
    assert config.run.duration_s == 12.5 and config.backend.serial.port == "/dev/x"
    message = error_of(path, overrides={"run.duration_s": -1})
    assert "run.duration_s: must be greater than 0" in message


def test_calibration_file_and_overrides(tmp_path: Path) -> None:
    write(tmp_path, "epsilon_ticks: {lf: 7.0, rm: 11.0}\n", "eps.yaml")
    path = write(tmp_path, "calibration: {file: eps.yaml, epsilon_ticks: {rm: 9.0}}\n")
    cal = load_config(path).calibration
    assert cal.epsilon("lf") == 7.0 and cal.epsilon("rm") == 9.0
    assert cal.epsilon("lr") == cal.default_epsilon_ticks
    bad = write(tmp_path, "calibration: {epsilon_ticks: {xx: 3}}\n")
    assert "calibration.epsilon_ticks: unknown leg 'xx'" in error_of(bad)
    write(tmp_path, "- 7\n", "list.yaml")
    listed = write(tmp_path, "calibration: {file: list.yaml}\n")
    assert "list.yaml: epsilon_ticks" in error_of(listed)


def test_unknown_plugin_names_name_the_field(tmp_path: Path) -> None:
    pm = PluginManager(entry_points=False)
    pm.register(
        type("P", (), {"hexa_add_gaits": staticmethod(lambda: {"tripod": dict}),
                       "hexa_add_terrains": staticmethod(lambda: {"flat": dict}),
                       "hexa_add_sinks": staticmethod(lambda: {"mcap": dict})}),
        "p",
    )
    config = load_config(write(tmp_path, "gait: {name: tripod}\n"), plugins=pm)
    check_plugin_names(config, pm)
    path = write(tmp_path, "gait: {name: moonwalk}\n")
    assert error_of(path, plugins=pm) == (
        f"{path}: gait.name: unknown gait 'moonwalk' (available: tripod)"
    )
    path = write(tmp_path, "plugins: {leveler: plane}\n")
    assert "plugins.leveler: unknown leveler 'plane' (available: none installed)" in error_of(
        path, plugins=pm
    )
    path = write(tmp_path, "backend: {sim: {terrain: {name: moon}}}\n")
    assert "backend.sim.terrain.name: unknown terrain 'moon'" in error_of(path, plugins=pm)
    path = write(tmp_path, "plugins: {sinks: [mcap, csv]}\n")
    assert "plugins.sinks[1]: unknown sink 'csv'" in error_of(path, plugins=pm)


def test_configuration_doc_is_generated_from_the_models() -> None:
    from hexa.config.docs import render

    doc = (CONFIG_DIR.parent / "docs" / "configuration.md").read_text()
    assert doc == render(), "regenerate: python -m hexa.config.docs > docs/configuration.md"
    for field in ("t_con_ms", "return_delay_us", "corrupt_rate", "physics_dt", "mount_yaw_deg"):
        assert f"`{field}`" in doc
