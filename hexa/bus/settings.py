"""What the bus assumes about each servo: its return delay and its Status Return Level."""

from __future__ import annotations

from collections.abc import Mapping

from hexa.bus.timing import DEFAULT_RETURN_DELAY_S, RETURN_DELAY_UNIT_S
from hexa.protocol.packet import BROADCAST_ID

MAX_RETURN_DELAY_S = 254 * RETURN_DELAY_UNIT_S


class ServoSettings:
    """Defaults for every servo plus per-id overrides; ``BROADCAST_ID`` means all servos."""

    __slots__ = ("_default_delay", "_default_level", "_delays", "_levels")

    def __init__(
        self,
        return_delay_s: float = DEFAULT_RETURN_DELAY_S,
        status_return_level: int = 2,
        return_delays: Mapping[int, float] | None = None,
        status_return_levels: Mapping[int, int] | None = None,
    ) -> None:
        self._default_delay = DEFAULT_RETURN_DELAY_S
        self._default_level = 2
        self._delays: dict[int, float] = {}
        self._levels: dict[int, int] = {}
        self.set_return_delay(BROADCAST_ID, return_delay_s)
        self.set_status_return_level(BROADCAST_ID, status_return_level)
        for sid, delay in (return_delays or {}).items():
            self.set_return_delay(sid, delay)
        for sid, level in (status_return_levels or {}).items():
            self.set_status_return_level(sid, level)

    def return_delay(self, servo_id: int) -> float:
        return self._delays.get(servo_id, self._default_delay)

    def set_return_delay(self, servo_id: int, seconds: float) -> None:
        """Raises ``ValueError`` naming the servo when ``seconds`` is outside 0..508 µs."""
        if not 0.0 <= seconds <= MAX_RETURN_DELAY_S + 1e-12:
            raise ValueError(f"servo {servo_id}: return delay {seconds} s outside 0..508 µs")
        if servo_id == BROADCAST_ID:
            self._default_delay = seconds
            self._delays.clear()
        else:
            self._delays[servo_id] = seconds

    def status_return_level(self, servo_id: int) -> int:
        return self._levels.get(servo_id, self._default_level)

    def set_status_return_level(self, servo_id: int, level: int) -> None:
        """Raises ``ValueError`` naming the servo when ``level`` is not 0, 1 or 2."""
        if level not in (0, 1, 2):
            raise ValueError(f"servo {servo_id}: status return level {level} not in 0, 1, 2")
        if servo_id == BROADCAST_ID:
            self._default_level = level
            self._levels.clear()
        else:
            self._levels[servo_id] = level

    def forget(self, servo_id: int) -> None:
        """Back to the datasheet defaults (after a factory reset)."""
        if servo_id == BROADCAST_ID:
            self._delays.clear()
            self._levels.clear()
            self._default_delay, self._default_level = DEFAULT_RETURN_DELAY_S, 2
        else:
            self._delays[servo_id] = DEFAULT_RETURN_DELAY_S
            self._levels[servo_id] = 2

    def rename(self, old_id: int, new_id: int) -> None:
        """Move ``old_id``'s overrides to ``new_id`` (after writing the ID register)."""
        if old_id in self._delays:
            self._delays[new_id] = self._delays.pop(old_id)
        if old_id in self._levels:
            self._levels[new_id] = self._levels.pop(old_id)
