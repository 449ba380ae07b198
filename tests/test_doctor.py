"""hexa doctor against the pty emulator: servos with the default return delay are fixed to 0,
a level-0 servo is brought to 1, the latency-timer check is not applicable on a pty."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import pytest

from hexa.cli.main import main
from hexa.doctor import check_latency_timer, diagnose
from hexa.emulator import ServoChain
from hexa.emulator.pty import PtyEmulator


@pytest.fixture
def chain() -> ServoChain:
    return ServoChain.kinematic([1, 2, 3])


@pytest.fixture
def link(tmp_path: Path, chain: ServoChain) -> Iterator[str]:
    path = str(tmp_path / "ttyAX")
    with PtyEmulator(chain, path, wire_timing=False):
        yield path


def _by(checks: list, check: str) -> dict[str, str]:
    return {c.target: c.status for c in checks if c.check == check}


async def test_finds_the_default_return_delay_and_fixes_it(link: str, chain: ServoChain) -> None:
    found = await diagnose(link, ids=[1, 2, 3, 4])
    assert _by(found, "return-delay") == dict.fromkeys(("servo 1", "servo 2", "servo 3"),
                                                        "needs-fix")
    assert [c.found for c in found if c.check == "return-delay"] == ["250 (500 us)"] * 3
    (latency,) = [c for c in found if c.check == "usb-latency-timer"]
    assert latency.status == "n/a" and "pseudo-terminal" in latency.detail
    assert all(s.get("RETURN_DELAY_TIME") == 250 for s in chain.servos)

    fixed = await diagnose(link, ids=[1, 2, 3, 4], fix=True)
    assert set(_by(fixed, "return-delay").values()) == {"fixed"}
    assert all(s.get("RETURN_DELAY_TIME") == 0 for s in chain.servos)
    again = await diagnose(link, ids=[1, 2, 3])
    assert set(_by(again, "return-delay").values()) == {"ok"}


async def test_status_return_level_zero_is_reported_and_raised_to_one(
    link: str, chain: ServoChain
) -> None:
    chain.servo(2).set("STATUS_RETURN_LEVEL", 0)
    found = await diagnose(link, ids=[2])
    assert _by(found, "status-return-level") == {"servo 2": "needs-fix"}
    assert _by(found, "return-delay") == {"servo 2": "failed"}
    fixed = await diagnose(link, ids=[2], fix=True)
    assert _by(fixed, "status-return-level") == {"servo 2": "fixed"}
    assert _by(fixed, "return-delay") == {"servo 2": "fixed"}
    assert chain.servo(2).get("STATUS_RETURN_LEVEL") == 1


async def test_explicit_level_with_fix(link: str, chain: ServoChain) -> None:
    await diagnose(link, ids=[1], fix=True, status_return_level=1)
    assert chain.servo(1).get("STATUS_RETURN_LEVEL") == 1
    assert chain.servo(1).get("RETURN_DELAY_TIME") == 0


def test_latency_timer_in_sysfs_is_set_to_one_ms(tmp_path: Path) -> None:
    timer = tmp_path / "latency_timer"
    timer.write_text("16\n")
    assert check_latency_timer("/dev/ttyUSB0", False, timer).status == "needs-fix"
    check = check_latency_timer("/dev/ttyUSB0", True, timer)
    assert (check.status, check.found) == ("fixed", "16 ms")
    assert timer.read_text().strip() == "1"
    assert check_latency_timer("/dev/ttyUSB0", False, timer).status == "ok"


def test_cli_json_and_exit_codes(link: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["doctor", "--port", link, "--ids", "1-3", "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["fix"] is False
    assert {c["check"] for c in report["checks"]} == {
        "usb-latency-timer", "return-delay", "status-return-level"}
    assert main(["doctor", "--port", link, "--ids", "1-3", "--fix"]) == 0
    out = capsys.readouterr().out
    assert "3 fixed" in out and "n/a" in out
    assert main(["doctor", "--port", link, "--ids", "1-3"]) == 0


def test_cli_user_errors_exit_2(link: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["doctor", "--port", link, "--status-return-level", "1"]) == 2
    assert "--status-return-level" in capsys.readouterr().err
    assert main(["doctor", "--port", "/dev/hexa-no-such-port"]) == 2
    assert "/dev/hexa-no-such-port" in capsys.readouterr().err
