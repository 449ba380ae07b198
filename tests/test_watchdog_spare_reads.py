"""The safety watchdog's liveness READs are spare reads: made where a tick has room, so they never
stretch t_con, and a servo left unread too long is read anyway (a silent one ending the walk:
tests/test_reliability_run.py). On the virtual-time loop (wire-timed loopback): no timing flakes."""

from __future__ import annotations

from hexa.bus import Bus
from hexa.config.robot import RobotDescription
from hexa.emulator import ServoChain
from hexa.runtime.control_loop import ControlLoop, Tick
from hexa.runtime.joints import JointTable
from hexa.runtime.safety import OVERDUE_S, Watchdog
from hexa.sim.virtual_time import run_virtual
from hexa.transports.loopback import LoopbackTransport

ROBOT = RobotDescription()
FEMURS = [2, 5, 8]


def _chain() -> ServoChain:
    chain = ServoChain.kinematic(ROBOT.servo_ids)
    for servo in chain.servos:
        servo.set("TORQUE_ENABLE", 1)
    return chain


async def _swing_down(loop: ControlLoop, ticks: list[Tick], n: int) -> None:
    """A tripod's swing-down: three femurs read every tick."""
    for _ in range(n):
        ticks.append(await loop.next_tick(read=FEMURS))


def test_a_full_tick_leaves_the_liveness_reads_out_until_a_servo_is_overdue() -> None:
    # 2.5 ms: three femur READs (1.98 ms) leave no room for a fourth 0.66 ms READ
    period = 0.0025

    async def main() -> tuple[list[Tick], int]:
        joints = JointTable(ROBOT)
        async with Bus(LoopbackTransport(_chain())) as bus, \
                ControlLoop(bus, joints, period) as loop, \
                Watchdog(loop, joints.ids, batch=2, joints=joints):
            ticks: list[Tick] = []
            await _swing_down(loop, ticks, round(2.5 * OVERDUE_S / period))
            return ticks, loop.overruns

    ticks, overruns = run_virtual(main())
    extra = [t for t in ticks if set(t.positions) - set(FEMURS)]
    seen = {sid for t in ticks for sid in t.positions}
    assert seen == set(ROBOT.servo_ids)  # every servo read, overdue ones forced in
    # forced reads only: about one a tick while servos are overdue, then none for a while
    assert extra and len(extra) <= len(ticks) // 2
    assert overruns <= len(extra)  # a forced READ may overrun its tick; nothing else does
