"""An emulated BNO055 on a pseudo-terminal: its UART protocol over its page-0 register map.

The chip's side of :mod:`hexa.imu.bno055`, for tests and for trying a configuration without
the part: a thread answers register reads and writes on the pty's master end as the datasheet
describes (CHIP_ID 0xA0, writes to read-only registers refused with REGMAP_WRITE_DISABLED, the
configuration registers writable in CONFIG mode only, data registers zero in CONFIG mode,
the units of UNIT_SEL applied). The orientation and rates it reports are set from outside::

    with Bno055Pty() as chip:
        chip.set_pose(roll=0.0, pitch=math.radians(50))   # the trunk on its side
        ... hexa with imu: {name: bno055, params: {port: chip.device}} ...
"""

from __future__ import annotations

import math
import os
import select
import struct

from hexa.emulator.pty_device import PtyDevice
from hexa.imu.bno055 import (
    ACC_DATA,
    ACK,
    CHIP_ID,
    CHIP_ID_VALUE,
    DATA_LENGTH,
    GYR_LSB_DPS,
    GYR_LSB_RPS,
    MODES,
    OPR_MODE,
    PAGE_ID,
    PWR_MODE,
    QUA_LSB,
    READ,
    READ_OK,
    START,
    SYS_TRIGGER,
    UNIT_SEL,
    WRITE,
)

REGISTERS = 0x80
READ_ONLY = frozenset(range(0x00, 0x07)) | frozenset(range(ACC_DATA, 0x3B))
ANY_MODE = frozenset({OPR_MODE, PAGE_ID, SYS_TRIGGER, PWR_MODE})
"""Writable outside CONFIG mode (the datasheet's exceptions; interrupts left out)."""
WRITE_SUCCESS, WRITE_DISABLED, INVALID_ADDRESS, MAX_LENGTH = 0x01, 0x05, 0x04, 0x08
GRAVITY = 9.80665


def _quat(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


class Bno055Registers:
    """The page-0 register map and the protocol's request handling (no I/O)."""

    def __init__(self) -> None:
        self.map = bytearray(REGISTERS)
        self.map[CHIP_ID] = CHIP_ID_VALUE
        self.map[0x01], self.map[0x02], self.map[0x03] = 0xFB, 0x32, 0x0F  # sensor ids
        self.roll = self.pitch = self.yaw = 0.0
        self.gyro = (0.0, 0.0, 0.0)
        self.requests = 0

    @property
    def mode(self) -> int:
        return self.map[OPR_MODE] & 0x0F

    def set_pose(self, roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0,
                 gyro: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """The orientation [rad] and angular rate [rad/s] the chip reports from now on."""
        self.roll, self.pitch, self.yaw, self.gyro = roll, pitch, yaw, gyro

    def _data(self) -> bytes:
        if self.mode == MODES["config"]:
            return bytes(DATA_LENGTH)
        w, x, y, z = _quat(self.roll, self.pitch, self.yaw)
        # gravity seen in the body frame: R^T (0, 0, g)
        g = (-math.sin(self.pitch) * GRAVITY,
             math.sin(self.roll) * math.cos(self.pitch) * GRAVITY,
             math.cos(self.roll) * math.cos(self.pitch) * GRAVITY)
        mss = not self.map[UNIT_SEL] & 0x01
        acc = [round(v * (100 if mss else 1000 / GRAVITY)) for v in g]
        lsb = GYR_LSB_RPS if self.map[UNIT_SEL] & 0x02 else GYR_LSB_DPS * 180 / math.pi
        gyr = [round(v * lsb) for v in self.gyro]
        eul = [round(v * 16 * 180 / math.pi) for v in (self.yaw, self.roll, self.pitch)]
        qua = [round(v * QUA_LSB) for v in (w, x, y, z)]
        values = [*acc, 0, 0, 0, *gyr, *eul, *qua]
        clamp = [max(-32768, min(32767, v)) for v in values]
        return struct.pack("<16h", *clamp)

    def handle(self, request: bytes) -> bytes:
        """The reply to one complete request."""
        self.requests += 1
        if request[0] != START:
            return bytes((ACK, 0x06))
        op, reg, length = request[1], request[2], request[3]
        if length == 0 or length > 128:
            return bytes((ACK, MAX_LENGTH if length else 0x09))
        if reg + length > REGISTERS:
            return bytes((ACK, INVALID_ADDRESS))
        if op == READ:
            view = bytearray(self.map)
            view[ACC_DATA:ACC_DATA + DATA_LENGTH] = self._data()
            return bytes((READ_OK, length)) + bytes(view[reg:reg + length])
        data = request[4:4 + length]
        for i, value in enumerate(data):
            address = reg + i
            config = self.mode == MODES["config"]
            if address in READ_ONLY or not (config or address in ANY_MODE):
                return bytes((ACK, WRITE_DISABLED))
            self.map[address] = value
        return bytes((ACK, WRITE_SUCCESS))

    @staticmethod
    def request_length(buffer: bytes) -> int | None:
        """Bytes the request starting ``buffer`` takes, None until known."""
        if len(buffer) < 4:
            return None
        if buffer[0] != START:
            return 1
        return 4 + buffer[3] if buffer[1] == WRITE else 4


class Bno055Pty(Bno055Registers, PtyDevice):
    """The emulated chip behind a pty; :attr:`device` is the slave to open (115200 8N1)."""

    thread_name = "hexa-bno055"

    def __init__(self) -> None:
        Bno055Registers.__init__(self)
        PtyDevice.__init__(self)

    def set_pose(self, roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0,
                 gyro: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        with self.lock:
            super().set_pose(roll, pitch, yaw, gyro)

    def _serve(self) -> None:
        buffer = b""
        while not self._stopping.is_set():
            ready, _, _ = select.select([self._master, self._wake_r], [], [])
            if self._wake_r in ready:
                return
            try:
                buffer += os.read(self._master, 4096)
            except BlockingIOError:
                continue
            except OSError:
                return
            while True:
                need = self.request_length(buffer)
                if need is None or len(buffer) < need:
                    break
                request, buffer = buffer[:need], buffer[need:]
                if need == 1:
                    continue
                with self.lock:
                    reply = self.handle(request)
                self._send(reply)
