"""Dynamixel Protocol 1.0: packets, the incremental status parser and the AX-12A control table."""

from __future__ import annotations

from hexa.protocol.control_table import AX12A, Access, ControlTable, Register
from hexa.protocol.errors import ErrorFlag, decode_error
from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import (
    BROADCAST_ID,
    StatusPacket,
    StatusParser,
    checksum,
    encode_instruction,
    encode_status,
)

__all__ = [
    "AX12A",
    "BROADCAST_ID",
    "Access",
    "ControlTable",
    "ErrorFlag",
    "Instruction",
    "Register",
    "StatusPacket",
    "StatusParser",
    "checksum",
    "decode_error",
    "encode_instruction",
    "encode_status",
]
