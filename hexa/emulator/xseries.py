"""One emulated Protocol 2.0 servo (X series, MX on 2.0 firmware): its control table and what
each instruction does to it, by register name from the model's table.

The servo checks writes as the e-Manual describes: a register that is not there or read-only is
an Access error, an EEPROM register while torque is on is an Access error, a value outside the
register's range (or Goal Position outside the position limits in position mode) a Data Limit
error. REBOOT clears Hardware Error Status and reloads the RAM area; FACTORY RESET reloads the
table (0x01 keeps the ID, 0x02 the ID and baud rate). The Alert bit (0x80) rides on every status
while Hardware Error Status is non-zero.

Without a shaft model of its own the shaft moves kinematically: straight toward Goal Position at
Profile Velocity (or Velocity Limit when that is 0) while torque is on. A shaft model
(:attr:`XSeriesServo.shaft`, the twin's X-series law) replaces it through the same seam as the
AX-12A's: ``refresh(now)`` before an instruction, ``on_write(servo, address, length, now)``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol

from hexa.protocol.errors import ALERT
from hexa.protocol.instructions import Instruction

RESULT_FAIL, INSTRUCTION_ERROR, CRC_ERROR, DATA_RANGE, DATA_LENGTH, DATA_LIMIT, ACCESS = range(1, 8)
"""Result codes of the error byte (bits 0-6)."""
RETURN_DELAY_UNIT_S = 2e-6
RPM_PER_VELOCITY_UNIT = 0.229
TICKS_PER_REV = 4096
POSITION_MODES = (3,)
"""Operating modes in which Goal Position is bounded by the position limits."""


class Table(Protocol):
    """What the servo needs of a control table (``hexa.servo`` models give one)."""

    model_number: int
    size: int

    def __iter__(self) -> Any: ...
    def defaults(self) -> bytearray: ...


class XShaft(Protocol):
    """The seam a shaft model fills (see ``hexa.emulator.shaft.ShaftModel``)."""

    def refresh(self, now: float) -> None: ...
    def on_write(self, servo: Any, address: int, length: int, now: float) -> None: ...


def _signed(reg: Any) -> bool:
    return getattr(reg, "encoding", "unsigned") == "signed"


def _decode(reg: Any, raw: int) -> int:
    if _signed(reg):
        half = 1 << (8 * reg.size - 1)
        return raw - (half << 1) if raw >= half else raw
    return int(raw)


class XSeriesServo:
    """An X-series servo on a Protocol 2.0 line.

    ``baud_rates`` maps Baud Rate register values to bit/s (the model's); ``position`` is where
    the shaft is at power-up (Goal Position starts there too).
    """

    def __init__(
        self,
        servo_id: int,
        table: Table,
        baud_rates: Mapping[int, int],
        *,
        firmware: int = 46,
        baudrate: int = 57_600,
        position: int = 2048,
        shaft: XShaft | None = None,
    ) -> None:
        if not 0 <= servo_id <= 252:
            raise ValueError(f"servo id {servo_id} outside 0..252")
        self.table = table
        self.baud_rates = dict(baud_rates)
        self.firmware = firmware
        self.shaft = shaft
        self._regs = {r.name: r for r in table}
        self._owner: list[Any] = [None] * table.size
        for reg in table:
            for a in range(reg.address, reg.address + reg.size):
                self._owner[a] = reg
        self.memory = table.defaults()
        self._pending: tuple[int, bytes] | None = None
        self._moved_at: float | None = None
        self._power_up(servo_id, baudrate, position)

    # -- memory -----------------------------------------------------------------------------

    def has(self, name: str) -> bool:
        return name in self._regs

    def register(self, name: str) -> Any:
        """Register ``name`` of the servo's table (``KeyError`` if it has none)."""
        return self._regs[name]

    def get(self, name: str) -> int:
        """The value of register ``name`` (signed where the register is)."""
        reg = self._regs[name]
        raw = int.from_bytes(self.memory[reg.address : reg.address + reg.size], "little")
        return _decode(reg, raw)

    def set(self, name: str, value: int) -> None:
        """Store ``value`` in register ``name``, as the servo itself does (no checks)."""
        reg = self._regs[name]
        raw = value & ((1 << (8 * reg.size)) - 1)
        self.memory[reg.address : reg.address + reg.size] = raw.to_bytes(reg.size, "little")

    def _power_up(self, servo_id: int, baudrate: int, position: int) -> None:
        self.set("ID", servo_id)
        self.set("FIRMWARE_VERSION", self.firmware)
        self.set("BAUD_RATE", self.baud_code(baudrate))
        self._set_position(position)

    def _set_position(self, position: int) -> None:
        self.set("PRESENT_POSITION", position)
        self.set("GOAL_POSITION", position)

    def baud_code(self, baudrate: int) -> int:
        """The Baud Rate value of ``baudrate``; ``ValueError`` if the model has none near."""
        code = min(self.baud_rates, key=lambda c: abs(self.baud_rates[c] - baudrate))
        if abs(self.baud_rates[code] - baudrate) > 0.03 * baudrate:
            known = ", ".join(str(b) for b in sorted(self.baud_rates.values()))
            raise ValueError(f"{baudrate} baud is not a rate of this model (known: {known})")
        return code

    @property
    def id(self) -> int:
        return self.get("ID")

    @property
    def baudrate(self) -> int:
        return self.baud_rates.get(self.get("BAUD_RATE"), 0)

    @property
    def return_delay_s(self) -> float:
        return self.get("RETURN_DELAY_TIME") * RETURN_DELAY_UNIT_S

    @property
    def status_return_level(self) -> int:
        return self.get("STATUS_RETURN_LEVEL")

    def alert(self) -> int:
        """The Alert bit when a hardware error is latched, else 0."""
        return ALERT if self.has("HARDWARE_ERROR_STATUS") and self.get(
            "HARDWARE_ERROR_STATUS") else 0

    def answers(self, instruction: int) -> bool:
        """Whether this servo sends a status packet for ``instruction`` (unicast)."""
        level = self.status_return_level
        if instruction == Instruction.PING:
            return True
        if instruction in (Instruction.READ, Instruction.SYNC_READ, Instruction.FAST_SYNC_READ,
                           Instruction.BULK_READ, Instruction.FAST_BULK_READ):
            return level >= 1
        return level >= 2

    # -- the shaft ----------------------------------------------------------------------------

    def refresh(self, now: float) -> None:
        """Bring Present Position and Moving up to ``now``."""
        if self.shaft is not None:
            self.shaft.refresh(now)
            return
        last, self._moved_at = self._moved_at, now
        if last is None or now <= last or not self.get("TORQUE_ENABLE"):
            if self.has("MOVING"):
                self.set("MOVING", 0)
            return
        present, goal = self.get("PRESENT_POSITION"), self.get("GOAL_POSITION")
        step = self._ticks_per_s() * (now - last)
        moved = goal if abs(goal - present) <= step else present + (step if goal > present
                                                                      else -step)
        self.set("PRESENT_POSITION", round(moved))
        if self.has("MOVING"):
            self.set("MOVING", int(round(moved) != goal))

    def _ticks_per_s(self) -> float:
        units = self.get("PROFILE_VELOCITY") if self.has("PROFILE_VELOCITY") else 0
        if not units and self.has("VELOCITY_LIMIT"):
            units = self.get("VELOCITY_LIMIT")
        return max(units, 1) * RPM_PER_VELOCITY_UNIT * TICKS_PER_REV / 60.0

    # -- instructions -------------------------------------------------------------------------

    def ping(self) -> tuple[int, bytes]:
        return self.alert(), self.get("MODEL_NUMBER").to_bytes(2, "little") + bytes(
            (self.get("FIRMWARE_VERSION"),))

    def read(self, address: int, count: int) -> tuple[int, bytes]:
        """``(error, data)`` of a READ (or this servo's part of a SYNC/BULK READ)."""
        if count < 1 or address + count > self.table.size:
            return ACCESS | self.alert(), b""
        return self.alert(), bytes(self.memory[address : address + count])

    def read_params(self, params: bytes) -> tuple[int, bytes]:
        if len(params) != 4:
            return DATA_LENGTH | self.alert(), b""
        address, count = params[0] | params[1] << 8, params[2] | params[3] << 8
        return self.read(address, count)

    def write(self, address: int, data: bytes, now: float, *, registered: bool = False) -> int:
        """Check and apply (or, ``registered``, stage) a write; the result code."""
        error = self._check_write(address, data)
        if error:
            return error
        if registered:
            self._pending = (address, bytes(data))
            if self.has("REGISTERED_INSTRUCTION"):
                self.set("REGISTERED_INSTRUCTION", 1)
        else:
            self._apply(address, data, now)
        return 0

    def write_params(self, params: bytes, now: float, *, registered: bool = False) -> int:
        if len(params) < 3:
            return DATA_LENGTH
        return self.write(params[0] | params[1] << 8, params[2:], now, registered=registered)

    def action(self, now: float) -> int:
        if self._pending is None:
            return INSTRUCTION_ERROR
        address, data = self._pending
        self._pending = None
        if self.has("REGISTERED_INSTRUCTION"):
            self.set("REGISTERED_INSTRUCTION", 0)
        self._apply(address, data, now)
        return 0

    def reboot(self, now: float) -> None:
        """Restart: RAM back to its defaults (Hardware Error Status cleared, torque off),
        EEPROM and the shaft's position kept."""
        position = self.get("PRESENT_POSITION")
        defaults = self.table.defaults()
        for reg in self.table:
            if not reg.eeprom:
                self.memory[reg.address : reg.address + reg.size] = defaults[
                    reg.address : reg.address + reg.size]
        self._set_position(position)
        self._pending = None
        self._notify(0, self.table.size, now)

    def factory_reset(self, option: int, now: float) -> int:
        """FACTORY RESET: 0xFF everything, 0x01 all but the ID, 0x02 all but ID and baud."""
        if option not in (0x01, 0x02, 0xFF):
            return DATA_RANGE
        servo_id, baud = self.get("ID"), self.get("BAUD_RATE")
        position = self.get("PRESENT_POSITION")
        self.memory[:] = self.table.defaults()
        self.set("FIRMWARE_VERSION", self.firmware)
        if option in (0x01, 0x02):
            self.set("ID", servo_id)
        if option == 0x02:
            self.set("BAUD_RATE", baud)
        self._set_position(position)
        self._notify(0, self.table.size, now)
        return 0

    def _check_write(self, address: int, data: bytes) -> int:
        end = address + len(data)
        if not data or end > self.table.size:
            return ACCESS
        touched: list[Any] = []
        for a in range(address, end):
            reg = self._owner[a]
            if reg is None or not reg.writable:
                return ACCESS
            if not touched or touched[-1] is not reg:
                touched.append(reg)
        if touched[0].address != address or touched[-1].address + touched[-1].size != end:
            return DATA_LENGTH  # a write must cover whole registers
        torque_on = self.get("TORQUE_ENABLE")
        for reg in touched:
            raw = int.from_bytes(data[reg.address - address : reg.address - address + reg.size],
                                 "little")
            value = _decode(reg, raw)
            if reg.eeprom and torque_on:
                return ACCESS
            if not reg.minimum <= value <= reg.maximum:
                return DATA_LIMIT
            if reg.name == "GOAL_POSITION" and self._position_mode() and not (
                self.get("MIN_POSITION_LIMIT") <= value <= self.get("MAX_POSITION_LIMIT")
            ):
                return DATA_LIMIT
        return 0

    def _position_mode(self) -> bool:
        return not self.has("OPERATING_MODE") or self.get("OPERATING_MODE") in POSITION_MODES

    def _apply(self, address: int, data: bytes, now: float) -> None:
        self.refresh(now)  # the shaft moved under the old goal until now
        self.memory[address : address + len(data)] = data
        self._notify(address, len(data), now)

    def _notify(self, address: int, length: int, now: float) -> None:
        if self.shaft is not None:
            self.shaft.on_write(self, address, length, now)
