"""One servo shaft under its model's law, commanded by goal positions directly.

:class:`FreeShaft` is the servo law of :mod:`hexa.servo.ax12` with no control-table memory and
no bus behind it: the goal is set by a call, the shaft integrated against a nominal load
inertia with the back-EMF damping (implicit), the gearbox's viscous and Coulomb friction, no
gravity and no external load — what a servo does swinging free. It is what a contact detector
predicts a read joint with (``hexa_plugins.detectors``, on hardware as on the twin); the
standalone emulator's :class:`~hexa.emulator.dynamics.DynamicShaft` integrates the same law
with the same arithmetic for servos with registers (a test holds the two to the bit).
:class:`XFreeShaft` is the same for an X-series model (:mod:`hexa.servo.xseries`), and
:func:`free_shaft` picks the one of a model's law.

:class:`FreeShaft` steps through :mod:`hexa.servo._free_shaft` (C, built with the package where
a compiler is present): the same operations in the same order, so the same positions to the
bit. ``HEXA_PURE_PYTHON=1`` (or ``compiled=False``) steps in Python, as happens anyway without
the extension.
"""

from __future__ import annotations

import copy
import importlib
import math
import os
from collections.abc import Callable
from typing import Any

import numpy as np

from hexa.config.sim import ServoModelConfig
from hexa.protocol.control_table import AX12A
from hexa.servo.ax12 import TICKS_PER_RAD, AX12Bank
from hexa.servo.model import ServoModel
from hexa.servo.table import Register
from hexa.servo.xseries import XSeriesBank

_GOAL, _TORQUE_ENABLE = AX12A["GOAL_POSITION"].address, AX12A["TORQUE_ENABLE"].address
MAX_TICK = 1023.0
PURE_PYTHON_ENV = "HEXA_PURE_PYTHON"
"""Set (not ``0``) to step in Python, the compiled steps built or not."""


def _integrator_type() -> Any:
    try:
        module: Any = importlib.import_module("hexa.servo._free_shaft")
    except ImportError:
        return None
    return module.Integrator


_INTEGRATOR = _integrator_type()


def compiled_available() -> bool:
    """:class:`FreeShaft` steps compiled: the extension is built and not switched off."""
    return _INTEGRATOR is not None and os.environ.get(PURE_PYTHON_ENV, "") in ("", "0")


class _Shaft:
    """What both shafts share: a shaft at ``position`` [ticks] on a nominal load inertia,
    integrated in whole steps of ``dt`` from loop time ``start`` (back-EMF damping implicit,
    gearbox friction, no gravity). Subclasses give the law: ``_duty`` (the duty at a
    position, advancing the controller one step), ``_settled``, the drive torque and the
    driven damping."""

    _duty: Callable[[float], float]
    _settled: Callable[[], bool]

    def __init__(self, position: int, params: ServoModelConfig | None, dt: float,
                 start: float, high: float) -> None:
        self.params = p = params or ServoModelConfig()
        self.dt = dt
        self.time = start
        """Loop time the shaft has been integrated to [s]."""
        self.position = float(position)
        """Shaft position [ticks, unrounded]."""
        self.velocity = 0.0
        """Shaft speed [rad/s], + toward larger ticks."""
        self.inertia = p.armature + p.nominal_load_inertia
        self._high = high
        self._scale = dt * TICKS_PER_RAD
        self._drive = 0.0
        self._damping = p.viscous_friction

    def position_at(self, at: float) -> float:
        """Where the shaft is at loop time ``at`` [ticks] (integrated up to it)."""
        self.advance(at)
        return self.position

    def advance(self, now: float) -> None:
        """Integrate in whole steps of ``dt`` up to ``now`` (no step for a past instant)."""
        steps = math.floor((now - self.time) / self.dt + 1e-9)
        if steps > 0:
            self._integrate(steps)

    def _integrate(self, steps: int) -> None:
        dt, inertia = self.dt, self.inertia
        coulomb = self.params.coulomb_friction
        drive, damping, scale, high = self._drive, self._damping, self._scale, self._high
        control = self._duty
        w, pos = self.velocity, self.position
        for k in range(steps):
            duty = control(pos)
            if duty == 0.0 and w == 0.0 and self._settled():
                self.velocity, self.position = w, pos
                self.time += (steps - k) * dt  # at rest and undriven: it stays put
                return
            tau = drive * duty
            momentum = inertia * w
            denominator = inertia + dt * damping
            free = (momentum + dt * tau) / denominator
            moved = (momentum + dt * (tau - coulomb * _sign(free))) / denominator
            if _sign(moved) != _sign(free):
                moved = 0.0
            w = moved
            pos += w * scale
            pos = min(max(pos, 0.0), high)
            self.time += dt
        self.velocity, self.position = w, pos


class FreeShaft(_Shaft):
    """An AX-12A at ``position`` [ticks], torque on and at rest at loop time ``start``,
    stepped every ``dt`` with the datasheet's default compliance settings."""

    def __init__(
        self,
        position: int,
        params: ServoModelConfig | None = None,
        *,
        dt: float = 0.0005,
        start: float = 0.0,
        compiled: bool = True,
    ) -> None:
        super().__init__(position, params, dt, start, MAX_TICK)
        p = self.params
        self.bank = bank = AX12Bank(1, dt, p)
        self._image = AX12A.defaults()
        self._image[_GOAL : _GOAL + 2] = int(position).to_bytes(2, "little")
        self._image[_TORQUE_ENABLE] = 1
        bank.load(0, self._image)
        bank.hold(0, self.position)
        self._drive = bank.drive_torque
        self._damping = (float(bank.damping) if bank.enabled[0] else 0.0) + p.viscous_friction
        self._duty = bank.control_one
        self._settled = bank.settled
        self._steps: Any = self._compiled_steps() if compiled and compiled_available() else None
        """The compiled steps' ``run`` (:mod:`hexa.servo._free_shaft`), ``None``: Python."""

    def _compiled_steps(self) -> Any:
        """``run`` of an integrator over this shaft's own bank (it holds the bank's arrays)."""
        bank = self.bank
        return _INTEGRATOR((
            bank.goal, bank.setpoint, bank._step_lo, bank._step_hi, bank._idle,
            bank.margin_cw, bank.margin_ccw, bank._gain_cw, bank._gain_ccw, bank.punch,
            bank.limit, bank.wheel, bank.wheel_duty, bank._driven, bank.duty, bank.enabled,
        )).run

    def __deepcopy__(self, memo: dict[int, Any]) -> FreeShaft:
        """A copy with a bank of its own, and compiled steps over that bank (the integrator
        holds the arrays it steps, so a copy sharing it would step the original's)."""
        clone = type(self).__new__(type(self))
        memo[id(self)] = clone
        for name, value in self.__dict__.items():
            if name != "_steps":
                setattr(clone, name, copy.deepcopy(value, memo))
        clone._steps = clone._compiled_steps() if self._steps is not None else None
        return clone

    def moved(self, position: int, start: float) -> FreeShaft:
        """A new shaft as ``FreeShaft(position, self.params, dt=self.dt, start=start)``
        would be, from this one before it was ever stepped or commanded: its bank copied,
        the goal written as :meth:`command` writes it (only the goal differs from this
        shaft's load: the same settings, the same state), held there — at a fraction of
        building the bank and loading every setting."""
        clone = copy.copy(self)
        clone.bank = bank = self.bank.copy()
        clone._image = image = self._image.copy()
        clone.time, clone.position, clone.velocity = start, float(position), 0.0
        image[_GOAL : _GOAL + 2] = int(position).to_bytes(2, "little")
        bank.on_write(0, image, _GOAL, 2)
        bank.hold(0, clone.position)
        clone._duty = bank.control_one
        clone._settled = bank.settled
        clone._steps = clone._compiled_steps() if self._steps is not None else None
        return clone

    @property
    def compiled(self) -> bool:
        """The shaft steps through the compiled loop."""
        return self._steps is not None

    def _integrate(self, steps: int) -> None:
        run = self._steps
        if run is None:
            _Shaft._integrate(self, steps)
            return
        bank = self.bank
        self.velocity, self.position, self.time = run(
            steps, self.velocity, self.position, self.time, self.dt, self.inertia,
            self.params.coulomb_friction, self._drive, self._damping, self._scale, self._high,
            bank._profiled, bank._symmetric, bank._any_wheel,
        )

    def command(self, goal: int, at: float) -> None:
        """The goal position ``goal`` [ticks] reaches the servo at loop time ``at``."""
        self.advance(at)
        self._image[_GOAL : _GOAL + 2] = int(goal).to_bytes(2, "little")
        self.bank.on_write(0, self._image, _GOAL, 2)


class XFreeShaft(_Shaft):
    """An X-series servo of ``model`` (its default gains and profile) at ``position``
    [ticks], torque on and at rest at loop time ``start``: :class:`FreeShaft`'s contract
    under the profile and PID of :class:`~hexa.servo.xseries.XSeriesBank`.

    Under the XL430-W250's default D gain the servo follows a moving set point some 90 ms
    behind (docs/servos.md): a contact detector that expects the joint at its set point must
    allow for that lag, one that expects it where this shaft is need not."""

    def __init__(
        self,
        position: int,
        model: ServoModel,
        params: ServoModelConfig | None = None,
        *,
        dt: float = 0.0005,
        start: float = 0.0,
    ) -> None:
        super().__init__(position, params, dt, start, float(model.max_tick))
        p = self.params
        self.model = model
        self._scale = dt * model.ticks_per_rad
        self.bank = bank = XSeriesBank(1, dt, model, supply_voltage=p.supply_voltage)
        table = model.table
        self._goal = table.GOAL_POSITION
        self._image = table.defaults()
        self._put(self._goal, int(position))
        self._put(table.TORQUE_ENABLE, 1)
        bank.load(0, self._image)
        bank.hold(0, self.position)
        self._drive = bank.drive_torque
        self._damping = float(bank.damping) + p.viscous_friction
        self._at = np.zeros(1)
        self._duty = self._control
        self._settled = bank.settled

    def _put(self, reg: Register, value: int) -> None:
        raw = reg.encode(value).to_bytes(reg.size, "little")
        self._image[reg.address : reg.address + reg.size] = raw

    def _control(self, position: float) -> float:
        self._at[0] = position
        return float(self.bank.control(self._at)[0])

    def command(self, goal: int, at: float) -> None:
        """The goal position ``goal`` [ticks] reaches the servo at loop time ``at``."""
        self.advance(at)
        self._put(self._goal, int(goal))
        self.bank.on_write(0, self._image, self._goal.address, self._goal.size)


def free_shaft(
    model: ServoModel | None,
    position: int,
    params: ServoModelConfig | None = None,
    *,
    dt: float = 0.0005,
    start: float = 0.0,
) -> FreeShaft | XFreeShaft:
    """The free shaft of ``model``'s law (``None``: the AX-12A)."""
    if model is not None and model.law == "x_pid":
        return XFreeShaft(position, model, params, dt=dt, start=start)
    compiled = compiled_available()
    key = (id(params), dt, compiled)
    kept = _UNSTEPPED.get(key)
    if kept is None or kept[0] is not params:  # (the id of a parameter set no longer kept)
        if len(_UNSTEPPED) >= 16:
            _UNSTEPPED.clear()
        kept = _UNSTEPPED[key] = (params, FreeShaft(int(MAX_TICK) // 2, params, dt=dt))
    return kept[1].moved(position, start)


_UNSTEPPED: dict[tuple[int, float, bool], tuple[ServoModelConfig | None, FreeShaft]] = {}
"""Per parameter set, step and stepping: an AX-12A shaft never stepped, which
:func:`free_shaft` copies (:meth:`FreeShaft.moved`) — a contact detector starts one per read
joint at every swing-down."""


def _sign(x: float) -> float:
    """``np.sign`` of a float: -1, 0 or 1 (0.0 for either zero)."""
    return 1.0 if x > 0.0 else -1.0 if x < 0.0 else 0.0
