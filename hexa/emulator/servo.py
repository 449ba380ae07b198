"""One emulated AX-12A: its control-table memory and its answers to instruction packets.

The servo is memory and protocol only; what moves the shaft is its :attr:`EmulatedServo.shaft`
(see ``shaft.py``). Behaviour follows the Protocol 1.0 / AX-12A manual; where the manual is
silent the choice is stated in docs/emulator.md.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hexa.emulator.framing import Frame
from hexa.protocol.control_table import AX12A, ControlTable, Register, baud_from_register
from hexa.protocol.errors import ErrorFlag
from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import BROADCAST_ID, encode_status

if TYPE_CHECKING:
    from hexa.emulator.shaft import ShaftModel

RETURN_DELAY_UNIT_S = 2e-6
HARDWARE_ERRORS = ErrorFlag.INPUT_VOLTAGE | ErrorFlag.OVERHEATING | ErrorFlag.OVERLOAD
"""Error bits that describe the servo's state (as opposed to the last instruction)."""
_WHEEL_SPEED_MAX = 2047


class EmulatedServo:
    """An AX-12A on the bus: ``handle()`` one instruction frame, get its status reply bytes.

    ``position`` is where the shaft is at power-up (Goal Position starts there too, as on
    the real servo). Torque Limit starts as a copy of Max Torque.
    """

    def __init__(
        self,
        servo_id: int,
        table: ControlTable = AX12A,
        firmware: int = 24,
        *,
        position: int = 512,
        shaft: ShaftModel | None = None,
    ) -> None:
        if not 0 <= servo_id <= 253:
            raise ValueError(f"servo id {servo_id} outside 0..253")
        self.table = table
        self.firmware = firmware
        self.shaft: ShaftModel | None = shaft
        """Moves this servo's shaft; ``None`` leaves it where it is."""
        self.memory = table.defaults()
        self._owner: list[Register | None] = [None] * table.size
        for reg in table:
            for a in range(reg.address, reg.address + reg.size):
                self._owner[a] = reg
        self._pending: tuple[int, bytes] | None = None
        self._alarm = 0
        self._shutdown_seen = 0
        self._power_up(servo_id, position)

    # -- memory -----------------------------------------------------------------------------

    def get(self, name: str) -> int:
        """The value of register ``name`` (little-endian)."""
        reg = self.table[name]
        return int.from_bytes(self.memory[reg.address : reg.address + reg.size], "little")

    def set(self, name: str, value: int) -> None:
        """Store ``value`` in register ``name`` directly: no checks, no side effects.

        For shaft models and tests; the master's writes go through :meth:`handle`.
        """
        reg = self.table[name]
        self.memory[reg.address : reg.address + reg.size] = value.to_bytes(reg.size, "little")

    @property
    def id(self) -> int:
        return self.get("ID")

    @property
    def baudrate(self) -> int:
        """The line rate this servo listens at (Baud Rate register)."""
        return baud_from_register(self.get("BAUD_RATE"))

    @property
    def return_delay_s(self) -> float:
        """Time between the end of an instruction and the start of the status reply."""
        return self.get("RETURN_DELAY_TIME") * RETURN_DELAY_UNIT_S

    # -- alarms -----------------------------------------------------------------------------

    def set_alarm(self, bits: int) -> None:
        """Set the hardware error bits that are true now (Overload, Overheating, Input Voltage),
        as the shaft model sees them. A bit newly raised that the Shutdown mask selects sets
        Torque Limit to 0; the master restores output by writing a nonzero Torque Limit."""
        self._alarm = bits & HARDWARE_ERRORS
        self._check_shutdown()

    def error_state(self) -> int:
        """Hardware error bits now: those the shaft reported, plus voltage and temperature
        judged against their limits."""
        bits = self._alarm
        volts = self.get("PRESENT_VOLTAGE")
        if not self.get("MIN_VOLTAGE_LIMIT") <= volts <= self.get("MAX_VOLTAGE_LIMIT"):
            bits |= ErrorFlag.INPUT_VOLTAGE
        if self.get("PRESENT_TEMPERATURE") > self.get("TEMPERATURE_LIMIT"):
            bits |= ErrorFlag.OVERHEATING
        return int(bits)

    def _check_shutdown(self) -> None:
        bits = self.error_state()
        raised = bits & ~self._shutdown_seen & self.get("SHUTDOWN")
        self._shutdown_seen = bits
        if raised:
            self.set("TORQUE_LIMIT", 0)

    # -- protocol ---------------------------------------------------------------------------

    def handle(self, packet: Frame, now: float) -> bytes | None:
        """Apply one instruction frame; return this servo's status packet, or ``None``.

        Frames for other ids are ignored. Broadcast frames are applied but never answered.
        Replies follow the Status Return Level in force when the frame arrived: PING always,
        READ from level 1, everything else at level 2.
        """
        broadcast = packet.servo_id == BROADCAST_ID
        if not broadcast and packet.servo_id != self.id:
            return None
        reply_id, level = self.id, self.get("STATUS_RETURN_LEVEL")
        if packet.valid:
            error, data = self._execute(packet, broadcast, now)
        else:
            error, data = ErrorFlag.CHECKSUM, b""
        self._check_shutdown()
        if broadcast or not _answers(packet.instruction, level):
            return None
        return encode_status(reply_id, error | self.error_state(), data)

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
            if blocks[start] == self.id:
                data = blocks[start + 1 : start + 1 + length]
                if not self._check_write(address, data):
                    self._apply(address, data, now)
                return

    def _factory_reset(self, now: float) -> int:
        if self.get("LOCK"):
            return ErrorFlag.RANGE
        self._power_up(1, self.get("PRESENT_POSITION"), keep_physical=True)
        if self.shaft is not None:
            self.shaft.on_write(self, 0, self.table.size, now)
        return 0

    def _power_up(self, servo_id: int, position: int, *, keep_physical: bool = False) -> None:
        physical = [
            (name, self.get(name))
            for name in ("PRESENT_POSITION", "PRESENT_VOLTAGE", "PRESENT_TEMPERATURE")
        ] if keep_physical else []
        self.memory[:] = self.table.defaults()
        self.set("ID", servo_id)
        self.set("FIRMWARE_VERSION", self.firmware)
        self.set("PRESENT_POSITION", position)
        for name, value in physical:
            self.set(name, value)
        self.set("GOAL_POSITION", self.get("PRESENT_POSITION"))
        self.set("TORQUE_LIMIT", self.get("MAX_TORQUE"))
        self._pending = None

    def _check_write(self, address: int, data: bytes) -> int:
        """Error bits a write of ``data`` at ``address`` would raise (0: acceptable)."""
        end = address + len(data)
        if not data or end > self.table.size:
            return ErrorFlag.RANGE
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

    def _apply(self, address: int, data: bytes, now: float) -> None:
        self.memory[address : address + len(data)] = data
        if self.shaft is not None:
            self.shaft.on_write(self, address, len(data), now)

    def __repr__(self) -> str:
        return f"EmulatedServo(id={self.id}, model={self.get('MODEL_NUMBER')})"


def _answers(instruction: int, level: int) -> bool:
    if instruction == Instruction.PING:
        return True
    if instruction == Instruction.READ:
        return level >= 1
    return level >= 2


def _value(image: bytearray, reg: Register) -> int:
    return int.from_bytes(image[reg.address : reg.address + reg.size], "little")
