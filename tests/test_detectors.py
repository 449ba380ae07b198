"""Contact detectors against an emulated AX-12A (DynamicShaft) swinging down onto an obstacle.

The "real" servo is the emulator's DynamicShaft (the AX-12A law with a load inertia) fed the
swing-down staircase exactly as the gait writes it; the obstacle is an external torque that
holds the shaft once it passes the contact tick (Fig. 4 of the paper: 700 → 300 ticks, obstacle
at 500). Reads happen 1 ms after each write, as on the bus.
"""

from __future__ import annotations

import pytest
from femur_rig import FemurRig
from hexa_plugins.detectors import PositionErrorDetector, PredictiveDetector

from hexa.config.robot import RobotDescription
from hexa.config.sim import ServoModelConfig
from hexa.emulator.dynamics import DynamicShaft
from hexa.emulator.servo import EmulatedServo
from hexa.errors import ConfigError
from hexa.gaits import SwingDown, SwingDownStep

ROBOT = RobotDescription()
LEG = ROBOT.legs[0]
IDS = (LEG.coxa.id, LEG.femur.id, LEG.tibia.id)
READ_DELAY_S = 0.001


def _swing_down(
    detector: PositionErrorDetector, t_con: float, *, obstacle: bool = True,
    read_delay_s: float = READ_DELAY_S, timed: bool = False, signed: bool = False,
) -> tuple[float | None, list[float]]:
    """Swing the femur 700 → 300 in 1 s at ``t_con``; (strike time or None, errors). The read
    samples ``read_delay_s`` after the write; with ``timed`` the step carries the write's and
    the reply's real times (as the control loop's tick does), else the detector assumes the
    schedule of a step alone on the bus. The errors are the detector's (``signed``:
    |read − expected| instead, how well it predicted)."""
    leg = FemurRig(IDS[1], obstacle)
    swing = SwingDown(LEG.name, IDS, (512.0, 700.0, 512.0), (512.0, 300.0, 512.0),
                      round(1.0 / t_con), t_con, 0.0)
    detector.begin(swing)
    errors: list[float] = []
    for k in range(1, swing.n_steps + 1):
        t = k * t_con
        set_points = swing.set_point(k)
        leg.write(set_points[1], t)
        read = leg.read(t + read_delay_s)
        if timed:  # the reply arrives a return delay and its 8 bytes after the sample
            arrival = t + read_delay_s + 500e-6 + 80e-6
            step = SwingDownStep(swing, k, set_points, {IDS[1]: read}, t, t, {IDS[1]: arrival})
        else:
            step = SwingDownStep(swing, k, set_points, {IDS[1]: read}, t)
        found = detector.errors(step)
        errors.append(max(abs(e[1] - e[2]) if signed else e[3] for e in found))
        strike = detector.step(step)
        if strike is not None:
            assert strike.leg == LEG.name and strike.servo_id == IDS[1]
            assert strike.error > strike.threshold
            return t, errors
    return None, errors


def _predictive(eps: float) -> PredictiveDetector:
    return PredictiveDetector(
        robot=ROBOT, thresholds={LEG.name: eps},
        params={"detector": {"baudrate": 1_000_000, "return_delay_us": 500}},
    )


def test_position_error_fires_on_the_obstacle_not_before() -> None:
    _, free = _swing_down(PositionErrorDetector(thresholds={LEG.name: 1e9}), 0.004, obstacle=False)
    eps = sorted(free)[len(free) // 2] + 3
    t, _ = _swing_down(PositionErrorDetector(thresholds={LEG.name: eps}), 0.004)
    assert t is not None
    assert 0.45 < t < 0.7  # contact at ≈ 0.5 s (200 of 400 ticks)
    none, _ = _swing_down(PositionErrorDetector(thresholds={LEG.name: eps + 2}), 0.004,
                          obstacle=False)
    assert none is None


def test_free_swing_error_grows_with_t_con_for_position_error_not_predictive() -> None:
    _, basic_4 = _swing_down(PositionErrorDetector(thresholds={LEG.name: 1e9}), 0.004,
                             obstacle=False)
    _, basic_48 = _swing_down(PositionErrorDetector(thresholds={LEG.name: 1e9}), 0.048,
                              obstacle=False)
    _, model_48 = _swing_down(_predictive(1e9), 0.048, obstacle=False)
    median = lambda xs: sorted(xs)[len(xs) // 2]  # noqa: E731
    assert median(basic_48) > median(basic_4) + 5  # the larger step Δθ reads as error
    assert median(model_48) < 3  # the model expects the lag and the step


def _calibrated(make: type[PositionErrorDetector], t_con: float) -> PositionErrorDetector:
    """A detector with ε = median free-swing error + 3 (the paper's rule) at ``t_con``."""
    probe = _predictive(1e9) if make is PredictiveDetector else make(thresholds={LEG.name: 1e9})
    _, free = _swing_down(probe, t_con, obstacle=False)
    eps = sorted(free)[len(free) // 2] + 3
    if make is PredictiveDetector:
        return _predictive(eps)
    return make(thresholds={LEG.name: eps})


def test_predictive_detects_long_t_con_about_as_early_as_short() -> None:
    t_short, _ = _swing_down(_calibrated(PositionErrorDetector, 0.004), 0.004)
    t_basic, _ = _swing_down(_calibrated(PositionErrorDetector, 0.048), 0.048)
    t_model, _ = _swing_down(_calibrated(PredictiveDetector, 0.048), 0.048)
    assert t_short is not None and t_basic is not None and t_model is not None
    assert t_model <= t_basic
    assert t_model - t_short <= 0.1  # within about two 48 ms steps of the 4 ms detection


def test_thresholds_from_calibration_config_and_defaults() -> None:
    from hexa.config import CalibrationConfig

    calibration = CalibrationConfig(epsilon_ticks={"lf": 12.5}, default_epsilon_ticks=9)
    detector = PositionErrorDetector(robot=ROBOT, thresholds=calibration, params={})
    assert detector.threshold("lf") == 12.5
    assert detector.threshold("rr") == 9
    assert PositionErrorDetector(params={"detector": {"epsilon_ticks": 6}}).threshold("lf") == 6


def test_reads_follow_the_gait_params() -> None:
    detector = PositionErrorDetector(params={"reads": ["femur", "tibia"], "order": "tripod"})
    assert list(detector.reads("lf", IDS)) == [IDS[1], IDS[2]]
    assert list(PositionErrorDetector().reads("lf", IDS)) == [IDS[1]]


@pytest.mark.parametrize(
    ("params", "field"),
    [
        ({"detector": {"epsilon": 3}}, "gait.params.detector.epsilon"),
        ({"detector": {"epsilon_ticks": -1}}, "gait.params.detector.epsilon_ticks"),
        ({"reads": ["knee"]}, "gait.params.reads"),
    ],
)
def test_bad_parameters_name_their_field(params: dict[str, object], field: str) -> None:
    with pytest.raises(ConfigError) as info:
        PositionErrorDetector(params=params)
    assert info.value.field == field


def test_predictive_follows_the_ticks_real_timing_not_an_assumed_schedule() -> None:
    # other traffic delays the femur's READ by 9 ms (at t_con 48 ms the watchdog's liveness
    # READs of all 18 servos take 12 ms): from the reply's arrival the model knows when the
    # servo answered and predicts the read; the schedule of a step alone on the bus does not
    _, timed = _swing_down(_predictive(1e9), 0.048, obstacle=False, read_delay_s=0.010,
                           timed=True, signed=True)
    _, assumed = _swing_down(_predictive(1e9), 0.048, obstacle=False, read_delay_s=0.010,
                             signed=True)
    assert max(timed) < 1.0
    assert max(assumed) > 3.0


def test_predictive_strikes_on_a_lag_only() -> None:
    # the read ahead of the model (the leg's weight speeds the swing up) is no strike; the
    # same distance behind it (the ground holding the foot back) is
    detector = _predictive(4)
    swing = SwingDown(LEG.name, IDS, (512.0, 700.0, 512.0), (512.0, 300.0, 512.0), 250,
                      0.004, 0.0)
    detector.begin(swing)
    k, set_points = 20, swing.set_point(20)
    expected = detector.expected(SwingDownStep(swing, k, set_points, {}, 0.08), 1)
    ahead = SwingDownStep(swing, k, set_points, {IDS[1]: round(expected) - 10}, 0.08)
    assert detector.step(ahead) is None
    behind = SwingDownStep(swing, k + 1, swing.set_point(k + 1),
                           {IDS[1]: round(expected) + 10}, 0.084)
    strike = detector.step(behind)
    assert strike is not None and strike.error > 4


def test_predictive_takes_a_lag_present_as_the_swing_down_starts_for_no_strike() -> None:
    # a femur held 5 ticks back from its first judged step on (a tibia still arriving drags
    # it: the foot is in the air at its lift) does not strike at ε 4; the ground opening the
    # lag by 6 more ticks during the swing-down does
    detector = _predictive(4)
    swing = SwingDown(LEG.name, IDS, (512.0, 700.0, 512.0), (512.0, 300.0, 512.0), 250,
                      0.004, 0.0)
    detector.begin(swing)

    def step(k: int, behind: float) -> SwingDownStep:
        set_points = swing.set_point(k)
        probe = SwingDownStep(swing, k, set_points, {}, 0.004 * k)
        model = detector.expected(probe, 1)
        return SwingDownStep(swing, k, set_points, {IDS[1]: round(model + behind)}, 0.004 * k)

    assert all(detector.step(step(k, 5.0)) is None for k in range(1, 30))
    strike = detector.step(step(30, 11.0))
    assert strike is not None and strike.error > 4


def test_only_the_joints_a_detector_reads_are_judged() -> None:
    # a tibia read in the same tick (the watchdog's) lags its set point by far more than ε:
    # not this detector's to judge, so no strike
    for detector in (PositionErrorDetector(thresholds={LEG.name: 4}), _predictive(4)):
        swing = SwingDown(LEG.name, IDS, (512.0, 700.0, 512.0), (512.0, 300.0, 300.0), 250,
                          0.004, 0.0)
        detector.begin(swing)
        set_points = swing.set_point(20)
        step = SwingDownStep(swing, 20, set_points,
                             {IDS[1]: 700 - 32, IDS[2]: set_points[2] + 40}, 0.08)
        assert [e[0] for e in detector.errors(step)] == [IDS[1]]


def test_the_detectors_free_shaft_is_the_emulators_dynamic_shaft_to_the_bit() -> None:
    from hexa.servo.free_shaft import FreeShaft

    params = ServoModelConfig().model_copy(update={"nominal_load_inertia": 1.5e-3})
    free = FreeShaft(700, params, dt=0.0005, start=0.0)
    servo = EmulatedServo(IDS[1], position=700)
    servo.set("TORQUE_ENABLE", 1)
    shaft = DynamicShaft([servo], params, dt=0.0005, start=0.0)
    for k in range(1, 200):
        t, goal = k * 0.004 + 0.00035, max(300, 700 - 2 * k)
        free.command(goal, t)
        shaft.advance(t)
        servo.set("GOAL_POSITION", goal)
        shaft.on_write(servo, 30, 2, t)
        shaft.advance(t + 0.0011)
        assert free.position_at(t + 0.0011) == float(shaft.position[0])
