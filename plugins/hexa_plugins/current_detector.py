"""The ``present-current`` contact detector (role ``contact_detector``), for servo models that
report their motor current (XM430-W350, XL330-M288, the MX-64/106 on 2.0 firmware).

A foot that strikes holds its leg back: the femur's position loop, its set point still
stepping down, drives harder, and the motor current in the swing-down's direction rises with
the ground's reaction — whatever the servo's following lag, which moves the position-error
detector's reading but not the current. During a free swing the current carries only the
leg's acceleration, gravity and friction. So the detector fires when

    I · s > ε,   s = +1 when the swing-down moves the joint toward larger ticks, else −1,

on any read joint (``reads``, default the femur), after the first ``ignore_s`` of the
swing-down (accelerating the leg from rest draws as much current as a light touch). Present
Current comes in the same transaction as the position: the detector names it in
:attr:`registers`, and the control loop reads the block from Present Current to Present
Position with each READ or group read.

ε is in mA. ``hexa calibrate`` measures it as for the position detectors — the median of
I · s over free swings plus a margin — and writes it where those write theirs (the
thresholds file's ``epsilon_ticks``; the file's ``setup.detector`` says whose unit it is).
A :class:`~hexa.events.FootStrike` of this detector carries the read position and set point
in ticks and, as ``error`` and ``threshold``, the current and ε in mA.

Parameters (``gait.params.detector``): ``epsilon_ma`` (ε when no threshold is given, default
200), ``ignore_s`` (default 0.04 s, at least the first step).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

from hexa.errors import ConfigError
from hexa.gaits import SwingDown, SwingDownStep
from hexa.hookspecs import Factory, hookimpl
from hexa.servo.model import ServoModel
from hexa_plugins.detectors import PositionErrorDetector, _positive

CURRENT = "PRESENT_CURRENT"
DEFAULT_EPSILON_MA = 200.0
DEFAULT_IGNORE_S = 0.04


class PresentCurrentDetector(PositionErrorDetector):
    """Strike when the read joint's motor current in the swing-down's direction exceeds ε
    [mA] (module docstring)."""

    name: ClassVar[str] = "present-current"
    unit: ClassVar[str] = "mA"
    """ε's unit (``hexa calibrate`` says it)."""
    registers: ClassVar[tuple[str, ...]] = (CURRENT,)
    """Present registers the control loop reads with each position for this detector."""
    accepted: ClassVar[frozenset[str]] = frozenset({"epsilon_ma", "ignore_s"})

    def __init__(self, **kwargs: Any) -> None:
        """The keywords of :class:`PositionErrorDetector` (``robot``, ``thresholds``,
        ``params``); ConfigError when a joint's model reports no current."""
        super().__init__(**kwargs)
        robot = self.robot
        self.default_epsilon = _positive(self._params, "epsilon_ma", DEFAULT_EPSILON_MA)
        self.ignore_s = _positive(self._params, "ignore_s", DEFAULT_IGNORE_S, zero=True)
        self._amps: dict[int, float] = {}
        """Present Current's unit of each read servo [A]."""
        if robot is not None:
            for sid, model in robot.servo_models().items():
                self._amps[sid] = _current_unit(sid, model)
        self._down: dict[str, dict[int, float]] = {}

    def ignored(self, step: SwingDownStep) -> bool:
        """The steps within ``ignore_s`` of the swing-down's start (default 0.04 s) are never
        judged: the current accelerating the leg from rest is as large as a light touch's."""
        return step.k <= 1 or step.k * step.swing.t_con <= self.ignore_s + 1e-9

    def begin(self, swing: SwingDown) -> None:
        """Note the direction each read joint moves in this swing-down."""
        self._down[swing.leg] = {
            swing.servo_ids[i]: 1.0 if swing.fin[i] >= swing.init[i] else -1.0
            for i in self.indices(swing.joints)
        }

    def errors(self, step: SwingDownStep) -> list[tuple[int, float, float, float]]:
        """(servo id, read position, set point, current in the swing-down's direction [mA])
        of every read joint whose current was read at ``step``."""
        currents = step.present.get(CURRENT, {})
        down = self._down.get(step.leg, {})
        out = []
        ids = step.swing.servo_ids
        for index in self.indices(step.swing.joints):
            sid = ids[index]
            read, raw = step.positions.get(sid), currents.get(sid)
            if read is None or raw is None:
                continue
            milliamps = raw * self._amps.get(sid, 1e-3) * 1e3 * down.get(sid, 1.0)
            out.append((sid, float(read), float(step.set_points[index]), milliamps))
        return out


def _current_unit(sid: int, model: ServoModel) -> float:
    """Present Current's resolution of ``model`` [A]; ConfigError when it has none."""
    if CURRENT not in model.table:
        raise ConfigError(
            f"servo {sid} is an {model.title}, which reports no {CURRENT}: this detector "
            "needs a model that reports current (XM430-W350, XL330-M288)",
            field="plugins.contact_detector",
        )
    return model.table[CURRENT].scale or 1e-3


def present_current(**kwargs: Any) -> PresentCurrentDetector:
    """Strike when the read joint's motor current exceeds ε mA (XM430, XL330)."""
    return PresentCurrentDetector(**kwargs)


@hookimpl
def hexa_add_contact_detectors() -> Mapping[str, Factory]:
    return {"present-current": present_current}


__all__ = ["PresentCurrentDetector", "present_current"]
