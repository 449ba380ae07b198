"""The AX-12A's dynamics, vectorised over all servos of a robot: one model for emulator and twin.

Everything works in *tick space*: positions in ticks, speeds in ticks/s, and the signed drive
positive toward larger ticks (counter-clockwise, CCW). Per physics step the position controller
turns each servo's error into a PWM duty (:meth:`AX12Bank.control`):

* ``e = set point − position``; a position below the set point (on its CW side) is judged by
  the CW compliance margin and slope, one above it by the CCW pair;
* no drive while ``|e| ≤ margin``; from there over ``slope`` ticks the duty rises linearly from
  Punch to Torque Limit; beyond, it stays at Torque Limit (all as fractions of 1023);
* the set point moves toward the goal at Moving Speed (0: jumps, no cap); torque off → no drive.

The motor turns the duty into output torque along its speed–torque line,

    τ = stall · (V / 12) · duty − (stall / ω₀) · ω − friction,

with stall 1.5 N·m and ω₀ = 59 rpm at 12 V. The ω term (back-EMF) is a viscous damping: the twin
gives it to MuJoCo as joint damping, integrated implicitly, so only ``stall·V/12·duty`` is
computed here (:attr:`AX12Bank.drive_torque`). Under a steady load τ_L at standstill the duty
settles where it balances the load, hence a position error ``margin + slope · (τ_L/τ_max −
punch) / (limit − punch)``: proportional to the load, the effect contact detection reads.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from hexa.config.sim import ServoModelConfig
from hexa.servo.models.ax import AX_12A

AX12A = AX_12A.table

F64 = NDArray[np.float64]
I64 = NDArray[np.int64]
Buffer = bytes | bytearray | memoryview
"""A servo's control-table image (``EmulatedServo.memory``)."""
FULL_SCALE = 1023.0
"""PWM duty, Punch, Torque Limit and Present Load are fractions of this."""
TICKS_PER_RAD = 1023.0 / math.radians(300.0)
SPEED_UNIT_TICKS = 0.111 * 6.0 * 1023.0 / 300.0
"""One unit of Moving Speed / Present Speed (0.111 rpm) in ticks/s."""
DIRECTION_BIT = 0x400
MOVING_THRESHOLD = 10.0
"""Shaft speed above which the Moving register reads 1 [ticks/s]."""

HEAT_EVERY = 10
"""Steps between thermal updates (the winding's time constant is tens of seconds)."""

# Control-table addresses the controller depends on (AX-12A).
_CW_LIMIT, _CCW_LIMIT, _TEMP_LIMIT = (
    AX12A[n].address for n in ("CW_ANGLE_LIMIT", "CCW_ANGLE_LIMIT", "TEMPERATURE_LIMIT")
)
_TORQUE_ENABLE, _CW_MARGIN, _CCW_MARGIN, _CW_SLOPE, _CCW_SLOPE = (
    AX12A[n].address
    for n in ("TORQUE_ENABLE", "CW_COMPLIANCE_MARGIN", "CCW_COMPLIANCE_MARGIN",
              "CW_COMPLIANCE_SLOPE", "CCW_COMPLIANCE_SLOPE")
)
_GOAL, _SPEED, _TORQUE_LIMIT, _PUNCH = (
    AX12A[n].address for n in ("GOAL_POSITION", "MOVING_SPEED", "TORQUE_LIMIT", "PUNCH")
)
CONTROL_RANGES = (
    AX12A.span("CW_ANGLE_LIMIT", "TEMPERATURE_LIMIT"),
    AX12A.span("TORQUE_ENABLE", "TORQUE_LIMIT"),
    AX12A.span("PUNCH", "PUNCH"),
)
"""Register ranges whose writes change the controller (see :meth:`AX12Bank.on_write`):
angle and temperature limits, Torque Enable .. Torque Limit, Punch."""


def quantize_slope(value: int | NDArray[np.int64]) -> NDArray[np.float64]:
    """Effective compliance slope in ticks: 0–3→2, 4–7→4, …, 64–127→64, 128–254→128."""
    v = np.clip(np.asarray(value, dtype=np.int64), 2, 255)
    return np.asarray(2.0 ** np.floor(np.log2(v)), dtype=np.float64).clip(2, 128)


def _signed_word(value: float) -> int:
    """One sign-magnitude word of :meth:`AX12Bank.status_words`: ``round(|value|)`` capped
    at 1023, plus the direction bit if negative (what :meth:`AX12Bank.status_block` gives)."""
    if value < 0.0:
        word = round(-value)
        return (1023 if word > 1023 else word) + DIRECTION_BIT
    word = round(value)
    return 1023 if word > 1023 else word


def _u16(memory: Buffer, address: int) -> int:
    view = memoryview(memory)
    return int(view[address]) | int(view[address + 1]) << 8


class AX12Bank:
    """Controller settings and state of ``n`` AX-12As as numpy arrays, stepped all at once.

    Settings are loaded from each servo's control-table image with :meth:`load` (all of it) or
    :meth:`on_write` (only what a write touched; the common goal/speed writes are a fast path).
    """

    def __init__(self, n: int, dt: float, params: ServoModelConfig | None = None) -> None:
        self.n = n
        self.dt = dt
        """Control period: :meth:`control` is called once per ``dt`` of simulated time."""
        self.params = p = params or ServoModelConfig()
        self.drive_torque = p.drive_torque
        """Output torque at full duty and standstill [N·m]."""
        self.damping = p.back_emf_damping
        """Back-EMF damping while driven [N·m·s/rad] (stall / ω₀)."""
        self.no_load = p.no_load_speed * p.supply_voltage / 12.0 * TICKS_PER_RAD
        """No-load speed at the supply voltage [ticks/s]."""
        z = np.zeros(n)
        self.goal, self.setpoint = z.copy(), z.copy()
        self.speed_cap = np.full(n, np.inf)
        """Set-point rate [ticks/s] from Moving Speed; inf when Moving Speed is 0."""
        self._step_hi = np.full(n, np.inf)
        self._step_lo = np.full(n, -np.inf)
        self.margin_cw, self.margin_ccw = np.ones(n), np.ones(n)
        self.slope_cw, self.slope_ccw = np.full(n, 32.0), np.full(n, 32.0)
        self.punch, self.limit = np.full(n, 32 / FULL_SCALE), np.ones(n)
        self.cw_limit, self.ccw_limit = z.copy(), np.full(n, FULL_SCALE)
        self.temp_limit = np.full(n, 70.0)
        self.enabled = np.zeros(n, dtype=bool)
        """Torque Enable on and Torque Limit > 0: the motor is driven (and back-EMF damps)."""
        self.wheel = np.zeros(n, dtype=bool)
        self.wheel_duty = z.copy()
        self.duty = z.copy()
        """Signed PWM duty of the last :meth:`control` call, −1..1, + toward larger ticks."""
        self.temperature = np.full(n, p.ambient_temperature + 7.0)
        self.thermal_epoch = 0
        self._block_epoch = -1
        """Bumped whenever :attr:`temperature` or :attr:`temp_limit` may have changed (writers
        of ``temperature`` from outside the bank bump it too)."""
        self._idle = np.ones(n, dtype=bool)
        self._driven = np.zeros(n)
        """``enabled`` as 0.0 / 1.0, to multiply the duty with."""
        self._gain_cw, self._gain_ccw = z.copy(), z.copy()
        """(Torque Limit − Punch) / slope: duty per tick of error past the margin."""
        self._any_wheel = False
        self._profiled = False
        """Some Moving Speed caps the set point's travel: track it step by step."""
        self._symmetric = True
        """CW and CCW margins and slopes are equal for every servo (the usual case)."""
        self._e, self._a = z.copy(), z.copy()
        self._m, self._g = z.copy(), z.copy()
        self._cw = np.zeros(n, dtype=bool)
        self._live = np.zeros(n, dtype=bool)
        self._block = np.zeros((n, 8), dtype=np.uint8)
        self._block[:, 6] = min(255, round(p.supply_voltage * 10))
        self._words = np.zeros((n, 3), dtype="<u2")
        self._values, self._bits = np.zeros((3, n)), np.zeros((3, n))
        self._negative = np.zeros((3, n), dtype=bool)
        self._temperature, self._magnitude = z.copy(), z.copy()
        self._current, self._rise = z.copy(), z.copy()
        """:meth:`heat`'s scratch arrays."""
        self._travelling = np.zeros(n, dtype=bool)
        self._turning = np.zeros(n, dtype=bool)
        self._limits = [(0.0, FULL_SCALE)] * n
        """(CW, CCW) angle limits per servo as Python floats, for the per-write path."""
        self._goal_word = [-1] * n
        self._speed_word = [-1] * n
        """Goal Position and Moving Speed last loaded per servo (-1: none since the last
        :meth:`load`): a repeated write is a no-op."""
        self._capped: set[int] = set()
        """Servos whose Moving Speed caps the set point's travel."""

    def copy(self) -> AX12Bank:
        """A bank of its own in the same state: every array, list and set copied (the
        parameters shared: nothing changes them)."""
        clone = object.__new__(type(self))
        state = clone.__dict__
        for name, value in self.__dict__.items():
            kind = type(value)
            state[name] = value.copy() if kind is np.ndarray or kind is list or kind is set \
                else value
        return clone

    # -- settings ---------------------------------------------------------------------------

    def load(self, i: int, memory: Buffer) -> None:
        """Take every controller setting of servo ``i`` from its control-table image."""
        view = memoryview(memory)
        self.cw_limit[i] = _u16(view, _CW_LIMIT)
        self.ccw_limit[i] = _u16(view, _CCW_LIMIT)
        self.temp_limit[i] = view[_TEMP_LIMIT]
        self.thermal_epoch += 1
        self.margin_cw[i] = view[_CW_MARGIN]
        self.margin_ccw[i] = view[_CCW_MARGIN]
        self.slope_cw[i] = quantize_slope(view[_CW_SLOPE])
        self.slope_ccw[i] = quantize_slope(view[_CCW_SLOPE])
        self.limit[i] = _u16(view, _TORQUE_LIMIT) / FULL_SCALE
        self.punch[i] = min(_u16(view, _PUNCH) / FULL_SCALE, self.limit[i])
        self.enabled[i] = bool(view[_TORQUE_ENABLE]) and self.limit[i] > 0
        self.wheel[i] = self.cw_limit[i] == 0 and self.ccw_limit[i] == 0
        self._limits[i] = (float(self.cw_limit[i]), float(self.ccw_limit[i]))
        self._goal_word[i] = self._speed_word[i] = -1
        span = self.limit[i] - self.punch[i]
        self._gain_cw[i] = span / self.slope_cw[i]
        self._gain_ccw[i] = span / self.slope_ccw[i]
        self._any_wheel = bool(self.wheel.any())
        self._symmetric = bool(
            np.array_equal(self.margin_cw, self.margin_ccw)
            and np.array_equal(self._gain_cw, self._gain_ccw)
        )
        np.copyto(self._driven, self.enabled)  # in place: the twin's stepper holds them
        np.logical_not(self.enabled, out=self._idle)
        self._load_motion(i, view)

    def _load_motion(self, i: int, view: memoryview) -> None:
        goal = view[_GOAL] | view[_GOAL + 1] << 8
        speed = view[_SPEED] | view[_SPEED + 1] << 8
        if self._speed_word[i] == speed and not self.wheel[i]:
            # Moving Speed as loaded (and no wheel: load() resets the words when that
            # changes): only the goal can change, clamped as below; cap and steps stay.
            if self._goal_word[i] != goal:
                self._goal_word[i] = goal
                low, high = self._limits[i]
                value = low if low > goal else goal  # min(max(goal, low), high)
                self.goal[i] = high if high < value else value
            if not self._profiled:
                self.setpoint[...] = self.goal  # np.copyto, without its Python-level dispatch
            return
        if self._goal_word[i] == goal and self._speed_word[i] == speed:
            if not self._profiled:
                np.copyto(self.setpoint, self.goal)
            return
        self._goal_word[i], self._speed_word[i] = goal, speed
        if self.wheel[i]:
            magnitude = (speed & (DIRECTION_BIT - 1)) / FULL_SCALE
            self.wheel_duty[i] = -magnitude if speed & DIRECTION_BIT else magnitude
            cap = math.inf
        else:
            self.goal[i] = min(max(goal, self._limits[i][0]), self._limits[i][1])
            cap = speed * SPEED_UNIT_TICKS if speed else math.inf
        self.speed_cap[i] = cap
        self._step_hi[i] = cap * self.dt
        self._step_lo[i] = -cap * self.dt
        if cap < math.inf:
            self._capped.add(i)
        else:
            self._capped.discard(i)
        self._profiled = bool(self._capped)
        if not self._profiled:
            np.copyto(self.setpoint, self.goal)

    def load_goals(self, rows: Sequence[int], goals: Sequence[int], speeds: Sequence[int]) -> bool:
        """What :meth:`on_write` of Goal Position does, for several servos at once: ``goals``
        and ``speeds`` are the Goal Position and Moving Speed words now in rows ``rows``.

        Applies only when no servo is in wheel mode or has a new Moving Speed (then no
        speed cap, and so no set-point profiling, changes on the way); returns False with
        nothing changed otherwise, for the caller to load servo by servo."""
        goal_words, speed_words = self._goal_word, self._speed_word
        if [speed_words[i] for i in rows] != list(speeds):
            return False  # (a speed word of -1: never loaded)
        if self._any_wheel and any(self.wheel[i] for i in rows):
            return False
        limits, goal = self._limits, self.goal
        for i, g in zip(rows, goals, strict=False):  # (one length: strict costs here)
            if goal_words[i] != g:
                goal_words[i] = g
                low, high = limits[i]
                value = low if low > g else g  # min(max(g, low), high), at a quarter of the cost
                goal[i] = high if high < value else value  # (one by one beats a fancy index)
        if not self._profiled:
            self.setpoint[...] = goal  # np.copyto, without its Python-level dispatch
        return True

    def on_write(self, i: int, memory: Buffer, address: int, length: int) -> bool:
        """Update servo ``i`` after registers ``address..+length`` changed; return True when
        its torque state (:attr:`enabled`) changed."""
        if address == _GOAL and length in (2, 4) and not self.wheel[i]:
            self._load_motion(i, memoryview(memory))
            return False
        end = address + length
        if not any(address < r.stop and r.start < end for r in CONTROL_RANGES):
            return False
        was = bool(self.enabled[i])
        self.load(i, memory)
        return was != bool(self.enabled[i])

    def hold(self, i: int, position: float) -> None:
        """Start servo ``i``'s set point from ``position`` (torque just enabled): it then
        travels to the goal at Moving Speed (at once when Moving Speed is 0)."""
        self.setpoint[i] = position if self._profiled else self.goal[i]

    # -- control ----------------------------------------------------------------------------

    def control(self, position: F64) -> F64:
        """Signed duty of every servo for shaft ``position`` [ticks]; advances the set points
        by one :attr:`dt`. Allocates nothing: it runs every physics step."""
        e, a, duty = self._e, self._a, self.duty
        if self._profiled:
            sp = self.setpoint
            np.copyto(sp, position, where=self._idle)
            np.subtract(self.goal, sp, out=e)
            np.maximum(e, self._step_lo, out=e)
            np.minimum(e, self._step_hi, out=e)
            sp += e
            np.subtract(sp, position, out=e)
        else:
            np.subtract(self.goal, position, out=e)
        np.abs(e, out=a)
        if self._symmetric:
            a -= self.margin_ccw
            np.multiply(a, self._gain_ccw, out=duty)
        else:
            np.greater(e, 0.0, out=self._cw)
            m, g = self._m, self._g
            np.copyto(m, self.margin_ccw)
            np.copyto(m, self.margin_cw, where=self._cw)
            np.copyto(g, self._gain_ccw)
            np.copyto(g, self._gain_cw, where=self._cw)
            a -= m
            np.multiply(a, g, out=duty)
        duty += self.punch
        np.minimum(duty, self.limit, out=duty)
        np.greater(a, 0.0, out=self._live)
        duty *= self._live
        np.copysign(duty, e, out=duty)
        if self._any_wheel:
            np.copyto(duty, self.wheel_duty, where=self.wheel)
        duty *= self._driven
        return duty

    def control_one(self, position: float) -> float:
        """:meth:`control` of a bank of one servo, in plain floats: the same operations in the
        same order, so the same result to the bit (a 1-element numpy call costs more than
        the arithmetic). Updates :attr:`duty` and the set point as :meth:`control` does."""
        if self._profiled:
            sp = position if self._idle[0] else float(self.setpoint[0])
            e = float(self.goal[0]) - sp
            e = min(max(e, float(self._step_lo[0])), float(self._step_hi[0]))
            sp += e
            self.setpoint[0] = sp
            e = sp - position
        else:
            e = float(self.goal[0]) - position
        a = abs(e)
        if self._symmetric or not e > 0.0:
            a -= float(self.margin_ccw[0])
            duty = a * float(self._gain_ccw[0])
        else:
            a -= float(self.margin_cw[0])
            duty = a * float(self._gain_cw[0])
        duty += float(self.punch[0])
        duty = min(duty, float(self.limit[0]))
        duty *= 1.0 if a > 0.0 else 0.0
        duty = math.copysign(duty, e)
        if self._any_wheel and self.wheel[0]:
            duty = float(self.wheel_duty[0])
        duty *= float(self._driven[0])
        self.duty[0] = duty
        return duty

    def settled(self) -> bool:
        """True when no driven servo's set point is still travelling toward its goal."""
        return not bool(((self.setpoint != self.goal) & self.enabled & ~self.wheel).any())

    def load_fraction(self, speed: F64) -> F64:
        """Present Load as a signed fraction: net motor torque over full-duty torque, from the
        duty and the shaft ``speed`` [ticks/s] (+ toward larger ticks)."""
        return self._load_into(speed, np.empty(self.n))

    def _load_into(self, speed: F64, out: F64) -> F64:
        np.divide(speed, self.no_load, out=out)
        out *= self._driven
        np.subtract(self.duty, out, out=out)
        np.maximum(out, -1.0, out=out)
        return np.minimum(out, 1.0, out=out)

    def heat(self, speed: F64, dt: float) -> None:
        """Advance the winding temperature by ``dt`` from the current drawn now."""
        p = self.params
        resistance = 12.0 / p.stall_current
        # in the bank's own buffers, operation for operation (a product in either order is
        # the same float): current = stall · V / 12 · load, power = current² · R,
        # temperature += dt · (power − (temperature − ambient) / R_th) / C_th
        current, rise = self._current, self._rise
        self._load_into(speed, current)
        current *= p.stall_current * p.supply_voltage / 12.0
        np.multiply(current, current, out=current)
        current *= resistance
        np.subtract(self.temperature, p.ambient_temperature, out=rise)
        rise /= p.thermal_resistance
        np.subtract(current, rise, out=current)
        current *= dt
        current /= p.thermal_capacity
        self.temperature += current
        self.thermal_epoch += 1


    def status_block(self, position: F64, speed: F64) -> NDArray[np.uint8]:
        """Control-table bytes 36–43 of every servo, one row each: Present Position, Speed,
        Load, Voltage, Temperature — for the shaft models to copy into the servos' memory.
        The array is reused by the next call. Position is rounded and clamped to 0..1023;
        speed and load are sign-magnitude words (:func:`encode_signed`), all in one pass."""
        values, negative, bits = self._values, self._negative, self._bits
        np.maximum(position, 0.0, out=values[0])
        np.multiply(speed, 1.0 / SPEED_UNIT_TICKS, out=values[1])
        self._load_into(speed, values[2])
        values[2] *= FULL_SCALE
        np.less(values, 0.0, out=negative)
        np.abs(values, out=values)
        np.rint(values, out=values)
        np.minimum(values, FULL_SCALE, out=values)
        np.multiply(negative, float(DIRECTION_BIT), out=bits)
        values += bits
        self._words[:] = values.T
        block = self._block
        block[:, :6] = self._words.view(np.uint8)
        if self._block_epoch != self.thermal_epoch:  # temperature changed since last time
            self._block_epoch = self.thermal_epoch
            temperature = self._temperature
            np.rint(self.temperature, out=temperature)
            np.maximum(temperature, 0.0, out=temperature)
            np.minimum(temperature, 255.0, out=temperature)
            block[:, 7] = temperature
        return block

    def status_words(self, i: int, position: float, speed: float) -> tuple[int, int, int]:
        """Present Position, Speed and Load words of servo ``i`` alone — :meth:`status_block`'s
        first six bytes of its row, with the same operations on plain floats (so the same
        words); for reading one servo without computing every row. (Written out: ``max(a, b)``
        as ``b if a < b else a`` keeps its NaN; ``round`` of a float is the int rint gives.)"""
        load = speed / self.no_load
        load *= self._driven.item(i)
        load = self.duty.item(i) - load
        load = -1.0 if load < -1.0 else load
        load = (1.0 if load > 1.0 else load) * FULL_SCALE
        position = 0.0 if position < 0.0 else position
        speed *= 1.0 / SPEED_UNIT_TICKS
        word = round(position)  # (never negative: -0.0 rounds to 0)
        return 1023 if word > 1023 else word, _signed_word(speed), _signed_word(load)

    def moving_one(self, i: int, speed: float) -> bool:
        """:meth:`moving` of servo ``i`` alone."""
        if self.setpoint.item(i) != self.goal.item(i) and self.enabled.item(i):
            return True
        return abs(speed) > MOVING_THRESHOLD

    def moving(self, speed: F64) -> NDArray[np.bool_]:
        """The Moving register: the shaft turns, or the set point is still travelling.
        The array is reused by the next call."""
        travelling, turning, magnitude = self._travelling, self._turning, self._magnitude
        np.not_equal(self.setpoint, self.goal, out=travelling)
        travelling &= self.enabled
        np.abs(speed, out=magnitude)
        np.greater(magnitude, MOVING_THRESHOLD, out=turning)
        turning |= travelling
        return turning


def encode_signed(value: F64, scale: float) -> NDArray[np.int64]:
    """AX-12A sign-magnitude words: ``round(|value| · scale)`` in bits 0–9, bit 10 if negative
    (clockwise)."""
    magnitude = np.minimum(np.rint(np.abs(value) * scale), FULL_SCALE).astype(np.int64)
    return magnitude | np.where(value < 0, DIRECTION_BIT, 0)
