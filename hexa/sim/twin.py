"""The digital twin: the World's physics behind 18 emulated AX-12As on one bus.

:class:`TwinShaft` is the emulator's ``ShaftModel`` over a :class:`~hexa.sim.world.World`:
``refresh(now)`` advances the physics to ``now`` and copies the measured registers into the
servos (``advance(now)``, before a SYNC WRITE, leaves them for later: nobody reads them then);
``on_write`` / ``on_sync_write`` hand changed registers to the servo bank. :class:`Twin`
assembles World, servos and chain, stands the robot in its stance (torque on, settled), and
offers a loopback transport plus the ``advance`` callback for
:class:`~hexa.sim.virtual_time.VirtualTimeLoop`::

    twin = Twin(robot, sim)
    async def main():
        async with Bus(twin.transport()) as bus: ...
    run_virtual(main(), advance=twin.advance)
"""

from __future__ import annotations

import math
import struct
from typing import TYPE_CHECKING

from hexa.config.robot import RobotDescription
from hexa.config.sim import SimConfig
from hexa.emulator.chain import ServoChain
from hexa.emulator.chain2 import Protocol2Chain
from hexa.emulator.dynamics import (
    MOVING_ADDRESS,
    STATUS_START,
    BankSyncWrites,
    StatusPublisher,
)
from hexa.emulator.servo import EmulatedServo
from hexa.emulator.xseries import XSeriesServo
from hexa.errors import ConfigError
from hexa.protocol.control_table import register_from_baud
from hexa.servo.ax12 import AX12Bank
from hexa.sim.terrain import Terrain
from hexa.sim.world import World
from hexa.sim.xshaft import XTwinShaft
from hexa.transports.loopback import LoopbackTransport

if TYPE_CHECKING:
    from hexa.emulator.registers import StoredGoals

_WORDS = struct.Struct("<HHH")
"""Present Position, Speed and Load: three little-endian words from address 36."""
_WORD = struct.Struct("<H")


class TwinShaft(BankSyncWrites):
    """Moves ``servos`` (servo order of ``world``) with the world's physics."""

    def __init__(self, world: World, servos: list[EmulatedServo]) -> None:
        if len(servos) != world.bank.n:
            raise ValueError(f"{len(servos)} servos for a world of {world.bank.n} joints")
        self.world = world
        self.servos = servos
        self._bank = world.bank
        """The world's AX-12A bank (looked up once: :attr:`World.bank` checks its type)."""
        self._index = {id(s): i for i, s in enumerate(servos)}
        self._publisher = StatusPublisher(servos, world.bank)
        self._published = self._judged = -1
        self._fresh_at = [-1] * len(servos)
        """Per row, the physics step at which :meth:`refresh_servo` last wrote its present
        registers."""
        for i, servo in enumerate(servos):
            servo.shaft = self
            world.bank.load(i, servo.memory)
            world.bank.hold(i, float(world.positions()[i]))
        world.update_damping()
        self.publish()

    def publish(self) -> None:
        """Copy present position/speed/load/temperature and Moving into the servos."""
        world = self.world
        self._publisher.publish(world.positions(), world.speeds())
        self._published = self._judged = world.steps

    def refresh(self, now: float) -> None:
        world = self.world
        world.advance_to(now)
        if world.steps != self._published:
            self.publish()

    def _stale_index(self, servo: EmulatedServo, now: float) -> int | None:
        """Step to ``now`` and bring the error state's inputs up to date; ``servo``'s index
        when its present registers are older than this physics step, else ``None`` (not
        the twin's, published with every servo, or refreshed already)."""
        world = self.world
        if world.steps < math.ceil(now / world.dt - 1e-9):  # advance_to's test: it would step
            world.advance_to(now)
        steps = world.steps
        if steps != self._judged:
            self._judge(steps)
        i = self._index.get(id(servo))
        if i is None or steps == self._published or self._fresh_at[i] == steps:
            return None
        return i

    def refresh_servo(self, servo: EmulatedServo, now: float) -> None:
        """:meth:`refresh` for a frame addressed to ``servo`` alone: step to ``now``, bring
        the error state's inputs up to date, and only ``servo``'s present registers (Present
        Position, Speed, Load, Moving) — the others wait until they are asked for."""
        i = self._stale_index(servo, now)
        if i is None:
            return
        self._fresh_at[i] = self.world.steps
        position, speed = self.world.servo_state(i)
        bank = self._bank
        memory = servo.memory
        _WORDS.pack_into(memory, STATUS_START, *bank.status_words(i, position, speed))
        memory[MOVING_ADDRESS] = bank.moving_one(i, speed)

    def refresh_position(self, servo: EmulatedServo, now: float) -> None:
        """:meth:`refresh_servo` for a READ of Present Position alone: only that word is
        written (as :meth:`refresh_servo` writes it); Present Speed, Load and Moving wait,
        like every other register, until a frame asks for them."""
        i = self._stale_index(servo, now)
        if i is None:
            return
        position = self.world.servo_state(i)[0]
        position = 0.0 if position < 0.0 else position  # (AX12Bank.status_words' first word)
        word = round(position)
        _WORD.pack_into(servo.memory, STATUS_START, 1023 if word > 1023 else word)

    def advance(self, now: float) -> None:
        """Step to ``now`` for a SYNC WRITE: only the error state's inputs (temperature,
        Overheating) are brought up to date; the present registers wait for the next
        :meth:`refresh`, i.e. until a servo is asked something."""
        world = self.world
        world.advance_to(now)
        steps = world.steps
        if steps != self._judged:
            self._judge(steps)

    def _judge(self, steps: int) -> None:
        """Bring the error state's inputs (temperature) up to date for physics step ``steps``
        (the publisher skips the work while the bank's thermal epoch has not moved)."""
        self._judged = steps
        publisher = self._publisher
        if publisher.judged != self._bank.thermal_epoch:  # (publish_state's own test)
            publisher.publish_state()

    def on_write(self, servo: EmulatedServo, address: int, length: int, now: float) -> None:
        i = self._index.get(id(servo))
        if i is None:
            return
        bank = self._bank
        if bank.on_write(i, servo.memory, address, length):
            bank.hold(i, float(self.world.positions()[i]))
            self.world.update_damping()

    @property
    def sync_bank(self) -> AX12Bank:
        return self._bank

    def on_sync_write_rows(self, stored: StoredGoals, address: int, length: int,
                           now: float) -> None:
        """:meth:`BankSyncWrites.on_sync_write_rows` without its steps that do nothing here
        (the world needs no bringing to ``now`` first: the chain's ``advance`` did it)."""
        if not self._bank.load_goals(*stored):
            for i in sorted(stored[0]):
                self.on_write(self.servos[i], address, length, now)


def _check_simulated(robot: RobotDescription) -> None:
    """ConfigError (field ``robot.servo``) for a servo model the twin cannot simulate: it
    emulates the AX series on Protocol 1.0 (their compliance law) and Protocol 2.0 models
    (the X-series law)."""
    others = sorted({m.title for m in robot.servo_models().values()
                     if not (m.law == "ax_compliance" or (m.law == "x_pid" and 2 in m.protocols))})
    if others:
        raise ConfigError(
            f"the twin simulates the AX series on Protocol 1.0 and Protocol 2.0 models, not "
            f"the {', '.join(others)}; run this robot on its servos with --port",
            field="robot.servo",
        )


class Twin:
    """World + 18 emulated servos (ids from the description) on one chain at ``baudrate``.

    The robot starts standing: servos at their stance ticks with torque on, the physics settled
    for ``sim.settle_s``, and the clock then reset to 0.
    """

    def __init__(
        self,
        robot: RobotDescription,
        sim: SimConfig | None = None,
        terrain: Terrain | None = None,
        *,
        baudrate: int = 1_000_000,
        torque: bool = True,
    ) -> None:
        self.robot = robot
        _check_simulated(robot)
        self.world = world = World(robot, sim, terrain)
        self.sim = world.sim
        self.chain: ServoChain | Protocol2Chain
        if world.servo_model.law == "x_pid":
            self._x_series(baudrate, torque)
            return
        self.servos: list[EmulatedServo] = []
        for sid, tick in zip(world.rm.servo_ids, world.stance_ticks.tolist(), strict=True):
            servo = EmulatedServo(sid, position=round(tick))
            servo.set("BAUD_RATE", register_from_baud(baudrate))
            servo.set("TORQUE_ENABLE", int(torque))
            self.servos.append(servo)
        self.chain = ServoChain(self.servos, baudrate)
        self.shaft = TwinShaft(world, self.servos)
        world.advance_to(self.sim.settle_s)
        world.reset_clock()
        self.shaft.publish()

    def _x_series(self, baudrate: int, torque: bool) -> None:
        """Protocol 2.0 servos of the robot's model on a Protocol 2.0 line, moved by the
        world's X-series law (:class:`~hexa.sim.xshaft.XTwinShaft`), standing settled."""
        world, model = self.world, self.world.servo_model
        self.x_servos = [
            XSeriesServo(sid, model.table, model.baud_rates, baudrate=baudrate,
                         position=round(tick))
            for sid, tick in zip(world.rm.servo_ids, world.stance_ticks.tolist(), strict=True)
        ]
        for servo in self.x_servos:
            servo.set("TORQUE_ENABLE", int(torque))
        self.chain = Protocol2Chain(self.x_servos, baudrate)
        self.x_shaft = XTwinShaft(world, self.x_servos)
        world.advance_to(self.sim.settle_s)
        world.reset_clock()
        self.x_shaft.publish()

    def servo(self, servo_id: int) -> EmulatedServo:
        """The emulated servo with ``servo_id`` (an AX-series twin's)."""
        chain = self.chain
        if not isinstance(chain, ServoChain):
            raise TypeError("the servos of a Protocol 2.0 twin are XSeriesServo: use chain")
        return chain.servo(servo_id)

    def transport(self, *, wire_timing: bool = True) -> LoopbackTransport:
        """A loopback transport to the twin's chain (wire-timed on the running loop's clock)."""
        return LoopbackTransport(self.chain, wire_timing=wire_timing, port="twin")

    def advance(self, t: float) -> None:
        """Step the physics up to ``t``: the ``advance`` callback of VirtualTimeLoop."""
        self.world.advance_to(t)
