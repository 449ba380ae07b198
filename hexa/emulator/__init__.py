"""A byte-level AX-12A emulator: servos, their daisy chain, shaft models, and a pty server."""

from __future__ import annotations

from hexa.emulator.chain import ReplyFaults, ServoChain, parse_ids
from hexa.emulator.framing import Frame, InstructionParser
from hexa.emulator.line import Reply
from hexa.emulator.servo import EmulatedServo
from hexa.emulator.shaft import MAX_TICKS_PER_S, KinematicShaft, ShaftModel

__all__ = [
    "MAX_TICKS_PER_S",
    "EmulatedServo",
    "Frame",
    "InstructionParser",
    "KinematicShaft",
    "Reply",
    "ReplyFaults",
    "ServoChain",
    "ShaftModel",
    "parse_ids",
]
