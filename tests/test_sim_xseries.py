"""The twin for a Protocol 2.0 robot: XL430-W250 servos on a Protocol 2.0 line, moved by the
X-series law in the MuJoCo world."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

import numpy as np
import pytest

from hexa.bus import Bus
from hexa.cli.main import main
from hexa.config.robot import RobotDescription
from hexa.events import Fault
from hexa.protocol.codec import PROTOCOL2
from hexa.runtime.robot import Robot
from hexa.runtime.runner import run, session
from hexa.runtime.summary import RunSummary
from hexa.servo.models import XL430_W250
from hexa.servo.xseries import OVERLOAD_BIT, XSeriesBank
from hexa.sim.twin import Twin
from hexa.sim.virtual_time import run_virtual

ROOT = Path(__file__).resolve().parents[1]
XL430_ROBOT = RobotDescription(servo="xl430-w250")


def flat_config(tmp_path: Path, extra: str = "") -> Path:
    """A run of the XL430 hexapod's tripod on the flat twin (``extra``: more YAML lines)."""
    config = tmp_path / "xl430-flat.yaml"
    config.write_text(
        f"robot: {ROOT / 'config/robot-xl430.yaml'}\n"
        "backend: {kind: sim, sim: {terrain: {name: flat}}}\n"
        "gait: {name: tripod, t_con_ms: 10.0, stride_m: 0.04}\n" + extra
    )
    return config


@pytest.fixture(scope="module")
def twin() -> Twin:
    return Twin(XL430_ROBOT)


def test_the_twin_steps_the_x_series_law_and_stands(twin: Twin) -> None:
    world = twin.world
    assert isinstance(world.law, XSeriesBank) and world.servo_model is XL430_W250
    assert not world.compiled  # the compiled loop carries the AX-12A law only
    error = np.abs(world.positions() - world.stance_ticks)
    assert error.max() < 40  # ticks (3.5 deg): the P loop's error under the trunk's weight
    assert world.trunk_position()[2] == pytest.approx(XL430_ROBOT.stance.height, abs=0.01)


def test_a_protocol_2_master_reads_what_the_world_holds(twin: Twin) -> None:
    async def main_() -> list[int]:
        async with Bus(twin.transport(), codec=PROTOCOL2,
                       control_table=XL430_W250.table) as bus:
            model = await bus.read(1, "MODEL_NUMBER")
            assert model == 1060
            return [await bus.read(sid, "PRESENT_POSITION") for sid in (1, 2, 3)]

    present = run_virtual(main_(), advance=twin.advance)
    world = twin.world
    expected = [round(float(world.positions()[world.rm.servo_ids.index(s)])) for s in (1, 2, 3)]
    assert present == pytest.approx(expected, abs=1)


def test_an_output_held_at_its_limit_latches_overload_and_torque_goes_off() -> None:
    twin = Twin(XL430_ROBOT)
    servo = twin.x_servos[1]  # lf femur: it carries the trunk
    servo.set("PWM_LIMIT", 40)  # 4.5 % of full drive: it cannot hold the leg
    pwm = XL430_W250.table.PWM_LIMIT
    twin.x_shaft.on_write(servo, pwm.address, pwm.size, twin.world.time)
    twin.x_shaft.refresh(twin.world.time + 0.5)
    assert servo.get("HARDWARE_ERROR_STATUS") == 0
    twin.x_shaft.refresh(twin.world.time + 1.0)
    assert servo.get("HARDWARE_ERROR_STATUS") & OVERLOAD_BIT
    assert servo.get("TORQUE_ENABLE") == 0 and not twin.world.law.enabled[1]
    assert servo.alert()  # the Alert bit rides on its status packets now


def test_hexa_run_walks_the_xl430_hexapod_on_the_flat_twin(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = flat_config(tmp_path)
    assert main(["run", str(config), "--duration", "4", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert not summary["fell"] and summary["bus"]["failures"] == 0
    assert summary["distance_m"] > 0.04  # at least one stride forward


def test_the_watchdog_names_a_latched_hardware_error(tmp_path: Path) -> None:
    """A femur that cannot hold its share (PWM Limit 4.5 %) latches Overload a second later;
    the run's watchdog sees the Alert bit, reads Hardware Error Status and stops by name."""
    config = flat_config(tmp_path, "run: {duration_s: 6.0}\n")

    async def main_(robot: Robot) -> RunSummary:
        twin = robot.backend.twin
        assert twin is not None
        femur = twin.x_servos[1]  # lf.femur, servo 2
        femur.set("PWM_LIMIT", 40)
        pwm = XL430_W250.table.PWM_LIMIT
        twin.x_shaft.on_write(femur, pwm.address, pwm.size, twin.world.time)
        return await session(robot)

    summary = run(main_, config)
    assert summary.reason == "fault"
    assert "servo 2 (lf.femur): Hardware Error Status overload" in summary.message


def test_with_reboot_on_error_the_servo_is_rebooted_once_unloaded_and_the_walk_goes_on(
    tmp_path: Path,
) -> None:
    config = flat_config(tmp_path, "run: {duration_s: 8.0}\n"
                         "safety: {reboot_on_error: true}\n")

    async def main_(robot: Robot) -> tuple[RunSummary, list[Fault], int]:
        twin = robot.backend.twin
        assert twin is not None
        femur = twin.x_servos[1]  # lf.femur, servo 2
        pwm = XL430_W250.table.PWM_LIMIT

        def pwm_limit(value: int) -> None:
            femur.set("PWM_LIMIT", value)
            twin.x_shaft.on_write(femur, pwm.address, pwm.size, twin.world.time)

        async def cause_goes_once_latched() -> None:
            while not femur.get("HARDWARE_ERROR_STATUS"):
                await asyncio.sleep(0.02)
            pwm_limit(885)  # what overloaded it is gone: the servo may be rebooted

        faults = robot.events.subscribe(Fault)
        pwm_limit(40)
        watcher = asyncio.ensure_future(cause_goes_once_latched())
        summary = await session(robot)
        watcher.cancel()
        return summary, faults.drain(), femur.get("HARDWARE_ERROR_STATUS")

    summary, faults, status = run(main_, config)
    recovered = [f for f in faults if f.kind == "recovered"]
    assert summary.reason == "done" and not summary.fell, summary.message
    assert len(recovered) == 1 and recovered[0].servo_id == 2
    assert "Hardware Error Status overload" in recovered[0].message
    assert "servo 2 (lf.femur) rebooted once unloaded" in recovered[0].message
    assert status == 0  # REBOOT cleared it


def test_start_up_writes_an_x_series_eeprom_register_with_torque_off(tmp_path: Path) -> None:
    """Return Delay Time 0 differs from the servos' 250: written, after Torque Enable 0 (the
    EEPROM refuses writes with torque on); the lifecycle then stands the robot up."""
    config = flat_config(tmp_path, "bus: {return_delay_us: 0}\n")

    async def main_(robot: Robot) -> tuple[list[int], float]:
        twin = robot.backend.twin
        assert twin is not None
        delays = [s.get("RETURN_DELAY_TIME") for s in twin.x_servos]
        await robot.stand_up()
        return delays, float(twin.world.trunk_position()[2])

    delays, height = run(main_, config)
    assert delays == [0] * 18
    assert height == pytest.approx(XL430_ROBOT.stance.height, abs=0.01)


def test_the_predictive_detector_follows_the_xl430_law_in_a_free_swing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`hexa calibrate` of the XL430 mock-up config: the femur lags its set point by some 160
    ticks in a free swing-down (the default D gain), but the predictive detector's model of the
    X-series law by a few ticks only; the position-error detector's median is that lag."""
    config = ROOT / "config" / "sim-xl430-rough.yaml"
    medians = {}
    for detector in ("predictive", "position-error"):
        out = tmp_path / f"{detector}.yaml"
        args = ["calibrate", str(config), "--leg", "lf", "--swings", "1", "--json",
                "--out", str(out)]
        if detector == "position-error":
            args += ["--margin", "30"]
            text = config.read_text().replace("contact_detector: predictive",
                                              "contact_detector: position-error")
            text = "\n".join(line for line in text.splitlines() if "dt_s:" not in line)
            config_pe = tmp_path / "sim-xl430-pe.yaml"
            config_pe.write_text(text.replace("robot: robot-xl430.yaml",
                                              f"robot: {ROOT / 'config/robot-xl430.yaml'}"))
            args[1] = str(config_pe)
        assert main(args) == 0
        result = json.loads(capsys.readouterr().out)
        medians[detector] = result["legs"]["lf"]["median_ticks"]
        assert result["setup"]["detector"] == detector
    assert medians["predictive"] < 6
    assert 120 < medians["position-error"] < 200
