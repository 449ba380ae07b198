"""``hexa --help``: every command, in the order a user meets them, with what it does and an
example line; no reStructuredText markup in any command's help."""

from __future__ import annotations

import argparse
import subprocess
import sys

from hexa.cli.help import EXAMPLES, ORDER
from hexa.cli.main import build_parser


def _help(*args: str) -> str:
    proc = subprocess.run([sys.executable, "-m", "hexa.cli.main", *args, "--help"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_top_level_help_lists_every_command_in_order_with_an_example() -> None:
    text = _help()
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    names = list(sub.choices)
    assert names[:3] == ["run", "emulate", "scan"]
    assert [n for n in names if n in ORDER] == [n for n in ORDER if n in names]
    lines = text.splitlines()
    for name in names:
        row = next(i for i, line in enumerate(lines) if line.split()[:1] == [name])
        assert lines[row].split(maxsplit=1)[1].strip()  # what it does
        example = EXAMPLES[name]
        assert example.startswith(f"hexa {name}")
        assert any(line.strip() == example for line in lines[row:row + 4]), name
    assert "``" not in text and ":class:" not in text


def test_every_command_help_is_plain_text_with_its_example() -> None:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, child in sub.choices.items():
        text = child.format_help()
        assert "``" not in text and ":class:" not in text and ":mod:" not in text, name
        assert f"example: {EXAMPLES[name]}" in text, name


def test_every_example_line_is_a_command_the_parser_takes() -> None:
    import shlex

    parser = build_parser()
    for name, example in EXAMPLES.items():
        words = shlex.split(example)[1:]
        args = parser.parse_args(words)  # argparse exits 2 on an example it does not take
        assert args.command == name, example


def test_progress_line_shows_on_a_terminal_only() -> None:
    import io

    from hexa.cli.common import ProgressLine

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    tty, pipe = Tty(), io.StringIO()
    for stream in (tty, pipe):
        with ProgressLine("calibrate", stream) as line:
            line.show("leg lf, swing 1 of 18")
    assert "hexa calibrate:" in tty.getvalue() and "swing 1 of 18" in tty.getvalue()
    assert tty.getvalue().endswith("\r\x1b[K")  # the line is cleared when done
    assert pipe.getvalue() == ""


def test_calibrate_reports_every_swing(tmp_path: object) -> None:
    from hexa.calibration import calibrate
    from hexa.runtime.runner import run

    seen: list[tuple[str, int, int]] = []

    async def main(robot: object) -> None:
        await calibrate(robot, legs=["lf", "rm"], swings=2,  # type: ignore[arg-type]
                        on_swing=lambda leg, done, total: seen.append((leg, done, total)))

    run(main, "config/sim-flat.yaml", overrides={"plugins.contact_detector": "position-error"})
    assert seen == [("lf", 1, 4), ("lf", 2, 4), ("rm", 3, 4), ("rm", 4, 4)]
