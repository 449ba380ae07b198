"""The emulated servos' dynamics over :class:`~hexa.servo.ax12.AX12Bank` (the AX-12A law):
the standalone emulator's :class:`DynamicShaft`, and the register publishing and SYNC WRITE
handling it shares with the MuJoCo twin's ``TwinShaft``.

Both implement the emulator's ``ShaftModel`` protocol (``refresh(now)``, ``on_write(...)``):
the servo is memory and protocol, these move its shaft with the law of :mod:`hexa.servo`.
"""

from __future__ import annotations

import importlib
import math
import os
import struct
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from hexa.config.sim import ServoModelConfig
from hexa.emulator.chain import ServoChain
from hexa.emulator.registers import RegisterFile
from hexa.emulator.servo import EmulatedServo
from hexa.protocol.control_table import AX12A, register_from_baud
from hexa.protocol.errors import ErrorFlag
from hexa.servo.ax12 import F64, HEAT_EVERY, TICKS_PER_RAD, AX12Bank
from hexa.servo.free_shaft import PURE_PYTHON_ENV

if TYPE_CHECKING:
    from hexa.emulator.registers import StoredGoals

STATUS_START = AX12A.PRESENT_POSITION.address
STATUS_END = AX12A.REGISTERED.address
"""Present Position .. Present Temperature: the block :meth:`AX12Bank.status_block` fills."""
MOVING_ADDRESS = AX12A.MOVING.address
VOLTAGE_ADDRESS = AX12A.PRESENT_VOLTAGE.address
TEMPERATURE_ADDRESS = AX12A.PRESENT_TEMPERATURE.address
GOAL_ADDRESS = AX12A.GOAL_POSITION.address
"""Goal Position (2 bytes), followed by Moving Speed (2 bytes)."""
MAX_GOAL = AX12A.GOAL_POSITION.maximum
_CW_WORD, _CCW_WORD, _GOAL_WORD, _SPEED_WORD = (
    AX12A[name].address // 2
    for name in ("CW_ANGLE_LIMIT", "CCW_ANGLE_LIMIT", "GOAL_POSITION", "MOVING_SPEED")
)
"""CW/CCW Angle Limit, Goal Position, Moving Speed: word offsets in a control-table row."""
_GOAL_SLICE = struct.Struct("<BH")
"""A SYNC WRITE slice of Goal Position: id, word."""


class StatusPublisher:
    """Copies a bank's measured registers into the servos' memory and raises the
    Overheating alarm (which, through the Shutdown mask, zeroes Torque Limit).

    The servos' memories move into one :class:`~hexa.emulator.registers.RegisterFile`
    (:attr:`registers`, row ``i`` = servo ``i`` = bank row ``i``), so publishing is a few
    numpy assignments. :meth:`publish` writes every present register; :meth:`publish_state`
    only what the servos' error state is judged on (Present Temperature) — enough before a
    SYNC WRITE, which no servo answers, so a model may leave the rest until a servo is asked.
    """

    def __init__(self, servos: Sequence[EmulatedServo], bank: AX12Bank) -> None:
        self.servos = list(servos)
        self.bank = bank
        self.registers = RegisterFile(self.servos)
        n = len(self.servos)
        self._hot = np.zeros(n, dtype=bool)
        self._hot_now = np.zeros(n, dtype=bool)
        self._temperature = np.zeros(n)
        self._temperature_bytes = np.zeros(n, dtype=np.uint8)
        self._temperature_column = self.registers.table[:, TEMPERATURE_ADDRESS]
        self._byte_range = np.zeros(n), np.full(n, 255.0)
        """0 and 255 per servo: clipping against arrays beats clipping against scalars."""
        self.judged = -1
        """The bank's thermal epoch when temperature and alarms were last brought up to date
        (while it is the bank's, :meth:`publish_state` has nothing to do)."""

    def publish(self, position: F64, speed: F64) -> None:
        """Write Present Position/Speed/Load/Voltage/Temperature and Moving of every servo."""
        block = self.bank.status_block(position, speed)
        table = self.registers.table
        self._note_state(table[:, VOLTAGE_ADDRESS : STATUS_END], block[:, 6:8])
        table[:, STATUS_START:STATUS_END] = block
        table[:, MOVING_ADDRESS] = self.bank.moving(speed)
        self._check_hot()
        self.judged = self.bank.thermal_epoch

    def publish_state(self) -> None:
        """Write only Present Temperature (what the error state needs); raise or clear the
        Overheating alarm."""
        if self.bank.thermal_epoch == self.judged:
            return
        self.judged = self.bank.thermal_epoch
        t = self._temperature
        np.rint(self.bank.temperature, out=t)
        low, high = self._byte_range
        np.maximum(t, low, out=t)
        np.minimum(t, high, out=t)
        temps = self._temperature_bytes
        temps[...] = t  # ([...] rather than [:]: the same copy, at a third of the cost)
        column = self._temperature_column
        if column.tobytes() != temps.tobytes():
            self._note_state(column, temps)
            column[...] = temps
        self._check_hot()

    def _note_state(self, old: NDArray[np.uint8], new: NDArray[np.uint8]) -> None:
        """Tell the servos whose Present Voltage/Temperature is about to change."""
        if old.tobytes() == new.tobytes():  # (np.array_equal costs several times more)
            return
        differs = old != new
        if differs.ndim > 1:
            differs = differs.any(axis=1)
        for i in np.flatnonzero(differs).tolist():
            self.servos[i].note_state_change()

    def _check_hot(self) -> None:
        hot = np.greater(self.bank.temperature, self.bank.temp_limit, out=self._hot_now)
        if hot.tobytes() != self._hot.tobytes():
            for i in np.flatnonzero(hot != self._hot).tolist():
                servo = self.servos[i]
                servo.set_alarm(ErrorFlag.OVERHEATING if hot[i] else 0)
                self.bank.load(i, servo.memory)
            self._hot = hot.copy()


def load_goals(
    bank: AX12Bank, index: Mapping[int, int], servos: Sequence[EmulatedServo]
) -> bool:
    """Hand the Goal Position (and Moving Speed) words just written to ``servos`` to ``bank``
    in one call (``index``: ``id(servo)`` → bank row; other servos are not the bank's).
    False, with nothing changed, when the batch does not apply (see
    :meth:`AX12Bank.load_goals`): then each servo goes through ``on_write``."""
    rows: list[int] = []
    goals: list[int] = []
    speeds: list[int] = []
    for servo in servos:
        i = index.get(id(servo))
        if i is None:
            continue
        memory = servo.memory
        rows.append(i)
        goals.append(memory[GOAL_ADDRESS] | memory[GOAL_ADDRESS + 1] << 8)
        speeds.append(memory[GOAL_ADDRESS + 2] | memory[GOAL_ADDRESS + 3] << 8)
    return bank.load_goals(rows, goals, speeds)


class BankSyncWrites:
    """SYNC WRITE handling for a shaft model over an :class:`AX12Bank` whose rows are its
    servos (``servos``, ``_index``: ``id(servo)`` → row): the set points of every servo that
    took the packet go to the bank in one call; anything else servo by servo (``on_write``)."""

    servos: list[EmulatedServo]
    _index: dict[int, int]

    @property
    def sync_bank(self) -> AX12Bank:
        raise NotImplementedError

    def on_write(self, servo: EmulatedServo, address: int, length: int, now: float) -> None:
        raise NotImplementedError

    def _before_sync_write(self, now: float) -> None:
        """Bring the model to ``now`` first, if it needs to."""

    def on_sync_write(
        self, servos: Sequence[EmulatedServo], address: int, length: int, now: float
    ) -> None:
        """:meth:`on_write` of every servo that took one SYNC WRITE, set points at once."""
        self._before_sync_write(now)
        if address == GOAL_ADDRESS and length in (2, 4) and load_goals(
            self.sync_bank, self._index, servos
        ):
            return
        for servo in servos:
            self.on_write(servo, address, length, now)

    def on_sync_write_rows(self, stored: StoredGoals, address: int, length: int,
                           now: float) -> None:
        """:meth:`on_sync_write` given what :meth:`RegisterFile.store_goals` stored: register
        rows (= bank rows), their Goal Position and Moving Speed words."""
        self._before_sync_write(now)
        if not self.sync_bank.load_goals(*stored):
            for i in sorted(stored[0]):
                self.on_write(self.servos[i], address, length, now)

    def take_goal_positions(
        self, file: RegisterFile, params: bytes, row_of_id: Sequence[int]
    ) -> bool:
        """A SYNC WRITE of Goal Positions alone (``params``: address, 2, then id and goal
        word per servo) that ``file`` (rows = bank rows) would store whole and the bank
        take at once, stored and loaded in one pass, once the chain has brought this model
        to the packet's instant. That is: distinct ids, each goal within 0..1023 and its
        servo's angle limits, no servo in wheel mode or with a Moving Speed the bank has
        not loaded. False, with nothing changed, otherwise: then the general path
        (:meth:`RegisterFile.store_goals`, :meth:`on_sync_write_rows`) decides."""
        words = file.words
        if words is None:
            return False
        bank = self.sync_bank
        # the bank's per-servo bookkeeping, read and written as load_goals does
        taken = _TAKE_GOALS(words, params, row_of_id, file.size // 2, bank._speed_word,
                            bank._goal_word, bank.wheel, bank._any_wheel, bank._limits,
                            bank.goal, _GOAL_LAYOUT)
        if taken == 1 and not bank._profiled:
            bank.setpoint[...] = bank.goal  # np.copyto, without its Python-level dispatch
        return taken != 0


def take_goals_python(
    words: memoryview, params: bytes, row_of_id: Sequence[int], half: int,
    speed_words: list[int], goal_words: list[int], wheel: NDArray[np.bool_], any_wheel: bool,
    limits: list[tuple[float, float]], goal: F64, layout: tuple[int, int, int, int, int],
) -> int:
    """:meth:`BankSyncWrites.take_goal_positions`' pass over the register file's ``words``
    (``half`` a servo) and the bank's lists and arrays: 0 when a slice is refused (nothing
    changed), 1 when every slice was taken, 2 when no slice was the chain's. ``layout``: the
    words of CW and CCW Angle Limit, Goal Position and Moving Speed, and the highest goal.
    :mod:`hexa.emulator._sync_goals` is the same in C."""
    cw_word, ccw_word, goal_word, speed_word, max_goal = layout
    ids = params[2::3]
    if len(set(ids)) != len(ids):
        return 0
    taken: list[tuple[int, int, int]] = []
    for servo_id, value in _GOAL_SLICE.iter_unpack(params[2:]):
        row = row_of_id[servo_id]
        if row < 0:
            continue
        base = row * half
        if not (value <= max_goal and words[base + cw_word] <= value <= words[base + ccw_word]):
            return 0
        if speed_words[row] != words[base + speed_word] or (any_wheel and wheel[row]):
            return 0
        taken.append((row, value, base))
    if not taken:
        return 2
    for row, value, base in taken:
        words[base + goal_word] = value
        if goal_words[row] != value:
            goal_words[row] = value
            low, high = limits[row]
            clamped = low if low > value else value  # AX12Bank.load_goals' clamp
            goal[row] = high if high < clamped else clamped
    return 1


def _compiled_take() -> Callable[..., int] | None:
    if os.environ.get(PURE_PYTHON_ENV, "") not in ("", "0"):
        return None
    try:
        module: Any = importlib.import_module("hexa.emulator._sync_goals")
    except ImportError:
        return None
    return module.take  # type: ignore[no-any-return]


_GOAL_LAYOUT = (_CW_WORD, _CCW_WORD, _GOAL_WORD, _SPEED_WORD, MAX_GOAL)
TAKE_GOALS_COMPILED = _compiled_take()
"""The C pass (:mod:`hexa.emulator._sync_goals`, built with the package where a compiler is
present), ``None`` without it or with ``HEXA_PURE_PYTHON`` set at import."""
_TAKE_GOALS: Callable[..., int] = TAKE_GOALS_COMPILED or take_goals_python


class DynamicShaft(BankSyncWrites):
    """Each servo integrates the AX-12A law against a nominal load inertia, 1 DOF, no gravity.

    The standalone emulator's physical model: the same controller and motor as the twin
    (:class:`~hexa.servo.ax12.AX12Bank`), with the back-EMF damping integrated implicitly and
    the gearbox's Coulomb friction (stick when it would reverse the motion). Steps of ``dt``
    are taken up to each ``refresh(now)``; a bank at rest skips ahead at no cost.
    """

    def __init__(
        self,
        servos: Iterable[EmulatedServo],
        params: ServoModelConfig | None = None,
        *,
        dt: float = 0.001,
        start: float = 0.0,
    ) -> None:
        self.servos = list(servos)
        self.params = p = params or ServoModelConfig()
        n = len(self.servos)
        self.bank = AX12Bank(n, dt, p)
        self.dt = dt
        self.time = start
        self.inertia = p.armature + p.nominal_load_inertia
        self.position = np.array([float(s.get("PRESENT_POSITION")) for s in self.servos])
        self.velocity = np.zeros(n)
        """Shaft speed [rad/s], + toward larger ticks."""
        self.external_torque = np.zeros(n)
        """A load on each shaft [N·m], + toward larger ticks (0: unloaded)."""
        self._index = {id(s): i for i, s in enumerate(self.servos)}
        self._publisher = StatusPublisher(self.servos, self.bank)
        self._damping = np.zeros(n)
        self.scalar = True
        """Step a one-servo bank in plain floats (:meth:`_integrate_one`); False: numpy."""
        for i, servo in enumerate(self.servos):
            servo.shaft = self
            self.bank.load(i, servo.memory)
            self.bank.hold(i, self.position[i])
        self._update_damping()
        self._publisher.publish(self.position, self.velocity * TICKS_PER_RAD)
        self._published = self.time

    def _update_damping(self) -> None:
        p = self.params
        self._damping = np.where(self.bank.enabled, self.bank.damping, 0.0) + p.viscous_friction

    def refresh(self, now: float) -> None:
        self.advance(now)
        if self.time != self._published:
            self._publisher.publish(self.position, self.velocity * TICKS_PER_RAD)
            self._published = self.time

    def advance(self, now: float) -> None:
        """Integrate up to ``now``; only the error state's inputs (temperature, Overheating)
        reach the servos' memory — the present registers wait for :meth:`refresh`."""
        steps = math.floor((now - self.time) / self.dt + 1e-9)
        if steps > 0:
            self._integrate(steps)
            self._publisher.publish_state()

    def on_write(self, servo: EmulatedServo, address: int, length: int, now: float) -> None:
        i = self._index.get(id(servo))
        if i is None:
            return
        self.advance(now)
        if self.bank.on_write(i, servo.memory, address, length):
            self.bank.hold(i, self.position[i])
            self._update_damping()

    @property
    def sync_bank(self) -> AX12Bank:
        return self.bank

    def _before_sync_write(self, now: float) -> None:
        self.advance(now)

    def _integrate(self, steps: int) -> None:
        if self.bank.n == 1 and self.scalar:
            self._integrate_one(steps)
            return
        bank, dt, inertia = self.bank, self.dt, self.inertia
        coulomb = self.params.coulomb_friction
        w, pos = self.velocity, self.position
        for k in range(steps):
            duty = bank.control(pos)
            if not duty.any() and not w.any() and bank.settled() and not self.external_torque.any():
                self._rest(steps - k)
                return
            tau = bank.drive_torque * duty + self.external_torque
            momentum = inertia * w
            denominator = inertia + dt * self._damping
            free = (momentum + dt * tau) / denominator
            moved = (momentum + dt * (tau - coulomb * np.sign(free))) / denominator
            moved[np.sign(moved) != np.sign(free)] = 0.0
            w[:] = moved
            pos += w * (dt * TICKS_PER_RAD)
            np.clip(pos, 0.0, 1023.0, out=pos)
            if (k + 1) % HEAT_EVERY == 0:
                bank.heat(w * TICKS_PER_RAD, HEAT_EVERY * dt)
            self.time += dt

    def _integrate_one(self, steps: int) -> None:
        """:meth:`_integrate` of a single servo in plain floats: the same operations in the
        same order (numpy's elementwise float64 arithmetic is IEEE's, as Python's), so the
        same trajectory to the bit at a fraction of the cost of 1-element numpy calls."""
        bank, dt, inertia = self.bank, self.dt, self.inertia
        coulomb = self.params.coulomb_friction
        drive = bank.drive_torque
        damping = float(self._damping[0])
        external = float(self.external_torque[0])
        w, pos = float(self.velocity[0]), float(self.position[0])
        scale = dt * TICKS_PER_RAD
        try:
            for k in range(steps):
                duty = bank.control_one(pos)
                if duty == 0.0 and w == 0.0 and bank.settled() and external == 0.0:
                    self.velocity[0], self.position[0] = w, pos
                    self._rest(steps - k)
                    return
                tau = drive * duty + external
                momentum = inertia * w
                denominator = inertia + dt * damping
                free = (momentum + dt * tau) / denominator
                moved = (momentum + dt * (tau - coulomb * _sign(free))) / denominator
                if _sign(moved) != _sign(free):
                    moved = 0.0
                w = moved
                pos += w * scale
                pos = min(max(pos, 0.0), 1023.0)
                if (k + 1) % HEAT_EVERY == 0:
                    self.velocity[0], self.position[0] = w, pos
                    bank.heat(self.velocity * TICKS_PER_RAD, HEAT_EVERY * dt)
                self.time += dt
        finally:
            self.velocity[0], self.position[0] = w, pos

    def _rest(self, steps: int) -> None:
        """Skip ``steps`` at standstill with no drive: only the windings cool."""
        p = self.params
        span = steps * self.dt
        decay = math.exp(-span / (p.thermal_resistance * p.thermal_capacity))
        bank = self.bank
        ambient = p.ambient_temperature
        bank.temperature[:] = ambient + (bank.temperature - ambient) * decay
        bank.thermal_epoch += 1
        self.time += span


def _sign(x: float) -> float:
    """``np.sign`` of a float: -1, 0 or 1 (0.0 for either zero)."""
    return 1.0 if x > 0.0 else -1.0 if x < 0.0 else 0.0


def dynamic_chain(
    ids: Iterable[int],
    baudrate: int = 1_000_000,
    *,
    position: int = 512,
    params: ServoModelConfig | None = None,
) -> ServoChain:
    """AX-12As with ``ids`` at ``baudrate`` moved by one :class:`DynamicShaft` — the dynamic
    counterpart of ``ServoChain.kinematic`` (for ``hexa emulate``)."""
    servos = [EmulatedServo(i, position=position) for i in ids]
    for servo in servos:
        servo.set("BAUD_RATE", register_from_baud(baudrate))
    DynamicShaft(servos, params)
    return ServoChain(servos, baudrate)
