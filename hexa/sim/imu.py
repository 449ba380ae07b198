"""The trunk IMU: samples taken inside the physics stepping at exact multiples of its period
(400 Hz like the paper's XSens unit), kept in a ring buffer the telemetry drains.

Each sample holds the trunk orientation (quaternion, as roll and pitch when drained), the gyro
(rad/s) and the accelerometer (m/s², *specific force* in the IMU frame: it reads +9.81 on z at
rest, as a real accelerometer does).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]
_WIDTH = 11  # t, quat (w, x, y, z), gyro xyz, acc xyz


@dataclass(frozen=True, slots=True)
class ImuSamples:
    """A batch of IMU samples, oldest first; arrays of equal length."""

    t: F64
    """Simulated time of each sample [s]."""
    roll: F64
    """Rotation about the trunk's x axis [rad]."""
    pitch: F64
    """Rotation about the trunk's y axis [rad] (positive nose down)."""
    gyro: F64
    """Angular velocity in the IMU frame, shape (n, 3) [rad/s]."""
    acc: F64
    """Specific force in the IMU frame, shape (n, 3) [m/s²]."""
    quat: F64
    """Orientation quaternions (w, x, y, z), shape (n, 4)."""

    def __len__(self) -> int:
        return len(self.t)


def roll_pitch(quat: F64) -> tuple[F64, F64]:
    """Roll and pitch [rad] (ZYX Euler angles) of quaternions (w, x, y, z), shape (n, 4)."""
    w, x, y, z = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    return roll, pitch


class ImuBuffer:
    """A fixed-capacity ring of raw samples; the oldest are overwritten (and counted in
    :attr:`dropped`) when nobody drains it."""

    def __init__(self, capacity: int = 8192) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be positive, got {capacity}")
        self._rows = np.zeros((capacity, _WIDTH))
        self._state = np.zeros(3, dtype=np.int64)
        """Start row, samples held, samples dropped: in one array so that the twin's compiled
        stepper (:mod:`hexa.sim.stepper`) records into the same ring."""

    def __len__(self) -> int:
        return int(self._state[1])

    @property
    def capacity(self) -> int:
        """Samples the ring holds before it overwrites the oldest."""
        return len(self._rows)

    @property
    def dropped(self) -> int:
        """Samples overwritten before being drained."""
        return int(self._state[2])

    def record(self, t: float, quat: F64, gyro: F64, acc: F64) -> None:
        """Store one sample (copies the values)."""
        row = self._next_row()
        row[0] = t
        row[1:5] = quat
        row[5:8] = gyro
        row[8:11] = acc

    def record_block(self, t: float, sample: F64) -> None:
        """Store one sample given as quat, gyro and acc back to back (10 values, copied)."""
        row = self._next_row()
        row[0] = t
        row[1:11] = sample

    def _next_row(self) -> F64:
        """The row the next sample goes to (the oldest when full, counted as dropped)."""
        capacity = len(self._rows)
        state = self._state
        start, count = int(state[0]), int(state[1])
        index = (start + count) % capacity
        if count == capacity:
            state[0] = (start + 1) % capacity
            state[2] += 1
        else:
            state[1] = count + 1
        row: F64 = self._rows[index]
        return row

    def clear(self) -> None:
        self._state[:2] = 0

    def drain(self) -> ImuSamples:
        """Every sample recorded since the last drain, oldest first; empties the buffer."""
        start, count = int(self._state[0]), int(self._state[1])
        order = (start + np.arange(count)) % len(self._rows)
        rows = self._rows[order]
        self.clear()
        quat = rows[:, 1:5]
        roll, pitch = roll_pitch(quat)
        return ImuSamples(rows[:, 0], roll, pitch, rows[:, 5:8], rows[:, 8:11], quat)
