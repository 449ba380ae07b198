"""Emulated Protocol 2.0 servos daisy-chained on one half-duplex line.

The same contract as :class:`hexa.emulator.chain.ServoChain` (``receive(data, now)`` returns
the replies with their delays from the end of the request; ``baudrate``, ``byte_time_s``,
``ids``, ``servo(id)``, ``parser``), so the pty emulator and the loopback transport serve it
unchanged. Instruction packets are parsed with the servo's semantics of
:class:`hexa.protocol.packet2.Packet2Parser` (CRC-16, stuffing); a partial packet older than
100 ms is forgotten.

Several servos answering one request (SYNC READ, BULK READ, a broadcast PING) answer in turn,
each its return delay after the one before; a FAST SYNC READ or FAST BULK READ is answered by
one packet from the broadcast id. A servo listed there that does not answer leaves that packet
cut short before its block, as the line would.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

from hexa.emulator.framing import INTER_BYTE_TIMEOUT_S
from hexa.emulator.line import Reply, ServoLine
from hexa.emulator.xseries import DATA_LENGTH, INSTRUCTION_ERROR, XSeriesServo
from hexa.protocol import packet2 as p2
from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import Packet
from hexa.servo.model import ServoModel

if TYPE_CHECKING:
    from hexa.emulator.faults2 import Protocol2Faults

_READS = (Instruction.SYNC_READ, Instruction.FAST_SYNC_READ, Instruction.BULK_READ,
          Instruction.FAST_BULK_READ)


class Protocol2Chain(ServoLine[XSeriesServo]):
    """X-series servos on one Protocol 2.0 line at ``baudrate``: feed request bytes, get
    replies."""

    protocol = 2

    def __init__(self, servos: Iterable[XSeriesServo], baudrate: int = 57_600) -> None:
        super().__init__(servos, baudrate)
        self.parser = p2.Packet2Parser(status=False)
        self._last: float | None = None
        self.faults: Protocol2Faults | None = None
        """Fault injection (:mod:`hexa.emulator.faults2`), none by default."""

    @classmethod
    def of_model(
        cls, model: ServoModel, ids: Iterable[int], baudrate: int, *,
        firmware: int | None = None, position: int | None = None,
    ) -> Protocol2Chain:
        """Servos of ``model`` (its control table and baud-rate codes) with ``ids``, all at
        ``baudrate``, at the model's centre tick unless ``position`` is given."""
        table, rates = model.table, model.baud_rates
        if position is None:
            position = model.center_tick
        if firmware is None:
            firmware = table["FIRMWARE_VERSION"].default or 46
        servos = [XSeriesServo(i, table, rates, firmware=firmware, baudrate=baudrate,
                               position=position) for i in ids]
        return cls(servos, baudrate)

    # -- the line -----------------------------------------------------------------------------

    def receive(self, data: bytes, now: float) -> list[Reply]:
        """Feed request bytes whose last byte arrived at ``now``; the replies of the packets
        they complete."""
        parser = self.parser
        if len(parser) and self._last is not None and now - self._last > INTER_BYTE_TIMEOUT_S:
            parser.clear()
        self._last = now
        replies: list[Reply] = []
        faults = self.faults
        for frame in parser.feed(data):
            listening = [s for s in self._servos if self.listening(s)]
            for servo in listening:
                servo.refresh(now)
            if faults is not None:
                faults.update(now)
            if frame.servo_id == p2.BROADCAST_ID:
                replies += self._broadcast(frame, listening, now)
            else:
                for servo in listening:
                    if servo.id == frame.servo_id:
                        reply = self._unicast(servo, frame, now)
                        if reply is not None:
                            replies.append(reply)
        if faults is not None and replies:
            kept = [faults.on_reply(reply, now) for reply in replies]
            replies = [reply for reply in kept if reply is not None]
        return replies

    def _unicast(self, servo: XSeriesServo, frame: Packet, now: float) -> Reply | None:
        code, params = frame.code, frame.params
        reply_id, answers = servo.id, servo.answers(code)
        data = b""
        if code == Instruction.PING:
            error, data = servo.ping()
        elif code == Instruction.READ:
            error, data = servo.read_params(params)
        elif code in (Instruction.WRITE, Instruction.REG_WRITE):
            error = servo.write_params(params, now, registered=code == Instruction.REG_WRITE)
            error |= servo.alert()
        elif code == Instruction.ACTION:
            error = servo.action(now) | servo.alert()
        elif code == Instruction.FACTORY_RESET:
            error = servo.factory_reset(params[0], now) if len(params) == 1 else DATA_LENGTH
        elif code == Instruction.REBOOT:  # answered before the restart
            error = servo.alert()
            servo.reboot(now)
        else:
            error = INSTRUCTION_ERROR | servo.alert()
        if not answers:
            return None
        return Reply(servo.return_delay_s, p2.encode_status(reply_id, error, data), reply_id)

    def _broadcast(self, frame: Packet, listening: list[XSeriesServo], now: float) -> list[Reply]:
        code, params = frame.code, frame.params
        if code == Instruction.PING:
            order = sorted(listening, key=lambda s: s.id)
            return self._in_turn([(s, *s.ping()) for s in order])
        if code == Instruction.SYNC_WRITE:
            self._sync_write(params, listening, now)
        elif code == Instruction.BULK_WRITE:
            self._bulk_write(params, listening, now)
        elif code in _READS:
            return self._group_read(code, params, listening, now)
        elif code in (Instruction.WRITE, Instruction.REG_WRITE):
            for servo in listening:
                servo.write_params(params, now, registered=code == Instruction.REG_WRITE)
        elif code == Instruction.ACTION:
            for servo in listening:
                servo.action(now)
        elif code == Instruction.REBOOT:
            for servo in listening:
                servo.reboot(now)
        elif code == Instruction.FACTORY_RESET and len(params) == 1:
            for servo in listening:
                servo.factory_reset(params[0], now)
        return []

    @staticmethod
    def _by_id(listening: list[XSeriesServo]) -> dict[int, XSeriesServo]:
        found: dict[int, XSeriesServo] = {}
        for servo in listening:
            found.setdefault(servo.id, servo)
        return found

    def _sync_write(self, params: bytes, listening: list[XSeriesServo], now: float) -> None:
        if len(params) < 4:
            return
        address, size = params[0] | params[1] << 8, params[2] | params[3] << 8
        blocks = params[4:]
        if size == 0 or len(blocks) % (size + 1):
            return
        servos = self._by_id(listening)
        for start in range(0, len(blocks), size + 1):
            servo = servos.get(blocks[start])
            if servo is not None:
                servo.write(address, blocks[start + 1 : start + 1 + size], now)

    def _bulk_write(self, params: bytes, listening: list[XSeriesServo], now: float) -> None:
        servos = self._by_id(listening)
        pos = 0
        while pos + 5 <= len(params):
            servo_id = params[pos]
            address = params[pos + 1] | params[pos + 2] << 8
            size = params[pos + 3] | params[pos + 4] << 8
            data = params[pos + 5 : pos + 5 + size]
            if size == 0 or len(data) != size:
                return
            servo = servos.get(servo_id)
            if servo is not None:
                servo.write(address, data, now)
            pos += 5 + size

    def _group_read(
        self, code: int, params: bytes, listening: list[XSeriesServo], now: float
    ) -> list[Reply]:
        """SYNC READ, FAST SYNC READ, BULK READ, FAST BULK READ."""
        reads: list[tuple[int, int, int]] = []
        if code in (Instruction.SYNC_READ, Instruction.FAST_SYNC_READ):
            if len(params) < 5:
                return []
            address, count = params[0] | params[1] << 8, params[2] | params[3] << 8
            reads = [(i, address, count) for i in params[4:]]
        else:
            if len(params) % 5 or not params:
                return []
            for pos in range(0, len(params), 5):
                reads.append((params[pos], params[pos + 1] | params[pos + 2] << 8,
                              params[pos + 3] | params[pos + 4] << 8))
        servos = self._by_id(listening)
        answers: list[tuple[XSeriesServo, int, bytes]] = []
        missing = False
        faults = self.faults
        for servo_id, address, count in reads:
            servo = servos.get(servo_id)
            if servo is None or not servo.answers(code) or (
                    faults is not None and faults.silent(servo_id, now)):
                missing = True
                if code in (Instruction.FAST_SYNC_READ, Instruction.FAST_BULK_READ):
                    break
                continue
            error, data = servo.read(address, count)
            answers.append((servo, error, data.ljust(count, b"\0")))
        if code in (Instruction.SYNC_READ, Instruction.BULK_READ):
            return self._in_turn(answers)
        return self._fast_reply(answers, [r[2] for r in reads], cut=missing)

    def _in_turn(self, answers: Sequence[tuple[XSeriesServo, int, bytes]]) -> list[Reply]:
        """One status packet per servo, each its return delay after the one before."""
        replies: list[Reply] = []
        delay = 0.0
        for servo, error, data in answers:
            packet = p2.encode_status(servo.id, error, data)
            delay += servo.return_delay_s
            replies.append(Reply(delay, packet, servo.id))
            delay += len(packet) * self._byte_time_s
        return replies

    def _fast_reply(
        self, answers: list[tuple[XSeriesServo, int, bytes]], counts: list[int], *, cut: bool
    ) -> list[Reply]:
        """One packet from 0xFE; cut before the block of the first servo that did not answer."""
        if not answers:
            return []
        blocks = [(error, servo.id, data) for servo, error, data in answers]
        if cut or len(blocks) < len(counts):  # the header announces every block
            full = blocks + [(0, 0, bytes(c)) for c in counts[len(blocks):]]
            packet = p2.encode_fast_reply(full)
            packet = packet[: 8 + sum(len(d) + 4 for _, _, d in blocks)]
        else:
            packet = p2.encode_fast_reply(blocks)
        first = answers[0][0]
        return [Reply(first.return_delay_s, packet, p2.BROADCAST_ID)]
