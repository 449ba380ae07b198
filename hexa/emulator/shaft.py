"""What moves the emulated servos' shafts: the :class:`ShaftModel` seam and a kinematic model.

The servo (``servo.py``) is only memory and protocol. A shaft model owns the physics: it
is told when motion registers change (:meth:`ShaftModel.on_write`) and is asked to bring
the measured registers up to a time (:meth:`ShaftModel.refresh`). :class:`KinematicShaft`
is the simplest honest model; the compliance dynamics and the MuJoCo twin plug in here too.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from hexa.emulator.servo import EmulatedServo

NO_LOAD_RPM = 59.0
"""AX-12A no-load speed at 12 V."""
RPM_PER_SPEED_UNIT = 0.111
"""One unit of Moving Speed / Present Speed."""
TICKS_PER_DEGREE = 1023 / 300
DIRECTION_BIT = 0x400
"""Bit 10 of Present Speed / Present Load / wheel-mode Moving Speed: clockwise."""
MOVING_LOAD_UNITS = 40
"""Present Load reported at full speed with no external load (friction, ≈ 4 %)."""

_MOTION_REGISTERS = range(6, 10), range(24, 25), range(30, 36)
"""Angle limits, Torque Enable, Goal Position, Moving Speed, Torque Limit."""


def rpm_to_ticks_per_s(rpm: float) -> float:
    """Shaft speed in ticks per second (1 rpm = 6 °/s)."""
    return rpm * 6.0 * TICKS_PER_DEGREE


MAX_TICKS_PER_S = rpm_to_ticks_per_s(NO_LOAD_RPM)
"""≈ 1207 ticks/s: the fastest an AX-12A shaft turns."""


class ShaftModel(Protocol):
    """Moves the shafts of the servos attached to it. Times are monotonic seconds."""

    def refresh(self, now: float) -> None:
        """Bring Present Position/Speed/Load, Moving (and temperature, alarm state) of every
        attached servo up to ``now``. Called by the chain before each instruction is handled;
        ``now`` never decreases."""

    def on_write(self, servo: EmulatedServo, address: int, length: int, now: float) -> None:
        """Registers ``address .. address + length - 1`` of ``servo`` changed at ``now``
        (a WRITE, an ACTION, a SYNC WRITE slice, or a factory reset covering the table)."""


@dataclass(slots=True)
class _Motion:
    """One analytical segment: from ``origin`` at ``t0`` toward ``target`` at ``rate``."""

    origin: float
    t0: float
    target: float = 0.0
    rate: float = 0.0
    """ticks/s, ≥ 0; 0 when the shaft is not driven."""
    wheel: int = 0
    """0 in joint mode; +1 / -1 (CCW / CW) in wheel mode."""

    def position(self, now: float) -> float:
        travel = self.rate * max(0.0, now - self.t0)
        if self.wheel:
            return (self.origin + self.wheel * travel) % 1024
        distance = self.target - self.origin
        if travel >= abs(distance):
            return self.target
        return self.origin + math.copysign(travel, distance)

    def moving(self, now: float) -> bool:
        if self.wheel:
            return self.rate > 0
        return self.rate > 0 and self.position(now) != self.target

    def clockwise(self) -> bool:
        return self.wheel < 0 if self.wheel else self.target < self.origin


class KinematicShaft:
    """Shafts that move at constant speed toward the goal, ideal and unloaded.

    With torque on (Torque Enable 1 and Torque Limit > 0) the position moves toward the goal
    (clamped to the angle limits) at Moving Speed (0 = the no-load maximum, and never faster
    than it); with torque off it stays put. In wheel mode (both angle limits 0) it turns
    continuously at Moving Speed, bit 10 giving the direction. Position is exact in time:
    no stepping, any ``now`` may be asked.
    """

    def __init__(self, servos: Iterable[EmulatedServo] = ()) -> None:
        self._motions: dict[int, tuple[EmulatedServo, _Motion]] = {}
        for servo in servos:
            self.attach(servo)

    def attach(self, servo: EmulatedServo, now: float = 0.0) -> None:
        """Take over ``servo``'s shaft, at rest at its present position."""
        servo.shaft = self
        motion = _Motion(float(servo.get("PRESENT_POSITION")), now)
        self._motions[id(servo)] = (servo, motion)
        self._plan(servo, motion, now)

    def refresh(self, now: float) -> None:
        for servo, motion in self._motions.values():
            self._publish(servo, motion, now)

    def on_write(self, servo: EmulatedServo, address: int, length: int, now: float) -> None:
        entry = self._motions.get(id(servo))
        if entry is None:
            return
        written = range(address, address + length)
        if any(_overlaps(written, r) for r in _MOTION_REGISTERS):
            motion = entry[1]
            motion.origin, motion.t0 = motion.position(now), now
            self._plan(servo, motion, now)
            self._publish(servo, motion, now)

    @staticmethod
    def _plan(servo: EmulatedServo, motion: _Motion, now: float) -> None:
        driven = servo.get("TORQUE_ENABLE") == 1 and servo.get("TORQUE_LIMIT") > 0
        speed = servo.get("MOVING_SPEED")
        cw, ccw = servo.get("CW_ANGLE_LIMIT"), servo.get("CCW_ANGLE_LIMIT")
        if cw == ccw == 0:
            magnitude = speed & (DIRECTION_BIT - 1)
            motion.wheel = -1 if speed & DIRECTION_BIT else 1
            motion.rate = _units_to_rate(magnitude) if driven and magnitude else 0.0
            return
        motion.wheel = 0
        motion.target = float(min(max(servo.get("GOAL_POSITION"), cw), ccw))
        motion.rate = (_units_to_rate(speed) if speed else MAX_TICKS_PER_S) if driven else 0.0

    @staticmethod
    def _publish(servo: EmulatedServo, motion: _Motion, now: float) -> None:
        servo.set("PRESENT_POSITION", min(1023, round(motion.position(now))))
        moving = motion.moving(now)
        servo.set("MOVING", int(moving))
        if not moving:
            servo.set("PRESENT_SPEED", 0)
            servo.set("PRESENT_LOAD", 0)
            return
        direction = DIRECTION_BIT if motion.clockwise() else 0
        units = min(1023, round(motion.rate / rpm_to_ticks_per_s(RPM_PER_SPEED_UNIT)))
        load = round(MOVING_LOAD_UNITS * motion.rate / MAX_TICKS_PER_S)
        servo.set("PRESENT_SPEED", units | direction)
        servo.set("PRESENT_LOAD", load | direction)


def _units_to_rate(units: int) -> float:
    return min(MAX_TICKS_PER_S, rpm_to_ticks_per_s(units * RPM_PER_SPEED_UNIT))


def _overlaps(a: range, b: range) -> bool:
    return a.start < b.stop and b.start < a.stop
