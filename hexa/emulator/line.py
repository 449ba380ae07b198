"""What every chain of emulated servos shares: the line's baud rate and byte time, the
servos plugged into it and which of them hear it, and the replies it puts on the wire.

:class:`~hexa.emulator.chain.ServoChain` (Protocol 1.0) and
:class:`~hexa.emulator.chain2.Protocol2Chain` (Protocol 2.0) are :class:`ServoLine` s; what
serves one to a master (the pty emulator, the loopback transport) sees the :class:`Line`
protocol only.
"""

from __future__ import annotations

from collections.abc import Iterable, Sized
from dataclasses import dataclass
from typing import Generic, Protocol, TypeVar

BITS_PER_BYTE = 10
"""8N1: start bit, eight data bits, stop bit."""
BAUD_TOLERANCE = 0.03
"""A servo understands the line when its baud rate is within 3 % of the line's."""


@dataclass(frozen=True, slots=True)
class Reply:
    """A status packet one servo puts on the line ``delay_s`` after the request ended."""

    delay_s: float
    data: bytes
    servo_id: int = -1
    """Who sent it (the id it answered as)."""


_set_delay, _set_data, _set_servo = (Reply.__dict__[name].__set__
                                     for name in ("delay_s", "data", "servo_id"))


def new_reply(delay_s: float, data: bytes, servo_id: int) -> Reply:
    """``Reply(delay_s, data, servo_id)``, its slots filled directly (the frozen dataclass's
    ``__init__`` sets each through ``object.__setattr__``): a READ's answer on the twin."""
    reply: Reply = object.__new__(Reply)
    _set_delay(reply, delay_s)
    _set_data(reply, data)
    _set_servo(reply, servo_id)
    return reply


class Line(Protocol):
    """What serves a line of emulated servos to a master (the pty emulator, the loopback
    transport)."""

    @property
    def baudrate(self) -> int: ...
    @property
    def byte_time_s(self) -> float: ...
    @property
    def parser(self) -> Sized:
        """The instruction parser (its length: bytes of a partial packet waiting)."""

    @property
    def ids(self) -> list[int]: ...

    def receive(self, data: bytes, now: float) -> list[Reply]:
        """The replies to request bytes whose last byte arrived at ``now``."""


class OnTheLine(Protocol):
    """An emulated servo as its line sees it: the id it answers to, the rate it listens at."""

    @property
    def id(self) -> int: ...
    @property
    def baudrate(self) -> int: ...


S = TypeVar("S", bound=OnTheLine)


class ServoLine(Generic[S]):
    """Servos of one kind on one half-duplex line at ``baudrate``. Subclasses decode the
    requests; :meth:`_membership_changed` is their hook for what they derive from who is on
    the line and at what rate."""

    def __init__(self, servos: Iterable[S], baudrate: int) -> None:
        self._servos = list(servos)
        self._baudrate = baudrate
        self._byte_time_s = BITS_PER_BYTE / baudrate

    def _membership_changed(self) -> None:
        """Called when a servo is added or the line's rate changes."""

    @property
    def baudrate(self) -> int:
        """The line's rate; servos at another rate do not hear it."""
        return self._baudrate

    @baudrate.setter
    def baudrate(self, value: int) -> None:
        self._baudrate = value
        self._byte_time_s = BITS_PER_BYTE / value
        self._membership_changed()

    @property
    def byte_time_s(self) -> float:
        """Time one byte occupies the wire at the line's baud rate."""
        return self._byte_time_s

    @property
    def servos(self) -> list[S]:
        return list(self._servos)

    @property
    def ids(self) -> list[int]:
        """Current ids of the servos on the line, ascending (ids change with ID writes)."""
        return sorted(s.id for s in self._servos)

    def servo(self, servo_id: int) -> S:
        """The servo currently answering to ``servo_id``; ``KeyError`` if none."""
        for s in self._servos:
            if s.id == servo_id:
                return s
        raise KeyError(f"no servo with id {servo_id} on the chain")

    def add(self, servo: S) -> None:
        """Plug one more servo into the line."""
        self._servos.append(servo)
        self._membership_changed()

    def listening(self, servo: S) -> bool:
        """Whether ``servo`` decodes the line (its baud rate matches the line's)."""
        return abs(servo.baudrate - self._baudrate) <= BAUD_TOLERANCE * self._baudrate
