"""The daisy chain: dispatch, return delays, baud matching, motion seen through READs; every
request through ServoChain.receive.

The usual READ (one servo answering, built by ``EmulatedServo.read_status``) and SYNC WRITE of
set points (stored in the register file, loaded into the servo bank at once) each have a fast
path; each is checked against the general one — every servo handling the frame itself, as the
manual says — by a property test, through memory and the motion that follows."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexa.emulator import parse_ids
from hexa.emulator.chain import ServoChain
from hexa.emulator.dynamics import DynamicShaft, dynamic_chain
from hexa.emulator.framing import Frame, InstructionParser
from hexa.emulator.line import Reply
from hexa.emulator.registers import RegisterFile
from hexa.emulator.servo import EmulatedServo
from hexa.emulator.shaft import MAX_TICKS_PER_S
from hexa.protocol.control_table import AX12A
from hexa.protocol.errors import ErrorFlag
from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import BROADCAST_ID, PacketParser, encode_instruction
from hexa.servo.ax12 import DIRECTION_BIT, FULL_SCALE, SPEED_UNIT_TICKS, AX12Bank


def test_only_the_addressed_servo_answers_with_its_return_delay() -> None:
    chain = ServoChain.kinematic([1, 2, 3])
    chain.servo(2).set("RETURN_DELAY_TIME", 0)
    (reply,) = chain.receive(encode_instruction(2, Instruction.PING), now=0.0)
    assert reply == Reply(0.0, bytes.fromhex("FFFF020200FB"), 2)
    (reply,) = chain.receive(encode_instruction(3, Instruction.PING), now=0.0)
    assert reply.delay_s == pytest.approx(500e-6)


def test_broadcast_ping_gets_no_reply() -> None:
    chain = ServoChain.kinematic(range(1, 19))
    assert chain.receive(encode_instruction(BROADCAST_ID, Instruction.PING), now=0.0) == []


def test_properties() -> None:
    chain = ServoChain.kinematic([4, 2], baudrate=57600)
    assert chain.ids == [2, 4]
    assert chain.byte_time_s == pytest.approx(10 / 57600)
    assert chain.servo(4).baudrate == 57143
    with pytest.raises(KeyError, match="9"):
        chain.servo(9)


def test_servo_at_another_baud_is_deaf_until_the_line_follows() -> None:
    chain = ServoChain.kinematic([1])
    ping = encode_instruction(1, Instruction.PING)
    (reply,) = chain.receive(encode_instruction(1, Instruction.WRITE, bytes([4, 3])), now=0.0)
    assert PacketParser().feed(reply.data)[0].error == 0
    assert chain.receive(ping, now=0.0) == []
    chain.baudrate = 500_000
    assert len(chain.receive(ping, now=0.0)) == 1


def test_read_sees_motion_refreshed_to_now() -> None:
    chain = ServoChain.kinematic([1], position=200)
    chain.receive(encode_instruction(1, Instruction.WRITE, bytes([24, 1])), now=0.0)
    chain.receive(encode_instruction(1, Instruction.WRITE, bytes([30, 0x20, 0x03])), now=0.0)
    (reply,) = chain.receive(encode_instruction(1, Instruction.READ, bytes([36, 2])), now=0.25)
    (status,) = PacketParser().feed(reply.data)
    assert int.from_bytes(status.params, "little") == round(200 + 0.25 * MAX_TICKS_PER_S)


def test_two_frames_in_one_chunk_both_answer() -> None:
    chain = ServoChain.kinematic([1, 2])
    data = encode_instruction(1, Instruction.PING) + encode_instruction(2, Instruction.PING)
    assert [r.servo_id for r in chain.receive(data, now=0.0)] == [1, 2]


class DropOdd:
    def on_reply(
        self, servo: EmulatedServo, frame: Frame, reply: Reply, now: float
    ) -> Reply | None:
        return None if servo.id % 2 else Reply(reply.delay_s + 1.0, reply.data, reply.servo_id)


def test_fault_seam_sees_every_reply() -> None:
    chain = ServoChain.kinematic([1, 2])
    chain.faults = DropOdd()
    assert chain.receive(encode_instruction(1, Instruction.PING), now=0.0) == []
    (reply,) = chain.receive(encode_instruction(2, Instruction.PING), now=0.0)
    assert reply.delay_s == pytest.approx(1.0005)


def test_parse_ids() -> None:
    assert parse_ids("1-3, 7,2") == [1, 2, 3, 7]
    assert parse_ids("0-253") == list(range(254))
    for bad in ("", "a", "5-2", "1-254", "-1"):
        with pytest.raises(ValueError):
            parse_ids(bad)


HOT = 90
"""Present Temperature above the 70 °C default limit: Overheating."""

_REQUESTS = {
    "ping": (Instruction.PING, b""),
    "read": (Instruction.READ, bytes((36, 2))),
    "write goal": (Instruction.WRITE, bytes((30, 0x20, 0x01))),
    "write id": (Instruction.WRITE, bytes((3, 9))),
}


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(sorted(_REQUESTS)), st.sampled_from([1, 2, 3]), st.data())
def test_a_corrupt_instruction_packet_changes_nothing_and_is_answered_as_one(
    request: str, target: int, data: st.DataObject
) -> None:
    """One bit flipped anywhere past the header of an instruction packet, through
    ``ServoChain.receive``: no servo applies anything; the servo the (flipped) id names, if
    it is on the chain, answers with the Checksum error and no data; a flip in LEN leaves a
    partial packet (dropped after the inter-byte timeout) or a short frame failing its
    checksum; either way the next packet is answered as usual."""
    chain = ServoChain.kinematic([1, 2, 3])
    before = [bytes(servo.memory) for servo in chain.servos]
    instruction, params = _REQUESTS[request]
    packet = bytearray(encode_instruction(target, instruction, params))
    at = data.draw(st.integers(2, len(packet) - 1), label="byte")
    packet[at] ^= 1 << data.draw(st.integers(0, 7), label="bit")
    replies = chain.receive(bytes(packet), now=0.001)
    assert [bytes(servo.memory) for servo in chain.servos] == before
    status = [p for r in replies for p in PacketParser().feed(r.data)]
    if at == 3:  # LEN: a longer frame is not complete yet; a shorter one fails its checksum
        assert [(p.servo_id, p.error, p.params) for p in status] in (
            [], [(target, ErrorFlag.CHECKSUM, b"")])
    elif packet[2] in chain.ids:
        assert [(p.servo_id, p.error, p.params) for p in status] == [
            (packet[2], ErrorFlag.CHECKSUM, b"")
        ]
    else:
        assert status == []
    (reply,) = chain.receive(encode_instruction(target, Instruction.READ, bytes((3, 1))), 1.0)
    (answer,) = PacketParser().feed(reply.data)
    assert (answer.servo_id, answer.error, answer.params) == (target, 0, bytes((target,)))


# -- a READ: the one-servo answer (EmulatedServo.read_status) against handle() ----------

READ = int(Instruction.READ)


class PassThrough:
    """Faults that change nothing: a chain with them takes the general path."""

    def on_reply(self, servo: EmulatedServo, frame: Frame, reply: Reply, now: float) -> Reply:
        return reply


def _servo_pair(
    level: int, alarm: int, temperature: int, voltage: int, shutdown: int, in_file: bool
) -> tuple[EmulatedServo, EmulatedServo]:
    """Two servos in the same state, each in a register file (a memoryview row) or alone."""
    servos = EmulatedServo(7), EmulatedServo(7)
    for servo in servos:
        servo.set("STATUS_RETURN_LEVEL", level)
        servo.set("SHUTDOWN", shutdown)
        servo.set("TORQUE_ENABLE", 1)
        servo.set_alarm(alarm)
        servo.check_alarms()
        if in_file:
            RegisterFile([servo])
        servo.set("PRESENT_TEMPERATURE", temperature)  # stale: judged at the next frame
        servo.set("PRESENT_VOLTAGE", voltage)
    return servos


@settings(max_examples=300, deadline=None)
@given(
    st.integers(0, 60), st.integers(0, 60), st.integers(0, 2),
    st.sampled_from([0, int(ErrorFlag.OVERLOAD), int(ErrorFlag.OVERHEATING)]),
    st.sampled_from([40, 70, 71, HOT, 255]), st.sampled_from([40, 59, 120, 161, 200]),
    st.integers(0, 127), st.booleans(),
)
def test_read_status_is_what_handle_answers(
    address: int, count: int, level: int, alarm: int, temperature: int, voltage: int,
    shutdown: int, in_file: bool,
) -> None:
    """Any address and count (past the table too, count 0), any return level, hardware
    alarms, temperature and voltage out of their limits judged at the READ itself (a
    shutdown zeroing Torque Limit after the bytes were read, as handle() reads them): the
    same reply bytes, the same memory and error state after."""
    fast, slow = _servo_pair(level, alarm, temperature, voltage, shutdown, in_file)
    reply = fast.read_status(address, count)
    expected = slow.handle(Frame(7, READ, bytes((address, count))), 0.0)
    assert reply == expected
    assert bytes(fast.memory) == bytes(slow.memory)
    assert fast.error_state() == slow.error_state()


def test_a_read_of_torque_limit_carries_it_from_before_the_shutdown() -> None:
    """The order that matters: the bytes are read, then the alarm is judged (Torque Limit
    zeroed), then the reply carries the Overheating bit next to the old Torque Limit."""
    servo, _ = _servo_pair(1, 0, HOT, 120, int(ErrorFlag.OVERHEATING), True)
    before = servo.get("TORQUE_LIMIT")
    reply = servo.read_status(34, 2)
    assert reply is not None
    assert reply[4] & ErrorFlag.OVERHEATING
    assert reply[5] | reply[6] << 8 == before > 0
    assert servo.get("TORQUE_LIMIT") == 0


def _twins() -> tuple[object, object]:
    from hexa.config.robot import RobotDescription
    from hexa.sim.twin import Twin

    robot = RobotDescription()
    return Twin(robot), Twin(robot)


def _read(servo_id: int, address: int, count: int) -> bytes:
    return encode_instruction(servo_id, READ, bytes((address, count)))


@settings(max_examples=6, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([0, 1, 2, 5, 7, 12, 18, 19, BROADCAST_ID]),
                          st.sampled_from([(36, 2), (36, 8), (0, 50), (43, 1), (46, 1),
                                           (40, 20), (36, 0)]),
                          st.sampled_from([0.0, 0.001, 0.004, 0.009]),
                          st.integers(-60, 60)),
                min_size=4, max_size=16))
def test_the_twin_answers_a_read_as_its_general_path(
    steps: list[tuple[int, tuple[int, int], float, int]],
) -> None:
    """Two twins, one with pass-through faults (so every frame takes the general path):
    reads of every kind (Present Position, whole rows, past the table, count 0, nobody's
    id, broadcast) at instants a physics step apart or not, between goal writes that set
    the legs moving and servos overheating: the same replies, memories and physics. (A
    READ of Present Position alone brings only that word up to date on the fast path: the
    other present registers — speed, load, Moving — may lag until a frame asks for them,
    so they are compared by asking: every servo's whole table read at the end.)"""
    from hexa.sim.twin import Twin

    fast, slow = _twins()
    assert isinstance(fast, Twin) and isinstance(slow, Twin)
    slow.chain.faults = PassThrough()
    now = 0.0
    for k, (servo_id, (address, count), dt, offset) in enumerate(steps):
        now += dt
        if k % 3 == 0:  # a goal written to one servo, the servo heated or cooled
            target = fast.servos[k % 18].id
            for twin in (fast, slow):
                servo = twin.servo(target)
                goal = servo.get("GOAL_POSITION") + offset
                write = encode_instruction(target, Instruction.WRITE,
                                           bytes((30,)) + goal.to_bytes(2, "little"))
                twin.chain.receive(write, now)
                twin.world.bank.temperature[k % 18] = HOT if offset > 30 else 40.0
                twin.world.bank.thermal_epoch += 1
        packet = _read(servo_id, address, count)
        assert fast.chain.receive(packet, now) == slow.chain.receive(packet, now)
        for a, b in zip(fast.servos, slow.servos, strict=True):
            assert _shown(a.memory) == _shown(b.memory), a.id
    for a, b in zip(fast.servos, slow.servos, strict=True):
        whole = _read(a.id, 0, 50)
        assert fast.chain.receive(whole, now) == slow.chain.receive(whole, now)
        assert bytes(a.memory) == bytes(b.memory), a.id
    assert fast.world.data.qpos.tobytes() == slow.world.data.qpos.tobytes()


def _shown(memory: bytearray | memoryview) -> bytes:
    """A servo's memory less Present Speed, Load (38–41) and Moving (46): after a READ of
    Present Position alone, brought up to date only when asked for."""
    whole = bytes(memory)
    return whole[:38] + whole[42:46] + whole[47:]


def test_the_fast_read_is_taken_on_the_twin_and_not_with_faults() -> None:
    """The fast path is the one that ran (no Frame built): a chain whose servos are asked to
    handle() a frame would fail here."""
    from hexa.sim.twin import Twin

    twin, _ = _twins()
    assert isinstance(twin, Twin)

    def refuse(frame: Frame, now: float) -> bytes | None:
        raise AssertionError("general path")

    servo = twin.servo(5)
    servo.handle = refuse  # type: ignore[method-assign, assignment]
    (reply,) = twin.chain.receive(_read(5, 36, 2), 0.003)
    assert reply.servo_id == 5 and reply.data[5] | reply.data[6] << 8 == servo.get(
        "PRESENT_POSITION")
    twin.chain.faults = PassThrough()
    try:
        twin.chain.receive(_read(5, 36, 2), 0.004)
    except AssertionError as exc:
        assert str(exc) == "general path"
    else:
        raise AssertionError("the chain with faults did not take the general path")


def test_a_kinematic_chain_takes_the_general_path() -> None:
    chain = ServoChain.kinematic([1, 2])
    (reply,) = chain.receive(_read(2, 36, 2), 0.0)
    assert reply == Reply(chain.servo(2).return_delay_s, reply.data, 2)
    assert reply.data[5] | reply.data[6] << 8 == 512


def _ties(scale: float) -> list[float]:
    """Values whose word-scale image ``value * scale`` is exactly k + 1/2 (round-half-even
    and round-half-up differ on them), of either sign."""
    ties = []
    for k in range(0, 1100, 7):
        for sign in (1.0, -1.0):
            value = sign * (k + 0.5) / scale
            if abs(value * scale) % 1.0 == 0.5:
                ties.append(value)
    return ties


SPEED_TIES = _ties(1.0 / SPEED_UNIT_TICKS)
assert len(SPEED_TIES) > 20
words = st.one_of(st.floats(-3000, 3000, allow_nan=False), st.sampled_from(SPEED_TIES),
                  st.sampled_from([0.0, -0.0, 0.5, -0.5, 1.5, 1022.5, 1023.5, -1023.5, 1e9]))
duties = st.one_of(st.floats(-2, 2), st.sampled_from(_ties(FULL_SCALE)))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(words, words, duties, st.sampled_from([0.0, 0.3, 1.0]),
                          st.booleans(), st.booleans()),
                min_size=4, max_size=4))
def test_status_words_and_moving_one_are_the_block_and_moving_rows(
    rows: list[tuple[float, float, float, float, bool, bool]],
) -> None:
    """AX12Bank.status_words (written out with conditional expressions) and moving_one of
    each servo against status_block's row and moving()'s element: the same words for
    negative, huge, -0.0 and .5-tie values (of position, speed, load: duties undriven),
    duties and loads past full scale."""
    bank = AX12Bank(4, 0.0025)
    position = np.array([r[0] for r in rows])
    speed = np.array([r[1] for r in rows])
    bank.duty[:] = [r[2] for r in rows]
    bank._driven[:] = [r[3] for r in rows]
    bank.enabled[:] = [r[4] for r in rows]
    bank.goal[:] = [1.0 if r[5] else 0.0 for r in rows]
    block = bank.status_block(position, speed).copy()
    moving = bank.moving(speed).copy()
    for i in range(4):
        words = bank.status_words(i, float(position[i]), float(speed[i]))
        assert words == tuple(block[i, :6].view("<u2").tolist()), i
        assert all(w & ~DIRECTION_BIT <= 1023 for w in words)
        assert bank.moving_one(i, float(speed[i])) == bool(moving[i])


def test_servo_state_is_the_element_of_positions_and_speeds() -> None:
    from hexa.sim.twin import Twin

    twin, _ = _twins()
    assert isinstance(twin, Twin)
    world = twin.world
    world.data.qvel[:] = np.linspace(-2.0, 2.0, world.model.nv)
    world.data.qpos[7:] += np.linspace(-0.3, 0.3, world.model.nq - 7)
    positions, speeds = world.positions(), world.speeds()
    for i in range(18):
        assert world.servo_state(i) == (positions[i], speeds[i])


def test_refresh_servo_steps_the_world_as_advance_to_would() -> None:
    """refresh_servo skips advance_to when it would not step (its own test, inline): at
    instants on, just before and just after step boundaries the world ends on the same step
    and the servo's row holds the same bytes as after advance_to itself."""
    from hexa.sim.twin import Twin

    fast, slow = _twins()
    assert isinstance(fast, Twin) and isinstance(slow, Twin)
    dt = fast.world.dt
    instants = sorted({k * dt + e for k in range(1, 30) for e in (-1e-12, 0.0, 1e-12, 3e-10)})
    for k, t in enumerate(instants):
        sf, ss = fast.servos[k % 18], slow.servos[k % 18]
        fast.shaft.refresh_servo(sf, t)
        slow.world.advance_to(t)
        slow.shaft.refresh_servo(ss, t)
        assert fast.world.steps == slow.world.steps, t
        assert bytes(sf.memory) == bytes(ss.memory), t


def test_a_row_is_written_once_a_physics_step() -> None:
    """Two READs of one servo within a physics step see the row the first one wrote (as
    the real servo's registers between two samples); the next step writes it anew."""
    from hexa.sim.twin import Twin

    twin, _ = _twins()
    assert isinstance(twin, Twin)
    servo, dt = twin.servos[3], twin.world.dt
    twin.shaft.refresh_servo(servo, 1.5 * dt)
    before = bytes(servo.memory[36:47])
    twin.world.bank.setpoint[3] += 40.0  # Moving would read 1 now
    twin.world.bank.enabled[3] = True
    twin.shaft.refresh_servo(servo, 1.6 * dt)  # same step
    assert bytes(servo.memory[36:47]) == before
    assert before[46 - 36] == 0
    twin.shaft.refresh_servo(servo, 2.5 * dt)  # the next step
    assert servo.memory[46] == 1


def test_shared_ids_and_a_servo_off_the_shaft_take_the_general_path() -> None:
    """Two servos answering to one id both reply (the general path: a collision on the
    line), and a servo no shaft moves is not refreshed as the twin's: the same replies and
    memories as a chain that takes the general path for every frame."""
    from hexa.sim.twin import Twin

    fast, slow = _twins()
    assert isinstance(fast, Twin) and isinstance(slow, Twin)
    slow.chain.faults = PassThrough()
    for twin in (fast, slow):
        for k, servo in enumerate(twin.servos):  # every leg moving
            servo.set("GOAL_POSITION", servo.get("GOAL_POSITION") + (25 if k % 2 else -25))
            twin.shaft.on_write(servo, 30, 2, 0.0)
        twin.servos[1].set("ID", twin.servos[0].id)  # two servos with the first one's id
        twin.servos[5].shaft = None
    shared, loose = fast.servos[0].id, fast.servos[5].id
    for k, servo_id in enumerate((shared, loose, shared, loose)):
        now = 0.003 * (k + 1)
        replies = fast.chain.receive(_read(servo_id, 36, 8), now)
        assert replies == slow.chain.receive(_read(servo_id, 36, 8), now)
        assert len(replies) == (2 if servo_id == shared else 1)
        for a, b in zip(fast.servos, slow.servos, strict=True):
            assert bytes(a.memory) == bytes(b.memory), a.id


def test_a_reply_due_now_lands_in_a_read_with_no_time_left() -> None:
    """LoopbackTransport.read lands what has arrived before it looks at its deadline (its
    test of the first arrival, inline): without wire timing a reply is due the instant of
    its request, and a read whose deadline is that instant gets it."""
    import asyncio

    from hexa.sim.virtual_time import run_virtual
    from hexa.transports.loopback import LoopbackTransport

    async def main() -> bytes:
        chain = ServoChain.kinematic([4])
        async with LoopbackTransport(chain, wire_timing=False) as transport:
            transport.write(_read(4, 36, 2))
            return await transport.read(asyncio.get_running_loop().time())

    reply = run_virtual(main())
    assert reply[:5] == b"\xff\xff\x04\x04\x00" and reply[5] | reply[6] << 8 == 512


# -- a SYNC WRITE of set points: register file and bank rows against each servo --------

IDS = [1, 2, 3, 4, 5, 6]
HOT = 90
"""Present Temperature above the 70 °C default limit: Overheating."""


def _packet(length: int, slices: list[tuple[int, int, int]], address: int = 30) -> bytes:
    params = bytearray((address, length))
    for servo_id, goal, speed in slices:
        params.append(servo_id)
        params += (goal.to_bytes(2, "little") + speed.to_bytes(2, "little"))[:length]
    return encode_instruction(BROADCAST_ID, Instruction.SYNC_WRITE, bytes(params))


def _setup(chain: ServoChain, variant: int) -> None:
    """Angle limits, wheel mode, Moving Speed, torque and shutdown settings to run into,
    written as a master writes them (the servos' shaft model is told)."""
    writes = [(i, "TORQUE_ENABLE", 1) for i in IDS]
    writes += [(3, "CW_ANGLE_LIMIT", 200), (3, "CCW_ANGLE_LIMIT", 800)]
    if variant & 1:
        writes += [(5, "CW_ANGLE_LIMIT", 0), (5, "CCW_ANGLE_LIMIT", 0)]  # wheel mode
    if variant & 2:
        writes.append((2, "MOVING_SPEED", 100))  # profiled set point
    if variant & 4:
        writes.append((4, "TORQUE_LIMIT", 0))
    for servo_id, name, value in writes:
        reg = AX12A[name]
        params = bytes((reg.address,)) + value.to_bytes(reg.size, "little")
        chain.receive(encode_instruction(servo_id, Instruction.WRITE, params), 0.0)


def _pair(variant: int) -> tuple[ServoChain, ServoChain]:
    chains = dynamic_chain(IDS), dynamic_chain(IDS)
    for chain in chains:
        _setup(chain, variant)
    return chains


def _by_hand(chain: ServoChain, packet: bytes, now: float) -> None:
    """The general semantics: the model advances, then every servo handles the frame alone
    (check, store, tell its shaft, judge its alarms)."""
    shaft = chain.servo(1).shaft
    assert isinstance(shaft, DynamicShaft)
    shaft.advance(now)
    frames = InstructionParser().feed(packet)
    for servo in chain.servos:
        for frame in frames:
            assert servo.handle(frame, now) is None


def _assert_same(fast: ServoChain, slow: ServoChain) -> None:
    for a, b in zip(fast.servos, slow.servos, strict=True):
        assert bytes(a.memory) == bytes(b.memory), a.id


ids = st.sampled_from([*IDS, 7, 200])
word = st.one_of(st.integers(0, 1023), st.integers(1024, 2100), st.sampled_from([0, 200, 800]))
slices = st.lists(st.tuples(ids, word, word), min_size=1, max_size=9)
step = st.tuples(st.sampled_from([2, 4]), slices, st.sets(st.sampled_from(IDS), max_size=2))


@settings(max_examples=120, deadline=None)
@given(st.integers(0, 7), st.lists(step, min_size=1, max_size=4))
def test_fast_sync_writes_do_what_each_servo_would(
    variant: int, steps: list[tuple[int, list[tuple[int, int, int]], set[int]]]
) -> None:
    """Out-of-range goals, wheel mode, repeated and unknown ids, 4-byte slices, a profiled
    servo, torque off and servos that overheat between writes (Shutdown zeroes Torque Limit):
    memory, and the motion that follows, are the same to the bit."""
    fast, slow = _pair(variant)
    now = 0.0
    for length, parts, heat in steps:
        now += 0.004
        for chain in (fast, slow):
            for servo_id in heat:  # a hot winding, as a shaft model would report it
                chain.servo(servo_id).set("PRESENT_TEMPERATURE", HOT)
        packet = _packet(length, parts)
        assert fast.receive(packet, now) == []
        _by_hand(slow, packet, now)
        _assert_same(fast, slow)
    for later in (0.05, 0.3):  # the motion that follows, read back as a master reads it
        for chain in (fast, slow):
            chain.servo(1).shaft.refresh(now + later)  # type: ignore[union-attr]
        _assert_same(fast, slow)


def test_an_overheated_servo_is_shut_down_by_the_next_sync_write() -> None:
    """The sweep of alarms is skipped only while nothing changed: a servo that overheated
    since the last SYNC WRITE loses its torque at the next one, as servo by servo."""
    fast, slow = _pair(0)
    packet = _packet(2, [(i, 500, 0) for i in IDS])
    for chain in (fast, slow):
        chain.servo(2).set("SHUTDOWN", 0x04)  # Overheating
    fast.receive(packet, 0.004)
    _by_hand(slow, packet, 0.004)
    for chain in (fast, slow):
        chain.servo(2).set("PRESENT_TEMPERATURE", HOT)
    fast.receive(packet, 0.008)
    _by_hand(slow, packet, 0.008)
    _assert_same(fast, slow)
    assert fast.servo(2).get("TORQUE_LIMIT") == 0
    assert fast.servo(1).get("TORQUE_LIMIT") > 0


def test_a_state_change_a_model_reports_is_judged_at_the_next_sync_write() -> None:
    """A model that writes Present Temperature into memory and says so (note_state_change);
    the kinematic chain (servo by servo, no register file) skips sweeps the same way."""
    chain = ServoChain.kinematic(IDS)
    servo = chain.servo(3)
    servo.set("SHUTDOWN", 0x04)
    packet = _packet(2, [(3, 600, 0)])
    chain.receive(packet, 0.004)
    servo.memory[43] = HOT
    chain.receive(packet, 0.008)
    assert servo.get("TORQUE_LIMIT") > 0  # not told: its stale flag was never raised
    servo.note_state_change()
    chain.receive(packet, 0.012)
    assert servo.get("TORQUE_LIMIT") == 0


@settings(max_examples=150, deadline=None)
@given(st.sampled_from([2, 4]), st.lists(st.tuples(ids, word, word), min_size=1, max_size=9))
def test_the_word_store_is_the_byte_store(
    length: int, parts: list[tuple[int, int, int]]
) -> None:
    """RegisterFile.store_goals through 16-bit words and byte by byte (the fallback for a
    host whose words are not little-endian) store and return the same."""
    files = []
    for _ in range(2):
        servos = [EmulatedServo(i) for i in IDS]
        servos[2].set("CW_ANGLE_LIMIT", 200)
        servos[2].set("CCW_ANGLE_LIMIT", 800)
        servos[4].set("CW_ANGLE_LIMIT", 0)
        servos[4].set("CCW_ANGLE_LIMIT", 0)
        files.append(RegisterFile(servos))
    words, by_bytes = files
    by_bytes.words = None
    row_of_id = [-1] * 256
    for row, servo_id in enumerate(IDS):
        row_of_id[servo_id] = row
    params = _packet(length, parts)[5:-1]
    assert words.store_goals(params, length, row_of_id) == by_bytes.store_goals(
        params, length, row_of_id)
    assert words.buffer == by_bytes.buffer


frame_bytes = st.one_of(
    st.builds(lambda n, p: encode_instruction(n, 3, p), st.integers(0, 254),
              st.binary(min_size=0, max_size=8)),
    st.binary(min_size=0, max_size=14),
)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(frame_bytes, st.booleans()), min_size=1, max_size=5))
def test_whole_leaves_the_parser_as_feed_does(chunks: list[tuple[bytes, bool]]) -> None:
    """InstructionParser.whole: True exactly when feed() would return that one valid frame,
    with the parser left in the same state; False with nothing changed otherwise."""
    quick, plain = InstructionParser(), InstructionParser()
    now = 0.0
    for data, corrupt in chunks:
        if corrupt and data:
            data = data[:-1] + bytes([data[-1] ^ 0x5A])
        now += 0.05
        expected = plain.feed(data, now)
        before = (len(quick), quick.bad_checksums, quick.discarded)
        if quick.whole(data, now):
            assert len(expected) == 1 and expected[0].valid
            frame = expected[0]
            assert (frame.servo_id, frame.instruction, frame.params) == (
                data[2], data[4], data[5:-1])
        else:
            assert (len(quick), quick.bad_checksums, quick.discarded) == before
            assert quick.feed(data, now) == expected
        assert (len(quick), quick.bad_checksums, quick.discarded) == (
            len(plain), plain.bad_checksums, plain.discarded)
    tail = encode_instruction(1, 3, b"\x1e\x00\x02")  # what both make of what comes next
    assert quick.feed(tail, now + 0.001) == plain.feed(tail, now + 0.001)


limit = st.integers(0, 1023)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(limit, limit), min_size=3, max_size=3),
       st.lists(st.tuples(st.integers(0, 2), st.integers(0, 1023)), min_size=1, max_size=6))
def test_the_banks_batch_load_is_one_write_after_another(
    limits: list[tuple[int, int]], writes: list[tuple[int, int]]
) -> None:
    """AX12Bank.load_goals clamps to the limits it holds (even CW > CCW, or limits the
    memory no longer has) exactly as on_write's _load_motion does, servo by servo."""
    banks, memories = [], []
    for _ in range(2):
        servos = [EmulatedServo(i + 1) for i in range(3)]
        bank = AX12Bank(3, 0.001)
        for i, (servo, (cw, ccw)) in enumerate(zip(servos, limits, strict=True)):
            servo.set("CW_ANGLE_LIMIT", cw)
            servo.set("CCW_ANGLE_LIMIT", max(ccw, 1) if cw == 0 else ccw)  # not wheel mode
            bank.load(i, servo.memory)
        banks.append(bank)
        memories.append([s.memory for s in servos])
    batch, single = banks
    for row, goal in writes:
        for memory in memories:
            memory[row][30:32] = goal.to_bytes(2, "little")
        assert batch.load_goals([row], [goal], [0])
        single.on_write(row, memories[1][row], 30, 2)
        assert batch.goal.tobytes() == single.goal.tobytes()
        assert batch.setpoint.tobytes() == single.setpoint.tobytes()


@settings(max_examples=8, deadline=None)
@given(st.lists(st.lists(st.tuples(st.integers(0, 19), st.integers(-40, 40), word),
                         min_size=1, max_size=8), min_size=1, max_size=4),
       st.sampled_from([2, 4]))
def test_the_twin_takes_a_sync_write_as_its_servos_would(
    writes: list[list[tuple[int, int, int]]], length: int
) -> None:
    """TwinShaft's rows path (advance, register file, bank rows) against every servo
    handling the frame and telling the twin on_write by on_write: same memory, same bank,
    same physics afterwards. Ids 0 and 19 are nobody; offsets move goals off the stance,
    some past the angle limits set on one servo."""
    from hexa.config.robot import RobotDescription
    from hexa.sim.twin import Twin

    robot = RobotDescription()
    twins = Twin(robot), Twin(robot)
    for twin in twins:
        for name, value in (("CW_ANGLE_LIMIT", 400), ("CCW_ANGLE_LIMIT", 620)):
            params = bytes((AX12A[name].address,)) + value.to_bytes(2, "little")
            twin.chain.receive(encode_instruction(7, Instruction.WRITE, params), 0.0)
    fast, slow = twins
    now = 0.0
    for parts in writes:
        now += 0.004
        stance = {s.id: s.get("GOAL_POSITION") for s in fast.servos}
        slices = [(i, stance.get(i, 512) + offset, speed) for i, offset, speed in parts]
        packet = _packet(length, slices)
        assert fast.chain.receive(packet, now) == []
        slow.shaft.advance(now)
        for frame in InstructionParser().feed(packet):
            for servo in slow.servos:
                assert servo.handle(frame, now) is None
        for a, b in zip(fast.servos, slow.servos, strict=True):
            assert bytes(a.memory) == bytes(b.memory), a.id
    for twin in twins:
        twin.shaft.refresh(now + 0.02)
    assert fast.world.data.qpos.tobytes() == slow.world.data.qpos.tobytes()
    for a, b in zip(fast.servos, slow.servos, strict=True):
        assert bytes(a.memory) == bytes(b.memory), a.id


@settings(max_examples=100, deadline=None)
@given(st.lists(st.one_of(st.floats(-20, 300), st.sampled_from([0.5, 37.5, 38.5, 70.0, 255.5])),
                min_size=6, max_size=6))
def test_publish_state_writes_the_temperature_publish_writes(temps: list[float]) -> None:
    """The SYNC WRITE's temperature-only publish (clipped against arrays) and the full one
    (the bank's status block) put the same Present Temperature bytes and alarms in memory."""
    from hexa.emulator.dynamics import StatusPublisher

    publishers = []
    for _ in range(2):
        servos = [EmulatedServo(i) for i in IDS]
        bank = AX12Bank(len(IDS), 0.001)
        bank.temperature[:] = temps
        bank.thermal_epoch += 1
        publishers.append(StatusPublisher(servos, bank))
    quick, full = publishers
    quick.publish_state()
    n = len(IDS)
    full.publish(np.full(n, 512.0), np.zeros(n))
    for a, b in zip(quick.servos, full.servos, strict=True):
        assert a.memory[43] == b.memory[43]
        assert a.error_state() == b.error_state()
