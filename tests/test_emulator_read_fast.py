"""The chain's fast READ path (whole frame, one servo, the twin's one-servo refresh,
EmulatedServo.read_status) against the general one: the frame decoded and handled by the
servo, as the manual says, after the shaft refreshed."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hexa.emulator.chain import Reply, ServoChain
from hexa.emulator.framing import Frame
from hexa.emulator.registers import RegisterFile
from hexa.emulator.servo import EmulatedServo
from hexa.protocol.errors import ErrorFlag
from hexa.protocol.instructions import Instruction
from hexa.protocol.packet import BROADCAST_ID, encode_instruction
from hexa.servo.ax12 import DIRECTION_BIT, FULL_SCALE, SPEED_UNIT_TICKS, AX12Bank

READ = int(Instruction.READ)
HOT = 90
"""Present Temperature above the 70 °C default limit: Overheating."""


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
    assert fast._shutdown_seen == slow._shutdown_seen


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
    the legs moving and servos overheating: the same replies, memories and physics."""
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
            assert bytes(a.memory) == bytes(b.memory), a.id
    assert fast.world.data.qpos.tobytes() == slow.world.data.qpos.tobytes()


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
