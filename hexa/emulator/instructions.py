"""The instruction side of an emulated AX-12A: what each Protocol 1.0 instruction does to
the control table, and the status packet a servo answers with.

:class:`Instructions` is a mixin of :class:`~hexa.emulator.servo.EmulatedServo`, which keeps
the memory, the cached registers and the alarms; this module decodes READ, WRITE, REG_WRITE,
ACTION, SYNC WRITE, PING and FACTORY_RESET against them and checks writes as the manual
does (docs/emulator.md states the choices where it is silent).
"""

from __future__ import annotations

import struct
from typing import TYPE_CHECKING

from hexa.emulator.framing import Frame
from hexa.protocol.control_table import AX12A, Register
from hexa.protocol.errors import ErrorFlag
from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import BROADCAST_ID, checksum, encode_status

if TYPE_CHECKING:
    from hexa.emulator.shaft import ShaftModel
    from hexa.protocol.control_table import ControlTable

_GOAL = AX12A.GOAL_POSITION.address
_CW_LIMIT, _CCW_LIMIT = AX12A.CW_ANGLE_LIMIT.address, AX12A.CCW_ANGLE_LIMIT.address
_TEMP_LIMIT, _MIN_VOLTS, _MAX_VOLTS = (
    AX12A.TEMPERATURE_LIMIT.address, AX12A.MIN_VOLTAGE_LIMIT.address,
    AX12A.MAX_VOLTAGE_LIMIT.address)
_VOLTS, _TEMP = AX12A.PRESENT_VOLTAGE.address, AX12A.PRESENT_TEMPERATURE.address
"""Addresses the error state is judged on (every AX-12A-like table shares them)."""
_WHEEL_SPEED_MAX = 2047
_WORD_STATUS = struct.Struct("8B").pack
"""A status packet carrying one word: header, id, length 4, error, the two bytes, checksum."""


class Instructions:
    """Instruction handling of :class:`~hexa.emulator.servo.EmulatedServo` (its memory,
    cached registers, alarms and shaft are the servo's own)."""

    if TYPE_CHECKING:
        table: ControlTable
        memory: bytearray | memoryview
        _id: int
        _level: int
        _alarm: int
        _alarm_stale: bool
        _owner: list[Register | None]
        _pending: tuple[int, bytes] | None
        _shaft: ShaftModel | None

        def get(self, name: str) -> int: ...
        def set(self, name: str, value: int) -> None: ...
        def error_state(self) -> int: ...
        def _check_shutdown(self) -> None: ...
        def _factory_reset(self, now: float) -> int: ...
        def _store(self, address: int, data: bytes) -> None: ...
        def _apply(self, address: int, data: bytes, now: float) -> None: ...

    def handle(self, packet: Frame, now: float) -> bytes | None:
        """Apply one instruction frame; return this servo's status packet, or ``None``.

        Frames for other ids are ignored. Broadcast frames are applied but never answered.
        Replies follow the Status Return Level in force when the frame arrived: PING always,
        READ from level 1, everything else at level 2.
        """
        broadcast = packet.servo_id == BROADCAST_ID
        if not broadcast and packet.servo_id != self._id:
            return None
        reply_id, level = self._id, self._level
        if packet.valid:
            error, data = self._execute(packet, broadcast, now)
        else:
            error, data = ErrorFlag.CHECKSUM, b""
        self._check_shutdown()
        if broadcast or not _answers(packet.instruction, level):
            return None
        return encode_status(reply_id, error | self.error_state(), data)

    def read_status(self, address: int, count: int) -> bytes | None:
        """What :meth:`handle` returns for a valid READ of ``count`` bytes from ``address``
        addressed to this servo (not broadcast): the status packet with the bytes and the
        error state, ``None`` below Status Return Level 1 — built directly, no frame."""
        reply_id, level = self._id, self._level
        memory = self.memory
        end = address + count
        if count == 2 and end <= self.table.size:  # one word: the usual READ, in one pack
            low, high = memory[address], memory[address + 1]
            if self._alarm_stale:
                self._check_shutdown()
            if level < 1:
                return None
            error = self._alarm  # error_state(), inline
            if not memory[_MIN_VOLTS] <= memory[_VOLTS] <= memory[_MAX_VOLTS]:
                error |= ErrorFlag.INPUT_VOLTAGE
            if memory[_TEMP] > memory[_TEMP_LIMIT]:
                error |= ErrorFlag.OVERHEATING
            return _WORD_STATUS(0xFF, 0xFF, reply_id, 4, error, low, high,
                                ~(reply_id + 4 + error + low + high) & 0xFF)
        data: bytes
        if count == 0 or end > self.table.size:
            error, data = int(ErrorFlag.RANGE), b""
        else:
            error, data = 0, bytes(memory[address:end])  # (before any shutdown, as handle())
        if self._alarm_stale:
            self._check_shutdown()
        if level < 1:
            return None
        bits = self._alarm  # error_state(), inline
        if not memory[_MIN_VOLTS] <= memory[_VOLTS] <= memory[_MAX_VOLTS]:
            bits |= ErrorFlag.INPUT_VOLTAGE
        if memory[_TEMP] > memory[_TEMP_LIMIT]:
            bits |= ErrorFlag.OVERHEATING
        error |= bits
        body = bytes((reply_id, len(data) + 2, error, *data))
        return b"\xff\xff" + body + bytes((checksum(body),))

    def _execute(self, packet: Frame, broadcast: bool, now: float) -> tuple[int, bytes]:
        code, params = packet.instruction, packet.params
        if code == Instruction.PING:
            return 0, b""
        if code == Instruction.READ:
            return self._read(params)
        if code == Instruction.WRITE:
            return self._write(params, now), b""
        if code == Instruction.REG_WRITE:
            return self._reg_write(params), b""
        if code == Instruction.ACTION:
            return self._action(now), b""
        if code == Instruction.FACTORY_RESET:
            return self._factory_reset(now), b""
        if code == Instruction.SYNC_WRITE and broadcast:
            self._sync_write(params, now)
            return 0, b""
        return ErrorFlag.INSTRUCTION, b""

    def _read(self, params: bytes) -> tuple[int, bytes]:
        if len(params) != 2:
            return ErrorFlag.INSTRUCTION, b""
        address, count = params
        if count == 0 or address + count > self.table.size:
            return ErrorFlag.RANGE, b""
        return 0, bytes(self.memory[address : address + count])

    def _write(self, params: bytes, now: float) -> int:
        if len(params) < 2:
            return ErrorFlag.INSTRUCTION
        address, data = params[0], params[1:]
        error = self._check_write(address, data)
        if not error:
            self._apply(address, data, now)
        return error

    def _reg_write(self, params: bytes) -> int:
        if len(params) < 2:
            return ErrorFlag.INSTRUCTION
        address, data = params[0], bytes(params[1:])
        error = self._check_write(address, data)
        if not error:
            self._pending = (address, data)
            self.set("REGISTERED", 1)
        return error

    def _action(self, now: float) -> int:
        if self._pending is None:
            return ErrorFlag.INSTRUCTION
        address, data = self._pending
        self._pending = None
        self.set("REGISTERED", 0)
        self._apply(address, data, now)
        return 0

    def _sync_write(self, params: bytes, now: float) -> None:
        if len(params) < 2:
            return
        address, length = params[0], params[1]
        blocks = params[2:]
        if length == 0 or len(blocks) % (length + 1):
            return
        for start in range(0, len(blocks), length + 1):
            if blocks[start] == self._id:
                data = blocks[start + 1 : start + 1 + length]
                if not self._check_write(address, data):
                    self._apply(address, data, now)
                return

    def store_sync_write(self, address: int, data: bytes) -> bool:
        """What :meth:`handle` does with this servo's slice of a valid SYNC WRITE, less the
        shaft: check the slice and store it (a slice that fails the checks is ignored
        silently); True when stored. The chain parses the packet once, then tells the shafts
        of every servo that took it at once and calls :meth:`check_alarms` on every listener."""
        if address == _GOAL and len(data) in (2, 4):  # set points: the usual SYNC WRITE
            if self._check_goal(data):
                return False
            self.memory[_GOAL : _GOAL + len(data)] = data
            return True
        if self._check_write(address, data):
            return False
        self._store(address, data)
        return True

    def _check_write(self, address: int, data: bytes) -> int:
        """Error bits a write of ``data`` at ``address`` would raise (0: acceptable)."""
        end = address + len(data)
        if not data or end > self.table.size:
            return ErrorFlag.RANGE
        if address == _GOAL and end in (_GOAL + 2, _GOAL + 4):
            return self._check_goal(data)
        image = bytearray(self.memory)
        image[address:end] = data
        touched: list[Register] = []
        for a in range(address, end):
            reg = self._owner[a]
            if reg is None or not reg.writable:
                return ErrorFlag.RANGE
            if not touched or touched[-1] is not reg:
                touched.append(reg)
        wheel = _value(image, self.table.CW_ANGLE_LIMIT) == _value(
            image, self.table.CCW_ANGLE_LIMIT) == 0
        locked = self.get("LOCK") == 1
        error = 0
        for reg in touched:
            value = _value(image, reg)
            if locked and (reg.eeprom or (reg.name == "LOCK" and value == 0)):
                return ErrorFlag.RANGE
            maximum = _WHEEL_SPEED_MAX if wheel and reg.name == "MOVING_SPEED" else reg.maximum
            if not reg.minimum <= value <= maximum:
                return ErrorFlag.RANGE
            if reg.name == "GOAL_POSITION" and not wheel and not (
                _value(image, self.table.CW_ANGLE_LIMIT)
                <= value
                <= _value(image, self.table.CCW_ANGLE_LIMIT)
            ):
                error |= ErrorFlag.ANGLE_LIMIT
        return error

    def _check_goal(self, data: bytes) -> int:
        """:meth:`_check_write` of Goal Position (and Moving Speed) alone: the common case."""
        memory = self.memory
        goal = data[0] | data[1] << 8
        cw = memory[_CW_LIMIT] | memory[_CW_LIMIT + 1] << 8
        ccw = memory[_CCW_LIMIT] | memory[_CCW_LIMIT + 1] << 8
        wheel = cw == ccw == 0
        if goal > 1023:
            return ErrorFlag.RANGE
        if len(data) == 4 and data[2] | data[3] << 8 > (_WHEEL_SPEED_MAX if wheel else 1023):
            return ErrorFlag.RANGE
        if not wheel and not cw <= goal <= ccw:
            return ErrorFlag.ANGLE_LIMIT
        return 0


def _answers(instruction: int, level: int) -> bool:
    if instruction == Instruction.PING:
        return True
    if instruction == Instruction.READ:
        return level >= 1
    return level >= 2


def _value(image: bytearray, reg: Register) -> int:
    return int.from_bytes(image[reg.address : reg.address + reg.size], "little")
