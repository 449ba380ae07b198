"""One error tree for hexa.

Every error hexa raises on purpose derives from :class:`HexaError`, so an embedding program can
catch them all at once, and the command line can turn them into one-line messages.
"""

from __future__ import annotations

from collections.abc import Iterable


class HexaError(Exception):
    """Base of every error hexa raises on purpose."""


class ConfigError(HexaError):
    """A configuration is invalid; the message names the field path or the file."""

    def __init__(self, message: str, *, field: str | None = None) -> None:
        self.field = field
        super().__init__(f"{field}: {message}" if field else message)


class PluginError(HexaError):
    """A plugin is unknown, failed to load, or broke its hook contract."""


class TransportError(HexaError):
    """The port could not be opened, or failed while in use (unplugged, closed)."""

    def __init__(self, message: str, *, port: str | None = None) -> None:
        self.port = port
        super().__init__(f"{port}: {message}" if port else message)


class BusClosed(TransportError):
    """A transaction was submitted to, or pending on, a bus that has shut down."""


class ProtocolError(HexaError):
    """A packet is malformed: bad header, length, or checksum."""


class BusTimeout(HexaError, TimeoutError):
    """No valid status packet arrived from a servo before its deadline (after all retries)."""

    def __init__(self, servo_id: int, timeout_s: float, attempts: int) -> None:
        self.servo_id = servo_id
        self.timeout_s = timeout_s
        self.attempts = attempts
        super().__init__(
            f"servo {servo_id}: no status packet within {timeout_s * 1e3:.2f} ms "
            f"({attempts} attempt{'s' if attempts != 1 else ''})"
        )


class CorruptReply(ProtocolError):
    """Only corrupted status packets came back from a servo (after all retries)."""

    def __init__(self, servo_id: int, attempts: int) -> None:
        self.servo_id = servo_id
        self.attempts = attempts
        super().__init__(f"servo {servo_id}: only corrupted status packets ({attempts} attempts)")


class ServoError(HexaError):
    """A servo answered with error bits set that the caller asked to treat as errors."""

    def __init__(self, servo_id: int, flags: Iterable[str]) -> None:
        self.servo_id = servo_id
        self.flags = tuple(flags)
        super().__init__(f"servo {servo_id}: error {', '.join(self.flags)}")


class ServoModelMismatch(HexaError):
    """A servo on the bus is not the model the robot description names for its joint."""

    def __init__(
        self, servo_id: int, joint: str, found: str, configured: str, *,
        port: str | None = None,
    ) -> None:
        self.servo_id = servo_id
        self.joint = joint
        self.found = found
        self.configured = configured
        where = f"{port}: " if port else ""
        super().__init__(
            f"{where}servo {servo_id} ({joint}) is {found}, but the robot description "
            f"configures {configured}"
        )


class KinematicsError(HexaError):
    """A foot target is out of reach or outside the joint limits; names the leg and target.

    ``leg`` and ``joint`` say which leg, and which joint's tick limit (``"reach"`` when the
    target lies beyond the leg's links), where the raiser knows them."""

    def __init__(self, message: str, *, leg: str | None = None, joint: str | None = None
                 ) -> None:
        self.leg = leg
        self.joint = joint
        super().__init__(message)


class SafeStop(HexaError):
    """A run stopped safely because of a persistent fault; the message says which and why."""

    def __init__(
        self, message: str, *, servo_id: int | None = None, leg: str | None = None,
        hardware_error: bool = False,
    ) -> None:
        self.servo_id = servo_id
        self.leg = leg
        self.hardware_error = hardware_error
        """The servo latched a hardware error (its torque is off): a recovery can follow."""
        super().__init__(message)
