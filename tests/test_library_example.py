"""docs/library.md's example programs run against the twin, as written."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "library.md"


def _blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)


def _exec(code: str) -> None:
    exec(compile(code, str(DOC), "exec"), {"__name__": "__main__"})


def test_the_doc_holds_two_programs() -> None:
    assert len(_blocks()) == 2


def test_first_program_walks_the_twin(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(ROOT)
    _exec(_blocks()[0])
    out = capsys.readouterr().out
    shifts = re.findall(r"trunk shifted to x=([+-][\d.]+) m", out)
    assert len(shifts) == 4 and float(shifts[-1]) > 0.06
    walked = re.search(r"walked ([\d.]+) cm", out)
    assert walked is not None and float(walked.group(1)) > 5.0


def test_second_program_turns_in_the_background(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(ROOT)
    _exec(_blocks()[1])
    match = re.search(r"yaw ([\d.]+) deg after (\d+) steps", capsys.readouterr().out)
    assert match is not None
    steps = int(match.group(2))
    assert steps in (3, 4)
    # 5 deg a step as configured, plus the heading hold's corrections of the twin's slip
    assert float(match.group(1)) == pytest.approx(5.0 * steps, abs=1.0)
