"""The twin through the real protocol path: Bus → LoopbackTransport → chain → TwinShaft → World,
in virtual time; and ``hexa emulate --world`` driven by DynamixelSDK over a pty."""

from __future__ import annotations

import asyncio
import itertools
import os
import signal
import subprocess
import sys
import time
from collections.abc import Coroutine
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import pytest
from hexa_plugins.terrains.rig import RigTerrain

from hexa.bench.emulator import prioritise
from hexa.bus import Bus
from hexa.config.models import HexaConfig
from hexa.config.robot import RobotDescription
from hexa.config.sim import SimConfig, TerrainConfig
from hexa.protocol.control_table import AX12A
from hexa.sim.twin import Twin
from hexa.sim.virtual_time import run_virtual

T = TypeVar("T")
ROBOT = RobotDescription()
ROOT = Path(__file__).resolve().parents[1]
LM_FEMUR = ROBOT.leg("lm").femur.id


def _run(twin: Twin, main: Coroutine[Any, Any, T]) -> T:
    return run_virtual(main, advance=twin.advance)


async def _femur_error(bus: Bus, goal: int, settle: float) -> int:
    await bus.write(LM_FEMUR, "GOAL_POSITION", goal)
    await asyncio.sleep(settle)
    return abs(goal - await bus.read(LM_FEMUR, "PRESENT_POSITION"))


def test_twin_stands_in_stance_with_torque_on() -> None:
    twin = Twin(ROBOT)

    async def main() -> tuple[list[int], list[int]]:
        async with Bus(twin.transport()) as bus:
            positions = [await bus.read(i, "PRESENT_POSITION") for i in ROBOT.servo_ids]
            torque = [await bus.read(i, "TORQUE_ENABLE") for i in ROBOT.servo_ids]
            await asyncio.sleep(2.0)
        return positions, torque

    positions, torque = _run(twin, main())
    assert torque == [1] * 18
    assert np.abs(np.array(positions) - twin.world.stance_ticks).max() <= 8
    assert not twin.world.fell
    assert twin.world.trunk_height() == pytest.approx(ROBOT.stance.height, abs=0.006)


def test_femur_pushed_into_the_ground_reads_an_error_growing_with_the_push() -> None:
    twin = Twin(ROBOT)
    stance = round(twin.world.stance_ticks[LM_FEMUR - 1])

    async def main() -> list[int]:
        async with Bus(twin.transport()) as bus:
            return [await _femur_error(bus, stance - push, 0.5) for push in (0, 8, 16, 24)]

    errors = _run(twin, main())
    assert all(b > a for a, b in itertools.pairwise(errors)), errors
    assert errors[-1] - errors[0] > 10


def test_freely_swinging_leg_tracks_its_set_points_within_a_few_ticks() -> None:
    twin = Twin(ROBOT)
    stance = round(twin.world.stance_ticks[LM_FEMUR - 1])

    async def main() -> list[int]:
        async with Bus(twin.transport()) as bus:
            await _femur_error(bus, stance + 150, 0.5)  # lift the foot clear of the ground
            errors = []
            for k in range(1, 251):  # swing down 100 ticks in 1 s, t_con = 4 ms
                goal = stance + 150 - round(100 * k / 250)
                await bus.write(LM_FEMUR, "GOAL_POSITION", goal)
                errors.append(abs(goal - await bus.read(LM_FEMUR, "PRESENT_POSITION")))
                await asyncio.sleep(0.004)
            return errors

    errors = np.array(_run(twin, main()))[25:]  # after the first 0.1 s of acceleration
    assert errors.max() <= 6
    assert errors.max() - np.median(errors) <= 3  # the paper's threshold: median + 3


def test_rig_femur_is_stopped_by_the_obstacle_at_500_ticks() -> None:
    sim = SimConfig(terrain=TerrainConfig(name="rig"))
    twin = Twin(ROBOT, sim)
    femur = ROBOT.leg("lm").femur.id
    rig = twin.world.terrain
    assert isinstance(rig, RigTerrain)
    coxa, _, tibia = rig.ticks(ROBOT, 700)

    async def main() -> tuple[list[int], int, int]:
        errors = []
        async with Bus(twin.transport()) as bus:
            await bus.sync_write("GOAL_POSITION", {femur - 1: coxa, femur: 700, femur + 1: tibia})
            await asyncio.sleep(1.0)
            for k in range(1, 251):  # 700 → 300 in 1 s at t_con = 4 ms (the paper's Fig. 4)
                goal = round(700 - 400 * k / 250)
                await bus.write(femur, "GOAL_POSITION", goal)
                errors.append(abs(goal - await bus.read(femur, "PRESENT_POSITION")))
                await asyncio.sleep(0.004)
            await asyncio.sleep(0.3)
            position = await bus.read(femur, "PRESENT_POSITION")
            return errors, position, await bus.read(femur, "PRESENT_LOAD")

    errors, position, load = _run(twin, main())
    free = np.array(errors[25:100])  # 0.1–0.4 s: swinging freely
    epsilon = np.median(free) + 3
    strike = next(k for k in range(100, 250) if errors[k] > epsilon)
    assert 0.45 <= (strike + 1) * 0.004 <= 0.65  # set point 500 is reached at 0.5 s
    assert errors[-1] > 150  # the post holds the foot while the set point runs on to 300
    assert 480 <= position <= 505
    assert load & 0x3FF > 500  # pressing hard on the post


def _bus_record(seed: int) -> list[int]:
    sim = SimConfig(seed=seed, terrain=TerrainConfig(name="mockup", params={"spawn_at": 0.4}))
    twin = Twin(ROBOT, sim)

    async def main() -> list[int]:
        record = []
        async with Bus(twin.transport()) as bus:
            for k in range(50):
                goals = {i: round(t) for i, t in zip(ROBOT.servo_ids, twin.world.stance_ticks,
                                                      strict=True)}
                goals[LM_FEMUR] += round(60 * np.sin(k / 8))
                await bus.sync_write("GOAL_POSITION", goals)
                for sid in (2, 5, 8, 11):
                    record.append(await bus.read(sid, "PRESENT_POSITION"))
                    record.append(await bus.read(sid, "PRESENT_LOAD"))
                await asyncio.sleep(0.004)
        imu = twin.world.imu.drain()
        return record + [round(float(v) * 1e6) for v in imu.acc.ravel()]

    return _run(twin, main())


def test_two_runs_of_the_same_config_and_seed_record_identical_data() -> None:
    assert _bus_record(7) == _bus_record(7)


def test_torque_off_through_the_bus_sinks_the_trunk() -> None:
    twin = Twin(ROBOT)

    async def main() -> None:
        async with Bus(twin.transport()) as bus:
            await bus.sync_write("TORQUE_ENABLE", dict.fromkeys(ROBOT.servo_ids, 0))
            await asyncio.sleep(1.5)

    _run(twin, main())
    assert twin.world.trunk_height() < ROBOT.trunk.size[2] / 2 + 0.005
    assert twin.world.fell


sdk = pytest.importorskip("dynamixel_sdk")


def test_dynamixel_sdk_drives_hexa_emulate_world(tmp_path: Path) -> None:
    link = str(tmp_path / "ttyTwin")
    proc = subprocess.Popen(
        [sys.executable, "-m", "hexa.cli.main", "emulate", "--world",
         str(ROOT / "config" / "sim-flat.yaml"), "--link", link],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
    )
    try:
        assert proc.stdout is not None
        banner = proc.stdout.readline()
        assert "18 AX-12A" in banner, proc.stderr.read() if proc.stderr else banner
        prioritise(proc.pid)  # the servos answer on time whatever else the machine runs
        port = sdk.PortHandler(link)
        assert port.openPort() and port.setBaudRate(1_000_000)
        packets = sdk.PacketHandler(1.0)
        femurs = [leg.femur.id for leg in ROBOT.legs]

        def read_all() -> dict[int, int]:
            out = {}
            for sid in ROBOT.servo_ids:
                value, result, error = packets.read2ByteTxRx(port, sid, 36)
                assert result == sdk.COMM_SUCCESS and error == 0, (sid, result, error)
                out[sid] = value
            return out

        standing = read_all()
        for sid in ROBOT.servo_ids:
            assert packets.write1ByteTxRx(port, sid, 24, 0) == (sdk.COMM_SUCCESS, 0)
        time.sleep(1.5)
        sunk = read_all()
        port.closePort()
        # the trunk drops onto the floor: every femur is bent up by the ground (ticks rise
        # on the left, fall on the mirrored right)
        for leg, sid in zip(ROBOT.legs, femurs, strict=True):
            bend = (sunk[sid] - standing[sid]) * leg.femur.direction
            assert bend > 15, (leg.name, standing[sid], sunk[sid])
    finally:
        os.kill(proc.pid, signal.SIGINT)
        proc.wait(timeout=10)
    assert proc.returncode == 0


# -- one servo's present registers, published lazily, against the full publish

PRESENT = slice(AX12A.PRESENT_POSITION.address, AX12A.span("MOVING", "MOVING").stop)
"""Present Position .. Moving."""


def test_one_servo_refresh_writes_the_rows_a_full_publish_writes() -> None:
    cfg = HexaConfig()
    twin = Twin(cfg.robot, cfg.backend.sim)
    shaft, world = twin.shaft, twin.world
    for k, servo in enumerate(twin.servos):  # set every servo moving toward a new goal
        servo.set("GOAL_POSITION", servo.get("GOAL_POSITION") + (25 if k % 2 else -25))
        shaft.on_write(servo, 30, 2, 0.0)
    t = 0.0
    for _ in range(12):
        t += 0.004
        for servo in twin.servos[::5]:
            shaft.refresh_servo(servo, t)
        lazy = {s.id: bytes(s.memory[PRESENT]) for s in twin.servos[::5]}
        shaft.publish()
        full = {s.id: bytes(s.memory[PRESENT]) for s in twin.servos[::5]}
        assert lazy == full
        assert world.steps > 0
    moving = [s.get("MOVING") for s in twin.servos]
    assert any(moving)  # the comparison covered servos in motion, with nonzero speed words


def test_reads_of_present_position_alone_answer_as_whole_refreshes_do() -> None:
    # the chain's READ of Present Position alone brings only that word up to date
    # (TwinShaft.refresh_position); a twin whose shaft refreshes every present register
    # before each READ answers every request with the same bytes
    cfg = HexaConfig()
    twins = [Twin(cfg.robot, cfg.backend.sim) for _ in range(2)]
    whole = twins[1]
    whole.shaft.refresh_position = whole.shaft.refresh_servo  # type: ignore[method-assign]
    whole.chain._membership_changed()  # its index looks the refreshers up again
    reads = [(36, 2), (36, 2), (38, 2), (36, 6), (36, 2), (40, 2), (46, 1), (36, 2)]
    answers: list[list[bytes]] = [[], []]
    for twin, out in zip(twins, answers, strict=True):
        for k, servo in enumerate(twin.servos):
            servo.set("GOAL_POSITION", servo.get("GOAL_POSITION") + (40 if k % 2 else -40))
            twin.shaft.on_write(servo, 30, 2, 0.0)
        t = 0.0
        for step in range(40):
            t += 0.004
            for servo in twin.servos[step % 3 :: 4]:
                address, count = reads[(step + servo.id) % len(reads)]
                body = bytes((servo.id, 4, 2, address, count))
                request = b"\xff\xff" + body + bytes((~sum(body) & 0xFF,))
                out += [r.data for r in twin.chain.receive(request, t)]
    assert answers[0] == answers[1]
    assert len(answers[0]) > 100
    assert len({a for a in answers[0] if a[3] == 4}) > 20  # two-byte answers that moved
