"""A SYNC WRITE of Goal Positions taken in C (hexa.emulator._sync_goals) against the same pass
in Python (take_goals_python): the same answer and the same words, lists and goals after it,
for packets the pass takes, refuses (a repeated id, a goal past a limit or 1023, a Moving
Speed the bank has not loaded, wheel mode) or finds nothing of its own in."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

from hexa.emulator import dynamics
from hexa.emulator.dynamics import _GOAL_LAYOUT, take_goals_python

needs_compiled = pytest.mark.skipif(
    dynamics.TAKE_GOALS_COMPILED is None, reason="hexa.emulator._sync_goals not built"
)
HALF = 25  # words per servo (a 50-byte table)
CW, CCW, GOAL, SPEED, _ = _GOAL_LAYOUT


def _state(rng: np.random.Generator, n: int) -> dict[str, Any]:
    words = memoryview(bytearray(2 * HALF * n)).cast("H")
    speeds = [int(v) for v in rng.choice([0, 0, 0, 60], n)]
    for row in range(n):
        base = row * HALF
        words[base + CW] = int(rng.choice([0, 0, 100]))
        words[base + CCW] = int(rng.choice([1023, 1023, 900]))
        words[base + SPEED] = speeds[row]
        words[base + GOAL] = int(rng.integers(0, 1024))
    limits = [(float(words[r * HALF + CW]), float(words[r * HALF + CCW])) for r in range(n)]
    return {
        "words": words, "speed_words": [s if rng.random() > 0.05 else -1 for s in speeds],
        "goal_words": [int(words[r * HALF + GOAL]) for r in range(n)],
        "wheel": rng.random(n) < 0.05, "limits": limits,
        "goal": np.array([float(words[r * HALF + GOAL]) for r in range(n)]),
    }


def _packet(rng: np.random.Generator, ids: list[int]) -> bytes:
    out = bytearray((30, 2))
    for servo_id in ids:
        goal = int(rng.integers(0, 1024)) if rng.random() > 0.02 else 1030
        out += bytes((servo_id,)) + goal.to_bytes(2, "little")
    return bytes(out)


def _take(fn: Any, state: dict[str, Any], params: bytes, rows: list[int]) -> int:
    any_wheel = bool(state["wheel"].any())
    return int(fn(state["words"], params, rows, HALF, state["speed_words"], state["goal_words"],
                  state["wheel"], any_wheel, state["limits"], state["goal"], _GOAL_LAYOUT))


def _copy(state: dict[str, Any]) -> dict[str, Any]:
    twin = copy.deepcopy({k: v for k, v in state.items() if k != "words"})
    twin["words"] = memoryview(bytearray(state["words"].tobytes())).cast("H")
    return twin


@needs_compiled
def test_the_compiled_pass_takes_and_refuses_as_python_does() -> None:
    rng = np.random.default_rng(3)
    n = 18
    rows = [-1] * 256
    for row, servo_id in enumerate(range(1, n + 1)):
        rows[servo_id] = row
    answers: dict[int, int] = {0: 0, 1: 0, 2: 0}
    for _ in range(400):
        python = _state(rng, n)
        compiled = _copy(python)
        for _ in range(3):  # a few packets in a row on the same state
            count = int(rng.integers(0, 19))
            ids = [int(i) for i in rng.choice(np.arange(1, 25), count)]  # repeats, strangers
            params = _packet(rng, ids)
            a = _take(take_goals_python, python, params, rows)
            b = _take(dynamics.TAKE_GOALS_COMPILED, compiled, params, rows)
            assert a == b
            answers[a] += 1
            assert python["words"].tobytes() == compiled["words"].tobytes()
            assert python["goal_words"] == compiled["goal_words"]
            assert python["goal"].tobytes() == compiled["goal"].tobytes()
    assert min(answers.values()) > 20  # each answer was seen often


@needs_compiled
def test_the_compiled_pass_refuses_bad_buffers() -> None:
    state = _state(np.random.default_rng(0), 2)
    rows = [-1] * 256
    rows[1] = 0
    with pytest.raises(ValueError, match="slices"):
        _take(dynamics.TAKE_GOALS_COMPILED, state, bytes((30, 2, 1, 0)), rows)
    state["goal"] = state["goal"].astype(np.float32)
    with pytest.raises(ValueError, match="float64"):
        _take(dynamics.TAKE_GOALS_COMPILED, state, bytes((30, 2, 1, 0, 2)), rows)
