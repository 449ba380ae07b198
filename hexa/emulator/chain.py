"""Emulated servos daisy-chained on one half-duplex line.

The chain turns instruction bytes into status replies with their return delays. Wire time
is the caller's business (the loopback transport schedules it on the event loop, the pty
emulator sleeps it), so the chain itself never reads a clock: every call passes ``now``.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, Protocol

from hexa.emulator.framing import Frame, InstructionParser
from hexa.emulator.line import Reply, ServoLine, new_reply
from hexa.emulator.registers import RegisterFile
from hexa.emulator.servo import EmulatedServo, Identity, StaleAlarms
from hexa.emulator.shaft import KinematicShaft, ShaftModel
from hexa.protocol.control_table import AX12A, register_from_baud
from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import BROADCAST_ID

GOAL_ADDRESS = AX12A.GOAL_POSITION.address
"""Goal Position; a SYNC WRITE of it (2 bytes) or of it and Moving Speed (4) is the usual."""
_SYNC_WRITE = int(Instruction.SYNC_WRITE)
_PRESENT_POSITION = AX12A.PRESENT_POSITION.address
_READ = int(Instruction.READ)


class ReplyFaults(Protocol):
    """Fault injection seam: consulted for every reply before it goes on the line.

    Return the reply unchanged, altered (corrupted bytes, longer delay), or ``None`` to drop
    it. A later issue provides implementations; the chain ships with none (``faults=None``).
    """

    def on_reply(
        self, servo: EmulatedServo, frame: Frame, reply: Reply, now: float
    ) -> Reply | None:
        """Decide what becomes of ``reply``, the answer of ``servo`` to ``frame``."""


class _Index:
    """Who listens on the line, by id, and which shafts move them: rebuilt whenever a
    servo's id, baud rate or shaft changes (:class:`~hexa.emulator.servo.Identity`)."""

    __slots__ = ("advancers", "alarms_judged", "by_id", "epoch", "file", "file_shaft",
                 "listening", "refreshers", "row_of_id", "servo_refreshers", "shafts",
                 "solo", "solo_position", "solo_refresh", "take_goals")

    def __init__(self, chain: ServoChain) -> None:
        self.epoch = Identity.epoch
        self.alarms_judged = -1
        """:attr:`StaleAlarms.epoch` when every listener's alarms were last judged (taken
        before judging them, which may itself bump it)."""
        self.listening = [s for s in chain._servos if chain.listening(s)]
        self.by_id: dict[int, list[EmulatedServo]] = {}
        for servo in self.listening:
            self.by_id.setdefault(servo.id, []).append(servo)
        shafts: dict[int, ShaftModel] = {}
        for servo in chain._servos:
            if servo.shaft is not None:
                shafts.setdefault(id(servo.shaft), servo.shaft)
        self.shafts = list(shafts.values())
        self.refreshers = [shaft.refresh for shaft in self.shafts]
        self.advancers = [getattr(shaft, "advance", shaft.refresh) for shaft in self.shafts]
        """Before a SYNC WRITE (no reply): a model's lighter ``advance`` where it has one."""
        self.servo_refreshers: list[Any] = [getattr(s, "refresh_servo", None) for s in self.shafts]
        """Before a frame one servo answers: ``refresh_servo(servo, now)`` where a model has
        it (empty when none has)."""
        if not any(self.servo_refreshers):
            self.servo_refreshers = []
        self.solo: dict[int, EmulatedServo] = {}
        self.solo_refresh: Any = None
        """When the chain has one shaft and it has ``refresh_servo``: that, and by id each
        listener alone with its id and moved by that shaft — before a frame only such a servo
        answers, :meth:`ServoChain._refresh_for` would call just ``solo_refresh``."""
        self.solo_position: Any = None
        """That shaft's ``refresh_position(servo, now)``, if it has one: before a READ of
        Present Position alone, instead of ``solo_refresh``."""
        if len(self.shafts) == 1 and self.servo_refreshers:
            self.solo_refresh = self.servo_refreshers[0]
            self.solo_position = getattr(self.shafts[0], "refresh_position", None)
            self.solo = {i: s[0] for i, s in self.by_id.items()
                         if len(s) == 1 and s[0].shaft is self.shafts[0]}
        self.file: RegisterFile | None = None
        """The register file holding every listener's memory, when there is one and the
        listeners' ids are distinct: SYNC WRITEs of set points then take the vectorised path."""
        self.row_of_id = [-1] * 256
        self.file_shaft: Any = None
        """The one shaft of every servo in :attr:`file`, if it takes rows at once."""
        self.take_goals: Any = None
        """That shaft's ``take_goal_positions(file, params, row_of_id)``, if it has one: a
        SYNC WRITE of Goal Positions stored and loaded in one pass (False: it did nothing)."""
        files = {id(s.registers) for s in self.listening}
        ids = {s.id for s in self.listening}
        first = self.listening[0].registers if self.listening else None
        if first is not None and len(files) == 1 and len(ids) == len(self.listening):
            self.file = first
            for servo in self.listening:
                self.row_of_id[servo.id] = servo.row
            owners = {id(s.shaft) for s in first.servos}
            shaft = first.servos[0].shaft
            if len(owners) == 1 and hasattr(shaft, "on_sync_write_rows"):
                self.file_shaft = shaft
                self.take_goals = getattr(shaft, "take_goal_positions", None)


class ServoChain(ServoLine[EmulatedServo]):
    """Servos on one line at ``baudrate``: feed request bytes, get replies.

    Each frame is decoded once and handed only to the servos it concerns: the listeners
    with its id, every listener for a broadcast; a SYNC WRITE is split once into its slices.
    """

    def __init__(self, servos: Iterable[EmulatedServo], baudrate: int = 1_000_000) -> None:
        super().__init__(servos, baudrate)
        self.faults: ReplyFaults | None = None
        """Consulted per reply when set (see :class:`ReplyFaults`)."""
        self.parser = InstructionParser()
        self._index: _Index | None = None

    def _membership_changed(self) -> None:
        self._index = None

    @classmethod
    def kinematic(
        cls, ids: Iterable[int], baudrate: int = 1_000_000, *, position: int = 512
    ) -> ServoChain:
        """AX-12As with ``ids``, all listening at ``baudrate``, moved by one KinematicShaft."""
        servos = [EmulatedServo(i, position=position) for i in ids]
        for servo in servos:
            servo.set("BAUD_RATE", register_from_baud(baudrate))
        KinematicShaft(servos)
        return cls(servos, baudrate)

    def receive(self, data: bytes, now: float) -> list[Reply]:
        """Feed request bytes whose last byte finished arriving at ``now``; return the replies
        of the frames they complete, each delayed by its servo's Return Delay Time from the
        end of ``data``."""
        parser = self.parser
        if parser.whole(data, now):  # one write, one instruction: the usual case
            if data[4] == _READ and data[3] == 4 and self.faults is None:
                index = self._index
                if index is None or index.epoch != Identity.epoch:
                    index = self._current_index()
                servo = index.solo.get(data[2])
                if servo is not None:  # a READ one servo answers, as handle() would answer it
                    if data[5] == _PRESENT_POSITION and data[6] == 2 and (
                        index.solo_position is not None
                    ):  # Present Position alone: the model need bring only that up to date
                        index.solo_position(servo, now)
                    else:
                        index.solo_refresh(servo, now)
                    status = servo.read_status(data[5], data[6])
                    if status is None:
                        return []
                    return [new_reply(servo.return_delay_s, status, servo.id)]
            if data[2] == BROADCAST_ID and data[4] == _SYNC_WRITE:
                index = self._index
                if index is None or index.epoch != Identity.epoch:
                    index = self._current_index()
                for advance in index.advancers:
                    advance(now)
                params = bytes(data[5:-1])
                take = index.take_goals
                if take is not None and data[6:7] == b"\x02" and data[5] == GOAL_ADDRESS and (
                    len(params) % 3 == 2 and take(index.file, params, index.row_of_id)
                ):  # Goal Positions, 2-byte slices, in one pass: _sync_write's first case
                    if StaleAlarms.epoch != index.alarms_judged:
                        self._judge_alarms(index)
                    return []
                self._sync_write(index, params, now)
                return []
            frames = [Frame(data[2], data[4], bytes(data[5:-1]), True)]
        else:
            frames = parser.feed(data, now)
        replies: list[Reply] = []
        for frame in frames:
            index = self._current_index()
            if frame.servo_id != BROADCAST_ID:
                targets = index.by_id.get(frame.servo_id, ())
            elif frame.valid and frame.instruction == Instruction.SYNC_WRITE:
                for advance in index.advancers:
                    advance(now)
                self._sync_write(index, frame.params, now)
                continue
            else:
                targets = index.listening
            if len(targets) == 1 and index.servo_refreshers:
                self._refresh_for(index, targets[0], now)
            else:
                for refresh in index.refreshers:
                    refresh(now)
            for servo in targets:
                servo_id = servo.id
                status = servo.handle(frame, now)
                if status is None:
                    continue
                reply: Reply | None = Reply(servo.return_delay_s, status, servo_id)
                if self.faults is not None and reply is not None:
                    reply = self.faults.on_reply(servo, frame, reply, now)
                if reply is not None:
                    replies.append(reply)
        return replies

    @staticmethod
    def _refresh_for(index: _Index, target: EmulatedServo, now: float) -> None:
        """Before a frame only ``target`` answers: its shaft brings just ``target``'s registers
        up to date where the model can (``refresh_servo``); every other shaft advances."""
        for shaft, advance, refresh_servo in zip(
            index.shafts, index.advancers, index.servo_refreshers, strict=True
        ):
            if shaft is target.shaft and refresh_servo is not None:
                refresh_servo(target, now)
            elif shaft is target.shaft:
                shaft.refresh(now)
            else:
                advance(now)

    def _current_index(self) -> _Index:
        index = self._index
        if index is None or index.epoch != Identity.epoch:
            index = self._index = _Index(self)
        return index

    @staticmethod
    def _sync_write(index: _Index, params: bytes, now: float) -> None:
        """Hand each listening servo its slice of a SYNC WRITE (the first slice with its id),
        in chain order, as :meth:`EmulatedServo.handle` would: every slice is checked and
        stored, then each shaft hears of all its servos that took one at once
        (``on_sync_write`` where the model has it), then every listener's alarms are judged."""
        if len(params) < 2:
            return
        address, length = params[0], params[1]
        if length == 0 or (len(params) - 2) % (length + 1):
            return
        file = index.file
        if length == 2 and address == GOAL_ADDRESS and index.take_goals is not None and (
            index.take_goals(file, params, index.row_of_id)
        ):  # the usual case, in one pass
            if StaleAlarms.epoch != index.alarms_judged:
                ServoChain._judge_alarms(index)
            return
        if file is not None and address == GOAL_ADDRESS and length in (2, 4):
            stored = file.store_goals(params, length, index.row_of_id)
            if stored is not None:  # the rest of a SYNC WRITE of set points a file stored
                if stored[0]:
                    if index.file_shaft is not None:  # all rows at once
                        index.file_shaft.on_sync_write_rows(stored, GOAL_ADDRESS, length, now)
                    else:
                        servos = [file.servos[r] for r in sorted(stored[0])]
                        ServoChain._notify(servos, GOAL_ADDRESS, length, now)
                if StaleAlarms.epoch != index.alarms_judged:
                    ServoChain._judge_alarms(index)
                return
        slices: dict[int, bytes] = {}
        for start in range(2, len(params), length + 1):
            slices.setdefault(params[start], params[start + 1 : start + 1 + length])
        taken: list[EmulatedServo] = []
        for servo in index.listening:
            data = slices.get(servo.id)
            if data is not None and servo.store_sync_write(address, data):
                taken.append(servo)
        ServoChain._notify(taken, address, length, now)
        ServoChain._judge_alarms(index)

    @staticmethod
    def _judge_alarms(index: _Index) -> None:
        """:meth:`EmulatedServo.check_alarms` of every listener, as after a SYNC WRITE —
        skipped when no servo's error-state inputs changed since the last time (it would
        change nothing: each check returns at once while its servo is not stale)."""
        epoch = StaleAlarms.epoch
        if epoch == index.alarms_judged:
            return
        for servo in index.listening:
            servo.check_alarms()
        index.alarms_judged = epoch

    @staticmethod
    def _notify(servos: list[EmulatedServo], address: int, length: int, now: float) -> None:
        """Tell each shaft of the ``servos`` that took a SYNC WRITE, all of its servos at once
        where the model takes them (``on_sync_write``)."""
        taken: dict[int, list[EmulatedServo]] = {}
        shafts: dict[int, ShaftModel] = {}
        for servo in servos:
            shaft = servo.shaft
            if shaft is not None:
                key = id(shaft)
                if key not in shafts:
                    shafts[key], taken[key] = shaft, []
                taken[key].append(servo)
        for key, group in taken.items():
            shaft = shafts[key]
            batch = getattr(shaft, "on_sync_write", None)
            if batch is not None:
                batch(group, address, length, now)
            else:
                for servo in group:
                    shaft.on_write(servo, address, length, now)


def parse_ids(spec: str, *, low: int = 0, high: int = 253) -> list[int]:
    """Ids named by ``spec`` such as ``"1-18,20"``, ascending, without repeats.

    Raises ``ValueError`` naming the bad part (not a number, reversed range, outside
    ``low..high``, empty).
    """
    ids: set[int] = set()
    for part in spec.split(","):
        part = part.strip()
        first, sep, last = part.partition("-")
        try:
            a = int(first)
            b = int(last) if sep else a
        except ValueError:
            raise ValueError(f"{part!r} is not an id or a range like 1-18") from None
        if a > b:
            raise ValueError(f"{part!r}: range runs backwards")
        if a < low or b > high:
            raise ValueError(f"{part!r}: ids must lie in {low}..{high}")
        ids.update(range(a, b + 1))
    return sorted(ids)
