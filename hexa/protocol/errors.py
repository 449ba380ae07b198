"""The status packet's error byte, decoded into named flags."""

from __future__ import annotations

import enum


class ErrorFlag(enum.IntFlag):
    INPUT_VOLTAGE = 0x01
    ANGLE_LIMIT = 0x02
    OVERHEATING = 0x04
    RANGE = 0x08
    CHECKSUM = 0x10
    OVERLOAD = 0x20
    INSTRUCTION = 0x40


def decode_error(byte: int) -> list[str]:
    """Names of the flags set in an error byte, lowest bit first (``[]`` when healthy)."""
    return [f.name for f in ErrorFlag if byte & f and f.name is not None]
