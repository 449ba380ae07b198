"""The predictive detector on a bus whose timing is only known from the tick's transactions.

An emulated AX-12A femur (DynamicShaft) swings down 700 → 300 ticks in 0.5 s at t_con 4 ms, its
READ between another leg's femur and a liveness READ, as the control loop's tick does it. On a
*late* bus the servo hears the SYNC WRITE up to 10 ms after the host sent it and a READ request
up to 4 ms late (a starved emulator, a USB adapter holding bytes), and the host takes a reply
up to 3 ms after it arrived (a loaded machine): the tick's times say only within which window
each instant lay. The detector must not take that for a foot held back, and must still see
the ground (a stiff spring past tick 500, reached half way) through it.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from femur_rig import FemurRig
from hexa_plugins.detectors import PredictiveDetector

from hexa.config.robot import RobotDescription
from hexa.gaits import SwingDown, SwingDownStep

ROBOT = RobotDescription()
LEG = ROBOT.legs[0]
IDS = (LEG.coxa.id, LEG.femur.id, LEG.tibia.id)
OTHER, LIVENESS = ROBOT.legs[1].femur.id, ROBOT.legs[2].tibia.id
BYTE_S = 10 / 1_000_000
WRITE_S, REQUEST_S, REPLY_S, RETURN_DELAY_S = 35 * BYTE_S, 8 * BYTE_S, 8 * BYTE_S, 500e-6
T_CON = 0.004
T_DES = 0.5
EPS = 3.0


@dataclass
class _Bus:
    """Each instant's lateness: none on a bus whose every transaction takes its wire time."""

    late: bool
    rng: random.Random

    def write_wire(self) -> float:
        """The SYNC WRITE's wire time after its call returned: a UART queues the bytes (the
        late bus); the twin's call returns as they land."""
        return WRITE_S if self.late else 0.0

    def write_late(self) -> float:
        return self.rng.uniform(0.0, 0.010) if self.late and self.rng.random() < 0.3 else 0.0

    def request_late(self) -> float:
        return self.rng.uniform(0.0, 0.004) if self.late and self.rng.random() < 0.2 else 0.0

    def host_late(self) -> float:
        return self.rng.uniform(0.0, 0.003) if self.late and self.rng.random() < 0.3 else 0.0


def _swing_down(
    detector: PredictiveDetector, *, late: bool, obstacle: bool = False, seed: int = 0
) -> tuple[float | None, list[float]]:
    """The swing-down over the bus; (strike time or None, the detector's error each step)."""
    bus, femur = _Bus(late, random.Random(seed)), FemurRig(IDS[1], obstacle, whole_steps=True)
    swing = SwingDown(LEG.name, IDS, (512.0, 700.0, 512.0), (512.0, 300.0, 512.0),
                      round(T_DES / T_CON), T_CON, 0.0)
    detector.begin(swing)
    errors: list[float] = []
    for k in range(1, swing.n_steps + 1):
        t = k * T_CON
        set_points = swing.set_point(k)
        written_at = t + 50e-6  # the host's SYNC WRITE call returned ...
        landed = written_at + bus.write_wire() + bus.write_late()  # ... and the servos had it
        femur.write(set_points[1], landed)
        sent, arrivals, read = written_at, {}, 0
        for sid in (OTHER, IDS[1], LIVENESS):
            heard = max(sent, landed) + REQUEST_S + bus.request_late()  # the servo samples
            if sid == IDS[1]:
                read = femur.read(heard)
            arrival = heard + RETURN_DELAY_S + REPLY_S + bus.host_late()
            arrivals[sid] = sent = arrival  # the next request goes out once it is taken
        step = SwingDownStep(swing, k, set_points, {IDS[1]: read}, t, written_at,
                             {IDS[1]: arrivals[IDS[1]]}, tick_read_at=arrivals)
        errors.append(max(e[3] for e in detector.errors(step)))
        if detector.step(step) is not None:
            return t, errors
    return None, errors


def _predictive(eps: float = EPS, *, window: bool = True) -> PredictiveDetector:
    detector = PredictiveDetector(
        robot=ROBOT, thresholds={LEG.name: eps},
        params={"detector": {"baudrate": 1_000_000, "return_delay_us": 500}},
    )
    if not window:  # the instants where the replies' arrivals alone put them
        detector.window = lambda step, write: None  # type: ignore[method-assign]
    return detector


def test_a_late_bus_is_no_foot_held_back() -> None:
    seeds = range(4)
    point = [max(_swing_down(_predictive(1e9, window=False), late=True, seed=s)[1])
             for s in seeds]
    windowed = [max(_swing_down(_predictive(1e9), late=True, seed=s)[1]) for s in seeds]
    assert max(point) > EPS  # the late instants read as a lag past eps ...
    assert max(windowed) < EPS / 2  # ... the window of each instant does not
    assert all(_swing_down(_predictive(), late=True, seed=s)[0] is None for s in seeds)


def test_the_ground_strikes_through_a_late_bus() -> None:
    on_time, _ = _swing_down(_predictive(), late=False, obstacle=True)
    assert on_time is not None and 0.22 < on_time < 0.3  # contact at ≈ 0.25 s
    for seed in range(4):
        strike, _ = _swing_down(_predictive(), late=True, obstacle=True, seed=seed)
        assert strike is not None and 0.22 < strike <= on_time + 2 * T_CON


def test_the_window_has_no_width_on_a_bus_that_keeps_its_wire_times() -> None:
    # every transaction as its wire time says (the twin): the same errors to the bit as the
    # instants of the replies' arrivals alone
    _, exact = _swing_down(_predictive(1e9), late=False)
    _, point = _swing_down(_predictive(1e9, window=False), late=False)
    assert exact == point
    assert max(exact) < 1.5
