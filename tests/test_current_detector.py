"""The ``present-current`` contact detector: Present Current read with each position (one
block per servo, or one FAST SYNC READ), judged against the twin's contact truth."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hexa.bus import Bus
from hexa.cli.main import main
from hexa.config.robot import RobotDescription
from hexa.emulator.chain2 import Protocol2Chain
from hexa.protocol.codec import PROTOCOL2
from hexa.runtime.control_loop import ControlLoop, Tick
from hexa.runtime.joints import JointTable
from hexa.servo.models import XM430_W350
from hexa.sim.virtual_time import run_virtual
from hexa.transports.loopback import LoopbackTransport

ROOT = Path(__file__).resolve().parents[1]
XM430 = ROOT / "config" / "robot-xm430.yaml"


@pytest.mark.parametrize("group_read", ["single", "fast", "sync"])
def test_the_control_loop_reads_present_current_with_each_position(group_read: str) -> None:
    robot = RobotDescription(servo="xm430-w350")
    chain = Protocol2Chain.of_model(XM430_W350, robot.servo_ids, 1_000_000)
    chain.servo(2).set("PRESENT_CURRENT", -37)  # 2.69 mA each, signed
    chain.servo(5).set("PRESENT_POSITION", 2100)

    async def main_() -> Tick:
        joints = JointTable(robot)
        bus = Bus(LoopbackTransport(chain), codec=PROTOCOL2, control_table=XM430_W350.table)
        loop = ControlLoop(bus, joints, 0.004, group_read=group_read,  # type: ignore[arg-type]
                           present_registers=("PRESENT_CURRENT",))
        async with bus, loop:
            return await loop.next_tick(read=[2, 5, 8])

    tick = run_virtual(main_())
    assert tick.positions == {2: 2048, 5: 2100, 8: 2048}
    assert tick.present == {"PRESENT_CURRENT": {2: -37, 5: 0, 8: 0}}
    assert set(tick.read_at) == {2, 5, 8}


def run_config(tmp_path: Path, robot: Path, extra: str) -> Path:
    config = tmp_path / "run.yaml"
    config.write_text(
        f"robot: {robot}\n"
        "backend: {kind: sim, sim: {terrain: {name: flat}}}\n"
        "bus: {return_delay_us: 0, group_read: fast}\n"
        "gait: {name: adaptive, t_con_ms: 4.0, stride_m: 0.04, body_height_m: 0.12,\n"
        "       swing_height_m: 0.065, swing_up_s: 0.3,\n"
        "       params: {reads: [femur], press_ticks: 12}}\n" + extra
    )
    return config


def test_hexa_run_strikes_on_present_current_only_on_contact(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The XM430 hexapod on the flat twin, ε 250 mA: every strike the detector sees is a
    foot on the ground by the twin's truth, and no swing-down reaches the bottom unseen."""
    config = run_config(tmp_path, XM430, "plugins: {contact_detector: present-current}\n"
                        "calibration: {default_epsilon_ticks: 250.0}\n")
    assert main(["run", str(config), "--duration", "6", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    contact = summary["contact"]
    assert contact["strikes"] >= 6 and contact["false"] == 0 and contact["missed"] == 0
    assert not summary["fell"] and summary["distance_m"] > 0.02


def test_a_servo_without_current_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = run_config(tmp_path, ROOT / "config" / "robot-xl430.yaml",
                        "plugins: {contact_detector: present-current}\n")
    assert main(["run", str(config), "--duration", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "plugins.contact_detector" in err
    assert "XL430-W250, which reports no PRESENT_CURRENT" in err


def test_hexa_calibrate_measures_eps_in_ma(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Calibrated the same way as the position detectors: free swings, median + margin, in the
    detector's unit (a free swing's current along the swing-down stays near zero)."""
    out = tmp_path / "thresholds.yaml"
    config = ROOT / "config" / "sim-xm430-rough.yaml"
    assert main(["calibrate", str(config), "--leg", "lf", "--swings", "1", "--margin", "150",
                 "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "lf: eps" in printed and " mA (median " in printed
    assert "+ 150 mA." in out.read_text().splitlines()[0]
    assert main(["calibrate", str(config), "--leg", "lf", "--swings", "1", "--json",
                 "--out", str(out)]) == 0
    leg = json.loads(capsys.readouterr().out)["legs"]["lf"]
    assert abs(leg["median_ticks"]) < 40 and leg["max_ticks"] < 140
