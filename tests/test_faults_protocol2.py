"""Fault injection on Protocol 2.0 and recovery from a latched hardware error, on both
protocols.

- overload=ID@T on an X-series line: Hardware Error Status bit 5 at T, torque off, Alert on
  every status; REBOOT clears it for good. With for_s a servo rebooted within it latches again.
- silence / corrupt on Protocol 2.0: READ times out / fails its CRC; a FAST SYNC READ over a
  silent servo fails (the control loop then reads singly).
- ``hexa emulate --model xl430-w250 --faults``: ``hexa servo info`` reads the latched status.
- ``hexa run`` on the XL430 twin with faults.overload: exit 1, the watchdog names Hardware Error
  Status overload; with safety.reboot_on_error the servo is rebooted once unloaded and the
  walk goes on (exit 0).
- ``hexa run`` on the AX-12A twin, an Overload lasting 0.1 s, safety.reboot_on_error: Torque
  Limit restored once unloaded, the walk goes on; an Overload that stays exhausts
  max_recoveries and stops the run.
"""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

import pytest
from test_bringup_tools import PATIENT, emulated, hexa

from hexa.bus import Bus
from hexa.cli.main import main
from hexa.emulator.chain2 import Protocol2Chain
from hexa.emulator.faults import install_faults
from hexa.emulator.faults2 import OVERLOAD_BIT
from hexa.errors import BusTimeout, CorruptReply, ProtocolError
from hexa.faults import FaultSpec, TimedFault
from hexa.protocol.codec import PROTOCOL2
from hexa.protocol.errors import ALERT
from hexa.servo.models import XL430_W250
from hexa.sim.virtual_time import run_virtual
from hexa.transports.loopback import LoopbackTransport

ROOT = Path(__file__).resolve().parents[1]
BAUD = 1_000_000


def x_chain(spec: FaultSpec) -> Protocol2Chain:
    chain = Protocol2Chain.of_model(XL430_W250, [1, 2, 3], BAUD)
    for servo in chain.servos:
        servo.set("TORQUE_ENABLE", 1)
    install_faults(chain, spec, seed=1)
    return chain


def x_bus(chain: Protocol2Chain) -> Bus:
    return Bus(LoopbackTransport(chain), codec=PROTOCOL2, control_table=XL430_W250.table)


def test_an_injected_overload_latches_cuts_torque_and_a_reboot_clears_it() -> None:
    chain = x_chain(FaultSpec(overload=(TimedFault(2, 0.5),)))

    async def main_() -> list[tuple[int, int, int]]:
        seen = []
        async with x_bus(chain) as bus:
            for until in (0.1, 0.6, None, 2.0):
                if until is None:
                    await bus.reboot(2)
                else:
                    await asyncio.sleep(until - asyncio.get_running_loop().time())
                status = await bus.read(2, "HARDWARE_ERROR_STATUS")
                seen.append((status, bus.last_error(2) & ALERT,
                             await bus.read(2, "TORQUE_ENABLE")))
        return seen

    before, latched, rebooted, later = run_virtual(main_())
    assert before == (0, 0, 1)
    assert latched == (OVERLOAD_BIT, ALERT, 0)  # torque off: the Shutdown mask has bit 5
    assert rebooted == (0, 0, 0) and later == (0, 0, 0)  # latched once: cleared for good
    assert chain.faults is not None and chain.faults.injected["overload"] == 1


def test_an_overload_lasting_for_s_latches_again_after_an_early_reboot() -> None:
    chain = x_chain(FaultSpec(overload=(TimedFault(2, 0.2, for_s=1.0),)))

    async def main_() -> list[int]:
        statuses = []
        async with x_bus(chain) as bus:
            for at in (0.3, 1.5):
                await asyncio.sleep(at - asyncio.get_running_loop().time())
                await bus.reboot(2)
                statuses.append(await bus.read(2, "HARDWARE_ERROR_STATUS"))
        return statuses

    assert run_virtual(main_()) == [OVERLOAD_BIT, 0]  # within for_s: latched again


def test_silence_and_corruption_on_a_protocol_2_line() -> None:
    silent = x_chain(FaultSpec(silence=(TimedFault(2, 0.0),)))
    garbled = x_chain(FaultSpec(corrupt_rate=1.0))

    async def main_() -> None:
        await asyncio.sleep(0.001)
        async with x_bus(silent) as bus:
            assert await bus.read(1, "PRESENT_POSITION") == 2048
            with pytest.raises(BusTimeout):
                await bus.read(2, "PRESENT_POSITION")
            position = XL430_W250.table.PRESENT_POSITION
            with pytest.raises((BusTimeout, CorruptReply, ProtocolError)):
                await bus.sync_read_bytes(position.address, 4, [1, 2, 3], fast=True)
        async with x_bus(garbled) as bus:
            with pytest.raises(CorruptReply):
                await bus.read(1, "PRESENT_POSITION")

    run_virtual(main_())


def test_hexa_emulate_latches_the_injected_overload(tmp_path: Path) -> None:
    with emulated(tmp_path, "--ids", "1-2", "--model", "xl430-w250",
                  "--faults", "overload=2@0") as link:
        result = hexa("servo", "info", "--port", link, "--id", "2", "--json", *PATIENT)
        assert result.returncode == 0, result.stderr
        assert json.loads(result.stdout)["registers"]["HARDWARE_ERROR_STATUS"] == OVERLOAD_BIT


# -- hexa run on the twin ----------------------------------------------------------------------


def flat_run(tmp_path: Path, robot: str, faults: str, extra: str = "") -> Path:
    """The tripod on the flat twin of ``robot`` with ``faults`` (a YAML mapping)."""
    config = tmp_path / "run.yaml"
    config.write_text(
        f"robot: {ROOT / 'config' / robot}\n"
        "backend: {kind: sim, sim: {terrain: {name: flat}}}\n"
        "gait: {name: tripod, t_con_ms: 10.0, stride_m: 0.04}\n"
        f"faults: {faults}\n" + extra
    )
    return config


def run_json(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, dict[str, object],
                                                                       str]:
    code = main(["run", *args, "--json"])
    out, err = capsys.readouterr()
    return code, json.loads(out.strip().splitlines()[-1]), err


def recovered_lines(err: str) -> list[str]:
    """The messages of the run's ``recovered`` faults (JSON log lines on stderr)."""
    found = []
    for line in err.splitlines():
        if line.startswith("{") and '"recovered"' in line:
            found.append(str(json.loads(line).get("message")))
    return found


def test_hexa_run_names_the_latched_hardware_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = flat_run(tmp_path, "robot-xl430.yaml", "{overload: [{id: 2, at_s: 2.0}]}")
    code, summary, err = run_json(capsys, str(config), "--duration", "5")
    assert code == 1 and summary["reason"] == "fault"
    assert "servo 2 (lf.femur): Hardware Error Status overload" in str(summary["message"])
    assert "hexa run: safe stop: servo 2 (lf.femur): Hardware Error Status overload" in err


def test_hexa_run_reboots_the_x_series_servo_once_unloaded_and_walks_on(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = flat_run(tmp_path, "robot-xl430.yaml", "{overload: [{id: 2, at_s: 2.0}]}",
                      "safety: {reboot_on_error: true}\n")
    code, summary, err = run_json(capsys, str(config), "--duration", "9",
                                  "--log-level", "debug", "--log-format", "json")
    assert code == 0 and summary["reason"] == "done" and not summary["fell"], err[-2000:]
    lines = recovered_lines(err)
    assert len(lines) == 1, lines
    assert "Hardware Error Status overload" in lines[0]
    assert "servo 2 (lf.femur) rebooted once unloaded" in lines[0]
    # it walked on: a healthy 9 s walks 4 cycles, 0.137 m; the recovery (limp leg back to its
    # set point, every foot squared) takes most of the rest
    assert summary["gait_cycles"] == 1 and float(str(summary["distance_m"])) > 0.03


def test_hexa_run_restores_the_ax12a_once_the_load_goes_and_walks_on(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The AX-12A branch: the injected Overload lasts 0.1 s (the load goes); its Shutdown
    zeroed Torque Limit, which the recovery writes back from Max Torque."""
    config = flat_run(tmp_path, "robot.yaml", "{overload: [{id: 5, at_s: 2.0, for_s: 0.1}]}",
                      "safety: {reboot_on_error: true}\n")
    code, summary, err = run_json(capsys, str(config), "--duration", "6",
                                  "--log-level", "debug", "--log-format", "json")
    assert code == 0 and summary["reason"] == "done" and not summary["fell"], err[-2000:]
    lines = recovered_lines(err)
    assert len(lines) == 1, lines
    assert "servo 5 (lm.femur): OVERLOAD reported" in lines[0]
    assert "servo 5 (lm.femur) Torque Limit restored to 1023 once unloaded" in lines[0]


def test_an_ax12a_overload_that_stays_exhausts_the_recoveries(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = flat_run(tmp_path, "robot.yaml", "{overload: [{id: 5, at_s: 2.0}]}",
                      "safety: {reboot_on_error: true, max_recoveries: 1}\n")
    code, summary, err = run_json(capsys, str(config), "--duration", "8",
                                  "--log-level", "debug", "--log-format", "json")
    assert code == 1 and summary["reason"] == "fault"
    assert len(recovered_lines(err)) == 1
    assert "servo 5 (lm.femur): OVERLOAD reported" in str(summary["message"])
