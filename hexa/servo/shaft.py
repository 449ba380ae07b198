"""Shaft models over :class:`~hexa.servo.ax12.AX12Bank`: the standalone emulator's DynamicShaft,
and the register publishing it shares with the MuJoCo twin's TwinShaft.

Both implement the emulator's ``ShaftModel`` protocol (``refresh(now)``, ``on_write(...)``):
the servo is memory and protocol, these move its shaft with the AX-12A law.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from hexa.config.sim import ServoModelConfig
from hexa.protocol.errors import ErrorFlag
from hexa.servo.ax12 import F64, TICKS_PER_RAD, AX12Bank

if TYPE_CHECKING:
    from hexa.emulator.chain import ServoChain
    from hexa.emulator.servo import EmulatedServo

STATUS_START, STATUS_END, MOVING_ADDRESS = 36, 44, 46
"""Present Position .. Present Temperature are bytes 36–43; Moving is byte 46."""
HEAT_EVERY = 10
"""Steps between thermal updates (the winding's time constant is tens of seconds)."""


class StatusPublisher:
    """Copies a bank's measured registers into the servos' memory and raises the
    Overheating alarm (which, through the Shutdown mask, zeroes Torque Limit)."""

    def __init__(self, servos: Sequence[EmulatedServo], bank: AX12Bank) -> None:
        self.servos = list(servos)
        self.bank = bank
        self._hot = np.zeros(len(self.servos), dtype=bool)
        self._hot_now = np.zeros(len(self.servos), dtype=bool)

    def publish(self, position: F64, speed: F64) -> None:
        """Write Present Position/Speed/Load/Voltage/Temperature and Moving of every servo."""
        rows = self.bank.status_block(position, speed).tobytes()
        moving = self.bank.moving(speed).tolist()
        width = STATUS_END - STATUS_START
        for i, servo in enumerate(self.servos):
            memory = servo.memory
            memory[STATUS_START:STATUS_END] = rows[i * width : (i + 1) * width]
            memory[MOVING_ADDRESS] = moving[i]
        hot = np.greater(self.bank.temperature, self.bank.temp_limit, out=self._hot_now)
        if hot.tobytes() != self._hot.tobytes():
            for i in np.flatnonzero(hot != self._hot).tolist():
                servo = self.servos[i]
                servo.set_alarm(ErrorFlag.OVERHEATING if hot[i] else 0)
                self.bank.load(i, servo.memory)
            self._hot = hot.copy()


class DynamicShaft:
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
        for i, servo in enumerate(self.servos):
            servo.shaft = self
            self.bank.load(i, servo.memory)
            self.bank.hold(i, self.position[i])
        self._update_damping()
        self._publisher.publish(self.position, self.velocity * TICKS_PER_RAD)

    def _update_damping(self) -> None:
        p = self.params
        self._damping = np.where(self.bank.enabled, self.bank.damping, 0.0) + p.viscous_friction

    def refresh(self, now: float) -> None:
        steps = math.floor((now - self.time) / self.dt + 1e-9)
        if steps <= 0:
            return
        self._integrate(steps)
        self._publisher.publish(self.position, self.velocity * TICKS_PER_RAD)

    def on_write(self, servo: EmulatedServo, address: int, length: int, now: float) -> None:
        i = self._index.get(id(servo))
        if i is None:
            return
        self.refresh(now)
        if self.bank.on_write(i, servo.memory, address, length):
            self.bank.hold(i, self.position[i])
            self._update_damping()

    def _integrate(self, steps: int) -> None:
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

    def _rest(self, steps: int) -> None:
        """Skip ``steps`` at standstill with no drive: only the windings cool."""
        p = self.params
        span = steps * self.dt
        decay = math.exp(-span / (p.thermal_resistance * p.thermal_capacity))
        bank = self.bank
        ambient = p.ambient_temperature
        bank.temperature[:] = ambient + (bank.temperature - ambient) * decay
        self.time += span


def dynamic_chain(
    ids: Iterable[int],
    baudrate: int = 1_000_000,
    *,
    position: int = 512,
    params: ServoModelConfig | None = None,
) -> ServoChain:
    """AX-12As with ``ids`` at ``baudrate`` moved by one :class:`DynamicShaft` — the dynamic
    counterpart of ``ServoChain.kinematic`` (for ``hexa emulate``)."""
    from hexa.emulator.chain import ServoChain
    from hexa.emulator.servo import EmulatedServo
    from hexa.protocol.control_table import register_from_baud

    servos = [EmulatedServo(i, position=position) for i in ids]
    for servo in servos:
        servo.set("BAUD_RATE", register_from_baud(baudrate))
    DynamicShaft(servos, params)
    return ServoChain(servos, baudrate)
