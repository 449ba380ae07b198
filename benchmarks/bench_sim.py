"""Real-time factor of the twin: simulated seconds per wall second, on one core.

Scenarios, each for ``--seconds`` of simulated time:

* ``physics``  — the World alone (MuJoCo + servo law + IMU), standing, no bus;
* ``standing`` — the 4 ms control loop of the paper's t_con: one SYNC WRITE of 18 goals and
  3 femur READs per period, through Bus → LoopbackTransport → ServoChain → TwinShaft, in
  virtual time, goals held at the stance;
* ``stepping`` — the same loop with the tripod groups lifting their feet in turn;
* ``bus-only`` — the same loop against a KinematicShaft chain (no physics): the cost of the
  bus, the loop and the emulator alone, for comparison.

Each line gives the real-time factor over wall time and over this process's CPU time (one
core; the fairer figure on a shared machine). ``--physics-dt 0.0025`` runs the twin at the
coarser step the config allows. ``--walk GAIT`` instead walks the twin through the whole
runtime (what ``hexa bench sim --gait GAIT`` does), at ``--physics-dt`` if given.

Usage: ``.venv/bin/python benchmarks/bench_sim.py [--seconds 5] [--physics-dt S] [--profile]
[--walk tripod|adaptive]``.
"""

from __future__ import annotations

import argparse
import cProfile
import math
import pstats
import time

from hexa import clock
from hexa.bench import bench_sim
from hexa.bus import Bus
from hexa.config.robot import RobotDescription
from hexa.config.sim import SimConfig
from hexa.emulator.chain import ServoChain
from hexa.sim.twin import Twin
from hexa.sim.virtual_time import run_virtual
from hexa.sim.world import World
from hexa.transports.base import Transport
from hexa.transports.loopback import LoopbackTransport

T_CON = 0.004
ROBOT = RobotDescription()
TRIPODS = (("lf", "rm", "lr"), ("rf", "lm", "rr"))


def _goals(stance: dict[int, int], t: float, stepping: bool) -> dict[int, int]:
    goals = dict(stance)
    if stepping:
        phase = math.sin(math.tau * t)  # one gait cycle a second
        for group, sign in zip(TRIPODS, (1, -1), strict=True):
            lift = max(0.0, sign * phase) * 60
            for name in group:
                femur = ROBOT.leg(name).femur
                goals[femur.id] = round(stance[femur.id] + femur.direction * lift)
    return goals


async def _control_loop(transport: Transport, stance: dict[int, int], seconds: float,
                        stepping: bool) -> None:
    reads = [ROBOT.leg(n).femur.id for n in TRIPODS[0]]
    async with Bus(transport) as bus:
        ticker = clock.Ticker(T_CON)
        while clock.now() < seconds:
            await bus.sync_write("GOAL_POSITION", _goals(stance, clock.now(), stepping))
            for sid in reads:
                await bus.read(sid, "PRESENT_POSITION")
            await ticker.tick()


def bench(
    name: str, seconds: float, sim: SimConfig | None = None
) -> tuple[float, float, float]:
    """(simulated seconds, wall seconds, CPU seconds) of one scenario, set-up excluded."""
    if name == "physics":
        world = World(ROBOT, sim)
        world.hold(world.stance_ticks)
        start, cpu = clock.wall(), time.process_time()
        world.advance_to(seconds)
        return seconds, clock.wall() - start, time.process_time() - cpu
    if name == "bus-only":
        chain = ServoChain.kinematic(ROBOT.servo_ids)
        stance = dict.fromkeys(ROBOT.servo_ids, 512)
        start, cpu = clock.wall(), time.process_time()
        run_virtual(_control_loop(LoopbackTransport(chain), stance, seconds, False))
        return seconds, clock.wall() - start, time.process_time() - cpu
    twin = Twin(ROBOT, sim)
    stance = {sid: round(t) for sid, t in zip(ROBOT.servo_ids, twin.world.stance_ticks,
                                              strict=True)}
    start, cpu = clock.wall(), time.process_time()
    run_virtual(_control_loop(twin.transport(), stance, seconds, name == "stepping"),
                advance=twin.advance)
    elapsed, cpu = clock.wall() - start, time.process_time() - cpu
    if twin.world.fell:
        print(f"  warning: the robot fell during {name}")
    return seconds, elapsed, cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated seconds each")
    parser.add_argument("--profile", action="store_true", help="cProfile the stepping run")
    parser.add_argument("--only", choices=("physics", "standing", "stepping", "bus-only"))
    parser.add_argument("--physics-dt", type=float, default=None, help="MuJoCo step [s]")
    parser.add_argument("--walk", metavar="GAIT", help="walk the twin with GAIT instead")
    args = parser.parse_args()
    if args.walk:
        f = bench_sim(args.walk, seconds=args.seconds, physics_dt=args.physics_dt)
        print(f"walk {args.walk}, physics_dt {args.physics_dt or 'config'}: {f['sim_s']:.1f} s "
              f"simulated in {f['wall_s']:.2f} s wall ({f['cpu_s']:.2f} s CPU) -> RTF "
              f"{f['rtf']:.1f}x wall, {f['rtf_cpu']:.1f}x CPU, fell {f['fell']}")
        return
    sim = SimConfig(physics_dt=args.physics_dt) if args.physics_dt else SimConfig()
    names = [args.only] if args.only else ["physics", "standing", "stepping", "bus-only"]
    print(f"t_con {T_CON * 1e3:.0f} ms, SYNC WRITE of 18 goals + 3 READs per period, "
          f"physics_dt {sim.physics_dt * 1e3:g} ms")
    for name in names:
        sim_s, wall_s, cpu_s = bench(name, args.seconds, sim)
        print(f"{name:>9}: {sim_s:.1f} s simulated in {wall_s:.2f} s wall ({cpu_s:.2f} s CPU)"
              f" -> RTF {sim_s / wall_s:.1f}x wall, {sim_s / cpu_s:.1f}x CPU")
    if args.profile:
        profiler = cProfile.Profile()
        profiler.enable()
        bench("stepping", min(args.seconds, 2.0))
        profiler.disable()
        pstats.Stats(profiler).sort_stats("tottime").print_stats(20)


if __name__ == "__main__":
    main()
