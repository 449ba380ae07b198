"""The compiled steps of the free AX-12A shaft (hexa.servo._free_shaft) against Python's, to
the bit: alone through every branch of the law, and inside a contact detector's walk."""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys

import pytest

from hexa.config.sim import ServoModelConfig
from hexa.protocol.control_table import AX12A
from hexa.servo import free_shaft
from hexa.servo.free_shaft import FreeShaft

needs_compiled = pytest.mark.skipif(
    not free_shaft.compiled_available(),
    reason="hexa.servo._free_shaft not built (no compiler at install)",
)


def _pair(position: int, params: ServoModelConfig | None = None,
          **registers: int) -> tuple[FreeShaft, FreeShaft]:
    """A compiled and a Python shaft at ``position``, both loaded with ``registers``."""
    pair = (FreeShaft(position, params, dt=0.0005, compiled=True),
            FreeShaft(position, params, dt=0.0005, compiled=False))
    assert pair[0].compiled and not pair[1].compiled
    for shaft in pair:
        image = shaft._image
        for name, value in registers.items():
            reg = AX12A[name]
            image[reg.address : reg.address + reg.size] = value.to_bytes(reg.size, "little")
        shaft.bank.load(0, image)
        shaft.bank.hold(0, shaft.position)
    return pair


def _state(shaft: FreeShaft) -> tuple[float, ...]:
    bank = shaft.bank
    return (shaft.position, shaft.velocity, shaft.time, float(bank.setpoint[0]),
            float(bank.duty[0]))


def _follow(pair: tuple[FreeShaft, FreeShaft], goals: list[int], period: float) -> int:
    """Command both shafts through ``goals``, one a ``period``, comparing every state; the
    number of distinct positions seen (the shafts moved)."""
    seen = set()
    for k, goal in enumerate(goals):
        at = (k + 1) * period + 0.00031
        for shaft in pair:
            shaft.command(goal, at)
        assert _state(pair[0]) == _state(pair[1])
        for shaft in pair:
            shaft.position_at(at + 0.0017)
        assert _state(pair[0]) == _state(pair[1])
        seen.add(pair[0].position)
    return len(seen)


@needs_compiled
def test_a_swing_down_and_back_matches_to_the_bit() -> None:
    params = ServoModelConfig().model_copy(update={"nominal_load_inertia": 1.5e-3})
    goals = [max(300, 700 - 3 * k) for k in range(150)] + [700] * 60 + [690] * 200
    assert _follow(_pair(700, params), goals, 0.004) > 100


@needs_compiled
def test_a_copy_steps_its_own_bank_as_python_does() -> None:
    # what the predictive detector's model of the latest landings is: a deep copy of the
    # shafts, commanded on its own (a copy stepping the original's arrays would move both)
    compiled, python = _pair(700)
    for shaft in (compiled, python):
        shaft.command(600, 0.004)
        shaft.position_at(0.010)
    copies = [copy.deepcopy(shaft) for shaft in (compiled, python)]
    assert copies[0].compiled and not copies[1].compiled
    for original, clone in ((compiled, copies[0]), (python, copies[1])):
        clone.command(400, 0.012)
        original.command(650, 0.012)
        clone.position_at(0.06)
        original.position_at(0.06)
    assert _state(copies[0]) == _state(copies[1])
    assert _state(compiled) == _state(python)
    assert copies[0].position < compiled.position < 700  # each went its own way


@needs_compiled
def test_every_branch_of_the_law_matches() -> None:
    jumps = [200, 800, 800, 512, 100, 1023, 0, 600] * 8
    cases = [
        {},  # the datasheet's compliance
        {"CW_COMPLIANCE_MARGIN": 4, "CCW_COMPLIANCE_MARGIN": 0,  # asymmetric
         "CW_COMPLIANCE_SLOPE": 64, "CCW_COMPLIANCE_SLOPE": 16, "PUNCH": 80},
        {"MOVING_SPEED": 60},  # a speed cap: the set point is profiled
        {"MOVING_SPEED": 300, "TORQUE_LIMIT": 300},
    ]
    for registers in cases:
        assert _follow(_pair(512, None, **registers), jumps, 0.048) > 1, registers
    pair = _pair(512)  # torque off while swinging: undriven, it coasts to rest and stays
    _follow(pair, [900], 0.01)
    for shaft in pair:
        shaft._image[AX12A["TORQUE_ENABLE"].address] = 0
        shaft.bank.load(0, shaft._image)
    assert _follow(pair, [100] * 40, 0.004) > 1
    assert pair[0].velocity == 0.0


@needs_compiled
def test_the_environment_switch_selects_python(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(free_shaft.PURE_PYTHON_ENV, "1")
    assert not free_shaft.compiled_available()
    assert not FreeShaft(512).compiled


def test_arrays_of_the_wrong_kind_are_refused() -> None:
    kind = free_shaft._INTEGRATOR
    if kind is None:
        pytest.skip("hexa.servo._free_shaft not built")
    shaft = FreeShaft(512)
    bank = shaft.bank
    with pytest.raises(ValueError, match="goal must hold 1 item"):
        kind((bank.goal.astype("float32"), *([bank.setpoint] * 15)))
    with pytest.raises(ValueError, match="16 arrays expected"):
        kind((bank.goal,))


WALK = """
import json, sys
from hexa.experiments.table1 import ROUGH
from hexa.experiments.walk import walk_run
config = {"hexa": {**ROUGH, "gait.t_con_ms": float(sys.argv[1]), "gait.t_des_s": 0.5,
                   "calibration.epsilon_ticks": {"lf": 3.0, "lm": 3.0, "lr": 3.0,
                                                 "rf": 3.0, "rm": 3.0, "rr": 3.0}},
          "limits": {"gait_cycles": 2}}
print(json.dumps(walk_run(config, 0), sort_keys=True))
"""


@needs_compiled
@pytest.mark.parametrize("t_con_ms", [4, 48])
def test_a_walk_with_the_predictive_detector_is_the_same_either_way(t_con_ms: int) -> None:
    # the whole twin walk (Table 1's setup on the mock-up): every figure, contact truth
    # included, the same with the detector's shafts stepping compiled or in Python
    results = []
    for pure in ("0", "1"):
        env = {**os.environ, free_shaft.PURE_PYTHON_ENV: pure}
        done = subprocess.run([sys.executable, "-c", WALK, str(t_con_ms)], env=env,
                              capture_output=True, text=True, check=True, timeout=600)
        results.append(json.loads(done.stdout.splitlines()[-1]))
    assert results[0]["foot_strikes"] > 0
    assert results[0] == results[1]
