"""The adaptive gait at a coarse t_con (48 ms, Table 1's slow cells) on the twin, against its truth.

At 48 ms a phase is a few set points: the body shift keeps three (the stance feet do not slip
under it), the swing-down's unjudged first step goes out as the femur arrives at the top of
the swing, and a struck leg's unread joints are held where its reading shows it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hexa.events import Event, FootStrike, LevelingDone, PhaseChange
from hexa.runtime.robot import Robot
from hexa.runtime.runner import run

ROUGH = Path(__file__).resolve().parent.parent / "config" / "sim-rough.yaml"
T_CON_S = 0.048
COARSE = {"backend.sim.terrain": {"name": "flat"}, "gait.t_con_ms": 48.0, "gait.t_des_s": 1.0}


@pytest.fixture(scope="module")
def coarse_walk() -> dict[str, Any]:
    """Four gait cycles of config/sim-rough.yaml on flat ground at t_con 48 ms: every tick's
    true feet along the walking direction, the gait's events, and for every strike the struck
    tibia's set point against the twin's tibia in the tick the hold was written."""

    async def main(robot: Robot) -> dict[str, Any]:
        await robot.stand_up()
        world = robot.backend.twin.world  # type: ignore[union-attr]
        index = world.servo_index()
        h = robot.heading()
        along = np.array([math.cos(h), math.sin(h)])
        times: list[float] = []
        feet: list[list[float]] = []
        events: list[Event] = []
        struck: list[tuple[str, int]] = []
        holds: list[float] = []

        def tap(event: Event) -> None:
            events.append(event)
            if isinstance(event, FootStrike):
                struck.append((event.leg, 2))

        def snap(tick: Any) -> None:
            times.append(tick.time)
            feet.append([float(np.asarray(world.data.geom_xpos[g][:2]) @ along)
                         for g in world.rm.foot_geoms])
            waiting = []
            for leg, wait in struck:  # the hold goes out in the tick after the strike's
                if wait > 1:
                    waiting.append((leg, wait - 1))
                    continue
                tibia = robot.joints.leg_ids(leg)[2]
                set_point = robot.joints.set_point(tibia) or 0
                holds.append(abs(set_point - float(world.positions()[index[tibia]])))
            struck[:] = waiting

        robot.loop.add_listener(snap)
        robot.context.events.add_tap(tap)
        await robot.walk(gait_cycles=4)
        truth = robot.contact_truth
        assert truth is not None
        return {"t": np.array(times), "feet": np.array(feet), "events": events,
                "holds": holds, "contact": truth.summary().as_dict(), "fell": world.fell}

    result: dict[str, Any] = run(main, ROUGH, overrides=COARSE)
    return result


def test_a_coarse_body_shift_keeps_three_set_points_and_the_feet_hold(
    coarse_walk: dict[str, Any],
) -> None:
    t, feet = coarse_walk["t"], coarse_walk["feet"]
    shifts, slides = [], []
    last_stance = None
    for event in coarse_walk["events"]:
        if isinstance(event, PhaseChange) and event.phase == "stance":
            last_stance = event.time
        elif isinstance(event, LevelingDone) and last_stance is not None:
            i, j = (int(x) for x in np.searchsorted(t, [last_stance, event.time]))
            shifts.append(j - i)
            settled = min(j + 3, len(t) - 1)  # the servos' last tick of the shift, and rest
            slides.append(1000 * float(np.mean(feet[settled] - feet[i])))
            last_stance = None
    assert len(shifts) == 8
    assert min(shifts) >= 3  # gait.leveling_s 0.1 s is 2 ticks of 48 ms: held to 3
    # the six feet on the ground do not slip back under the shift (two half-way jumps of
    # the trunk: -2.9 mm a shift on average)
    assert np.mean(slides) > -1.5


def test_a_coarse_swing_down_starts_as_the_femur_arrives_and_strikes_only_on_contact(
    coarse_walk: dict[str, Any],
) -> None:
    forward: dict[str, float] = {}
    waits = []
    for event in coarse_walk["events"]:
        if isinstance(event, PhaseChange) and event.phase == "swing_forward":
            forward[event.leg] = event.time
        elif isinstance(event, PhaseChange) and event.phase == "swing_down":
            # ticks between the swing-forward's last tick (3 ticks of 0.15 s) and the first
            # swing-down step
            waits.append(round((event.time - forward.pop(event.leg)) / T_CON_S) - 3)
    assert len(waits) == 24
    assert min(waits) >= 0
    # waiting for a read that only confirms the femur is at the top costs every leg a tick
    assert waits.count(0) >= len(waits) // 3
    contact = coarse_walk["contact"]
    assert contact["strikes"] == 24
    assert contact["false"] == 0 and contact["missed"] == 0
    assert not coarse_walk["fell"]


def test_a_coarse_strike_holds_the_tibia_where_the_reading_shows_it(
    coarse_walk: dict[str, Any],
) -> None:
    holds = coarse_walk["holds"]
    assert len(holds) == 24
    # held at the step the reading answered: a few ticks from the twin's tibia; one step
    # deeper (this step's set point) it is 27 ticks from it, pressing the trunk back
    assert float(np.median(holds)) < 15.0
