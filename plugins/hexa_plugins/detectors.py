"""Built-in contact detectors ``position-error`` and ``predictive`` (role ``contact_detector``).

Both fire when a read joint is more than ε ticks from where it is *expected* (the paper's ground
detection, Section 3.2): the ground reaction loads the joint, and the AX-12A's position error is
about proportional to its load (hexa/servo/ax12.py).

- ``position-error`` expects the joint at its set point. During a free swing-down the servo lags
  its set point by about one interpolation step Δθ plus its following error, so ε must exceed
  that: the longer t_con, the larger Δθ, the larger ε and the later a strike is seen (Fig. 4).
- ``predictive`` expects the joint where a model of the servo would be when it is read: its
  model's law (:func:`hexa.servo.free_shaft.free_shaft`: the AX-12A compliance law, or the X
  series' profile and PID; a nominal link inertia, no gravity) driven by the same set
  point staircase, each set point applied when the tick's SYNC WRITE had reached the servo and
  the position sampled when the servo answered its READ — both from the tick's real timing
  (:attr:`~hexa.runtime.control_loop.Tick.written_at`, ``read_at``), whatever else shared the
  tick — the latency compensation of the paper's earlier work. Those times bound each instant
  only within a window (a UART holding the write, a reply the host took late): the read is
  compared with the nearest of the model's positions over that window, which has no width
  where every transaction takes its wire time (:meth:`PredictiveDetector.expected`). It fires
  when the joint lags the model by more than ε in the swing-down's direction (the ground
  holds a foot back; a joint ahead of the model is a mismatch, never a strike). Free-swing
  errors no longer grow with Δθ, so a small ε works at long t_con too.

Both judge only the joints they asked for (:meth:`PositionErrorDetector.reads`): others read in
the same tick (the watchdog's liveness READs) are not theirs.

Factories take the keywords of the ``hexa_add_contact_detectors`` hook: ``robot``,
``thresholds`` (the config's :class:`~hexa.config.CalibrationConfig`, or a mapping leg → ε
ticks) and ``params`` (the gait's parameters: ``reads`` names the joints read, default
``[femur]``; the detector's own options sit under ``detector``): ``epsilon_ticks`` (ε when no
threshold is given, default 8), ``ignore_s`` (the start of a swing-down never judged, default
0.012 s, at least its first step), and for ``predictive`` ``inertia`` [kg·m²], ``baudrate``,
``return_delay_us``, ``dt_s`` (default: the run's bus, taken in
:meth:`PredictiveDetector.attach`), ``track`` (share of the model's remaining error absorbed
per step while the joint is ahead of it, default 0.1) and ``track_s`` (time constant [s] of that
absorption while it is behind, default 0.5; both only while under ¾ ε).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

from hexa.bus.timing import sampled_at
from hexa.config.robot import RobotDescription
from hexa.config.sim import ServoModelConfig
from hexa.errors import ConfigError
from hexa.events import FootStrike
from hexa.gaits import SwingDown, SwingDownStep
from hexa.gaits.feasibility import READ_REPLY_BYTES, READ_REQUEST_BYTES, step_budget
from hexa.hookspecs import Factory, hookimpl
from hexa.servo.free_shaft import FreeShaft, XFreeShaft, free_shaft
from hexa.servo.model import ServoModel

if TYPE_CHECKING:
    from hexa.gaits import GaitContext

JOINTS = ("coxa", "femur", "tibia")
DEFAULT_EPSILON = 8.0
DEFAULT_IGNORE_S = 0.012
DEFAULT_TRACK = 0.1
DEFAULT_TRACK_S = 0.5
FIELD = "gait.params.detector"
WINDOW_RESOLUTION_S = 1e-6
"""A window of an instant narrower than this is taken as the instant (timer rounding; the
model integrates in steps of ``dt_s``)."""


class _HasEpsilon(Protocol):
    def epsilon(self, leg: str) -> float: ...


Thresholds = Mapping[str, float] | _HasEpsilon
"""ε per leg: a mapping, or the config's :class:`~hexa.config.CalibrationConfig`."""


class PositionErrorDetector:
    """Strike when |expected − read| > ε on any read joint; expected = the set point."""

    name: ClassVar[str] = "position-error"
    accepted: ClassVar[frozenset[str]] = frozenset({"epsilon_ticks", "ignore_s"})

    def __init__(
        self,
        *,
        robot: RobotDescription | None = None,
        thresholds: Thresholds | None = None,
        params: Mapping[str, Any] | None = None,
        **_: Any,
    ) -> None:
        params = dict(params or {})
        own = params.get("detector") or {}
        if not isinstance(own, Mapping):
            raise ConfigError("must be a mapping of detector parameters", field=FIELD)
        for key in own:
            if key not in self.accepted:
                allowed = ", ".join(sorted(self.accepted))
                raise ConfigError(
                    f"unknown parameter of detector {self.name!r} (allowed: {allowed})",
                    field=f"{FIELD}.{key}",
                )
        self.robot = robot
        self.thresholds = thresholds
        self._kind_of: object = None
        self._mapping = False
        """:meth:`threshold`'s note of whether :attr:`thresholds` (that object) is a mapping."""
        self.default_epsilon = _positive(own, "epsilon_ticks", DEFAULT_EPSILON)
        self.joints = parse_joints(params.get("reads", ["femur"]))
        self._indices = tuple(JOINTS.index(j) for j in self.joints)
        """Indices of the read joints on a three-joint leg (others: :meth:`indices`)."""
        self.ignore_s = _positive(own, "ignore_s", DEFAULT_IGNORE_S, zero=True)
        self._params: Mapping[str, Any] = own

    def threshold(self, leg: str) -> float:
        """ε of ``leg`` [ticks]: the calibration's, else ``epsilon_ticks``."""
        t = self.thresholds
        if t is None:
            return self.default_epsilon
        if t is not self._kind_of:  # (which kind of thresholds, found once per object)
            self._kind_of, self._mapping = t, isinstance(t, Mapping)
        if self._mapping:
            return float(t.get(leg, self.default_epsilon))  # type: ignore[union-attr]
        return float(t.epsilon(leg))  # type: ignore[union-attr]

    def indices(self, joints: Sequence[str]) -> tuple[int, ...]:
        """Where the read joints sit among a leg's ``joints`` (those it has)."""
        if tuple(joints) == JOINTS:
            return self._indices
        return tuple(joints.index(j) for j in self.joints if j in joints)

    def reads(self, leg: str, servo_ids: tuple[int, ...]) -> Sequence[int]:
        if len(servo_ids) == 3:
            return [servo_ids[JOINTS.index(j)] for j in self.joints]
        joints = self.robot.leg(leg).joint_names if self.robot is not None else JOINTS
        return [servo_ids[i] for i in self.indices(joints)]

    def begin(self, swing: SwingDown) -> None:
        """Nothing to reset: the basic detector keeps no state."""

    def expected(self, step: SwingDownStep, index: int) -> float:
        """Where joint ``index`` (0 coxa, 1 femur, 2 tibia) should be when read."""
        return float(step.set_points[index])

    def errors(self, step: SwingDownStep) -> list[tuple[int, float, float, float]]:
        """(servo id, read, expected, |expected − read|) of every joint of :meth:`reads`
        read at ``step`` (a joint it did not ask for is not judged)."""
        out = []
        ids = step.swing.servo_ids
        for index in self.indices(step.swing.joints):
            sid = ids[index]
            read = step.positions.get(sid)
            if read is None:
                continue
            expected = self.expected(step, index)
            out.append((sid, float(read), expected, abs(expected - read)))
        return out

    def ignored(self, step: SwingDownStep) -> bool:
        """The first step, and the steps within ``ignore_s`` of the swing-down's start, are
        never judged: the servo is only starting to move (static friction, settling)."""
        return step.k <= 1 or step.k * step.swing.t_con <= self.ignore_s + 1e-9

    def step(self, step: SwingDownStep) -> FootStrike | None:
        found = self.errors(step)
        if self.ignored(step) or not found:
            return None
        sid, read, expected, error = max(found, key=lambda e: e[3])
        eps = self.threshold(step.leg)
        if error <= eps:
            return None
        return FootStrike(
            time=step.time, leg=step.leg, servo_id=sid, position=read, expected=expected,
            error=error, threshold=eps,
        )


class PredictiveDetector(PositionErrorDetector):
    """Strike when a read joint is more than ε from the servo model's prediction."""

    name: ClassVar[str] = "predictive"
    accepted: ClassVar[frozenset[str]] = PositionErrorDetector.accepted | {
        "inertia", "baudrate", "return_delay_us", "dt_s", "track", "track_s",
    }

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        params = self._params
        servo = ServoModelConfig()
        self.servo_params = servo.model_copy(
            update={"nominal_load_inertia": float(params.get("inertia", 1.5e-3))}
        )
        self.baudrate = int(params.get("baudrate", 1_000_000))
        self.return_delay_s = float(params.get("return_delay_us", 500)) * 1e-6
        self.dt = float(params.get("dt_s", 0.0005))
        self.track_ahead = _positive(params, "track", DEFAULT_TRACK, zero=True)
        self.track_s = _positive(params, "track_s", DEFAULT_TRACK_S)
        self._fixed_bus = "baudrate" in params or "return_delay_us" in params
        self._models: dict[str, _SwingModel] = {}
        self._groups: dict[float, set[str]] = {}
        self._servo_models: Mapping[int, ServoModel] | None = None

    def track(self, swing: SwingDown, behind: bool) -> float:
        """Share of the remaining model error absorbed per step of ``swing``: ``track`` (0.1)
        when the joint is ahead of the model, t_con / ``track_s`` (at most 1) when it is
        behind. Ahead is a mismatch — the leg's weight speeds the swing-down up, the model has
        no gravity — and is absorbed within a few steps. Behind is where a foot pressing on
        the ground holds the joint, so it is absorbed only over ``track_s`` whatever t_con:
        at a share of 0.1 a step, t_con 4 ms would absorb within 40 ms the slowly growing lag
        of a foot touching down lightly, and its strike would never come."""
        if behind:
            return min(1.0, swing.t_con / self.track_s)
        return self.track_ahead
    def attach(self, ctx: GaitContext) -> None:
        """Take the bus rate and return delay of the run (unless given as parameters)."""
        if not self._fixed_bus:
            self.baudrate = ctx.config.serial_baudrate
            if ctx.config.backend.kind == "sim":
                self.baudrate = ctx.config.bus.baudrate
            self.return_delay_s = ctx.config.bus.return_delay_us * 1e-6

    def begin(self, swing: SwingDown) -> None:
        group = self._groups.setdefault(swing.start_time, set())
        group.add(swing.leg)
        for t in [t for t in self._groups if t < swing.start_time]:
            del self._groups[t]
        reads = [swing.servo_ids[i] for i in self.indices(swing.joints)]
        models = self._servo_models
        if models is None:  # (the robot's, looked up once: it does not change)
            models = self._servo_models = (
                self.robot.servo_models() if self.robot is not None else {})
        self._models[swing.leg] = _SwingModel(swing, reads, self.servo_params, self.dt, models)

    def instants(self, step: SwingDownStep) -> tuple[float, dict[int, float]]:
        """When this step's set points reached the servos, and when each read joint took the
        reading it returned (loop time [s]).

        From the transactions' real timing where the step carries it (the tick's SYNC WRITE
        end, each reply's arrival less the return delay and the reply's wire time, so any
        other traffic in the tick — the watchdog's liveness reads, the overload watch — is
        accounted for); otherwise from the schedule a step of the swinging group alone would
        have (one SYNC WRITE, then the group's read joints in ascending id order)."""
        write, reads = None, {}
        if step.written_at is not None:
            write = step.written_at
        for sid, arrival in step.read_at.items():
            reads[sid] = sampled_at(arrival, READ_REPLY_BYTES, self.baudrate,
                                    self.return_delay_s)
        model = self._models.get(step.leg)
        wanted = model.read_ids if model is not None else []
        if write is not None and all(sid in reads for sid in wanted):
            return write, reads
        assumed_write, assumed = self._schedule(step)
        for sid in wanted:
            reads.setdefault(sid, step.time + assumed.get(sid, assumed_write))
        return (step.time + assumed_write if write is None else write), reads

    def _schedule(self, step: SwingDownStep) -> tuple[float, dict[int, float]]:
        """Delay from the tick's start to the write reaching the servos, and to each read, on
        a bus carrying nothing but the swinging group's step."""
        legs = self._groups.get(step.swing.start_time, {step.leg})
        ids = sorted(
            sid for leg in legs if leg in self._models for sid in self._models[leg].read_ids
        )
        budget = step_budget(3 * len(legs), 0, self.baudrate, self.return_delay_s)
        one = step_budget(0, 1, self.baudrate, self.return_delay_s).read_s
        request = READ_REQUEST_BYTES * 10 / self.baudrate
        reads = {sid: budget.write_s + i * one + request for i, sid in enumerate(ids)}
        return budget.write_s, reads

    def window(self, step: SwingDownStep, write: float) -> _Window | None:
        """How late this step's set points can have reached the servos, and how early each
        read joint can have answered, from the tick's real timing (loop time [s]).

        The line is half duplex and every request queues behind the bytes before it: the
        tick's first READ request followed its SYNC WRITE, so the write had landed by the
        time that first reply says its servo sampled, less the request's wire time; and each
        READ request went out after the tick's write and after the status packet before it
        had arrived — any servo's, other legs' and the watchdog's liveness reads included
        (:attr:`~hexa.gaits.SwingDownStep.tick_read_at`) — its servo sampling as the request
        ended. ``None`` without that timing: no write time, or replies that arrived
        together (a group read, one arrival for all)."""
        if step.written_at is None or not step.read_at:
            return None
        arrivals = step.tick_read_at or step.read_at
        if len(set(arrivals.values())) < len(arrivals):
            return None
        request = READ_REQUEST_BYTES * 10 / self.baudrate
        first = sampled_at(min(arrivals.values()), READ_REPLY_BYTES, self.baudrate,
                           self.return_delay_s)
        earliest = {}
        for sid, arrival in step.read_at.items():
            sent = write
            for at in arrivals.values():
                if sent < at < arrival:
                    sent = at
            earliest[sid] = sent + request
        return _Window(max(write, first - request), earliest)

    def expected(self, step: SwingDownStep, index: int) -> float:
        """Where the model puts joint ``index`` when its servo answered the READ.

        The tick's timing bounds both instants the prediction depends on (:meth:`window`):
        the set points landed between the SYNC WRITE's end (:meth:`instants`) and the latest
        instant the tick's first READ allows, and the servo sampled between the earliest
        instant its request can have ended and its reply's arrival less the return delay and
        the reply's wire time. A write a UART still held, a reply the host took late (its
        event loop, a USB adapter, a loaded machine), a servo that heard a request late — each
        widens the window; where every transaction takes its wire time (the twin), it has no
        width. The model is run at both ends — every set point at its earliest and sampled
        at the latest, every set point at its latest and sampled at the earliest — and the
        read compared with the nearest position between the two: a read in that span is
        where the servo was at an instant it can have answered at."""
        model = self._models.get(step.leg)
        sid = step.swing.servo_ids[index]
        if model is None or sid not in model.read_ids:
            return super().expected(step, index)
        write, reads = self.instants(step)
        latest = reads.get(sid, write)
        window = self.window(step, write)
        late_write = write if window is None else window.write
        model.command(step.k, step.set_points, write, late_write)
        bias = model.bias[sid]
        read = step.positions.get(sid)
        first = latest if window is None else min(window.earliest.get(sid, latest), latest)
        if read is None or (model.late is None and latest - first <= WINDOW_RESOLUTION_S):
            return model.position(sid, latest) + bias
        least = model.least(sid, first)  # first: the model integrates forward only
        most = model.position(sid, latest)
        low, high = min(least, most), max(least, most)
        return min(max(read - bias, low), high) + bias

    def errors(self, step: SwingDownStep) -> list[tuple[int, float, float, float]]:
        """(servo id, read, expected, lag) of each read joint, the lag being how far the read
        is *behind* the model in the swing-down's direction (0 when ahead): the ground can only
        hold a foot back. Then each joint's bias moves by :meth:`track` of the remaining
        difference while that is under ¾ ε either way: a model mismatch is absorbed, a foot
        strike — the lag opening by up to Δθ a step — is not, and a slow push stops the
        tracking once past ¾ ε.

        A lag already above ¾ ε at the swing-down's first judged step is not the ground's —
        the foot meets the ground only after descending from its lift; a femur held back there
        is the swing-forward's leftover (a tibia still arriving drags it) — so it is taken off
        the lag for the rest of the swing-down: a strike is a lag that opens *during* it."""
        found = super().errors(step)
        model = self._models.get(step.leg)
        if model is None:
            return found
        judged = not self.ignored(step)
        band = 0.75 * self.threshold(step.leg)
        out = []
        for sid, read, expected, error in found:
            joint = model.joint.get(sid)
            if joint is None:
                out.append((sid, read, expected, error))
                continue
            down = 1.0 if step.swing.fin[joint] >= step.swing.init[joint] else -1.0
            lag = (expected - read) * down
            if judged and error < band:
                model.bias[sid] += self.track(step.swing, lag > 0) * (read - expected)
            if judged and sid not in model.start_lag:
                model.start_lag[sid] = lag if lag > band else 0.0
            out.append((sid, read, expected, max(lag, 0.0) - model.start_lag.get(sid, 0.0)))
        return out


@dataclass(frozen=True, slots=True)
class _Window:
    """What a step's real timing leaves open (:meth:`PredictiveDetector.window`)."""

    write: float
    """The latest loop time the step's set points can have reached the servos [s]."""
    earliest: Mapping[int, float]
    """The earliest loop time each read joint can have sampled its position, by id [s]."""


class _SwingModel:
    """Each read joint's servo law (:func:`~hexa.servo.free_shaft.free_shaft` of its model:
    the AX-12A's compliance, the X series' profile and PID) over one swing-down, fed its set
    point staircase."""

    def __init__(
        self, swing: SwingDown, read_ids: Sequence[int], params: ServoModelConfig, dt: float,
        models: Mapping[int, ServoModel] | None = None,
    ) -> None:
        self.read_ids = list(read_ids)
        self.joint = {sid: swing.servo_ids.index(sid) for sid in self.read_ids}
        models = models or {}
        self.shafts = {
            sid: free_shaft(models.get(sid), round(swing.init[self.joint[sid]]), params, dt=dt,
                            start=swing.start_time)
            for sid in self.read_ids
        }
        self.commanded = 0
        self.late: dict[int, FreeShaft | XFreeShaft] | None = None
        """The shafts fed every set point at the latest instant it can have landed
        (:meth:`PredictiveDetector.window`); ``None`` while that was the earliest."""
        self._landing: dict[int, int] = {}
        """The late model's set points of the step commanded last, not yet landed, by id."""
        self._landing_at = swing.start_time
        """When they land [s]."""
        self.start_lag: dict[int, float] = {}
        """Lag of each joint at the first judged step when above ¾ ε, else 0 [ticks]: not the
        ground's (:meth:`PredictiveDetector.errors`)."""
        self.bias: dict[int, float] = dict.fromkeys(self.read_ids, 0.0)
        """Offset of each joint from the model [ticks], tracked
        (:meth:`PredictiveDetector.track`)."""

    def command(self, k: int, set_points: tuple[int, ...], at: float, late_at: float) -> None:
        """Step ``k``'s set points reach the servos at loop time ``at`` at the earliest,
        ``late_at`` at the latest (once per step). The model of the latest landings is
        forked from the earliest's the first time the two differ; its set points land as
        :meth:`least` reads it (or, at the latest, as the next step is commanded)."""
        if k <= self.commanded:
            return
        self.commanded = k
        late = self.late
        if late is None and late_at - at > WINDOW_RESOLUTION_S:
            self.late = late = copy.deepcopy(self.shafts)
        if late is not None:
            for sid in self._landing:
                late[sid].command(self._landing[sid], self._landing_at)
            self._landing = {sid: int(set_points[self.joint[sid]]) for sid in self.read_ids}
            self._landing_at = late_at
        for sid, shaft in self.shafts.items():
            shaft.command(int(set_points[self.joint[sid]]), at)

    def position(self, sid: int, at: float) -> float:
        """Joint ``sid`` at loop time ``at``, every set point applied at its earliest."""
        return self.shafts[sid].position_at(at)

    def least(self, sid: int, at: float) -> float:
        """Joint ``sid`` at loop time ``at``, every set point applied at its latest: this
        step's not yet when ``at`` comes before it can have landed (the models integrate
        forward only, so each joint is read here before its set point lands)."""
        if self.late is None:
            return self.shafts[sid].position_at(at)
        shaft = self.late[sid]
        goal = self._landing.pop(sid, None)
        if goal is None:
            return shaft.position_at(at)
        if at < self._landing_at:
            position = shaft.position_at(at)
            shaft.command(goal, self._landing_at)
            return position
        shaft.command(goal, self._landing_at)
        return shaft.position_at(at)


def _positive(params: Mapping[str, Any], key: str, default: float, *, zero: bool = False) -> float:
    value = params.get(key, default)
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if not ok or value < 0 or (value == 0 and not zero):
        raise ConfigError("must be a positive number", field=f"{FIELD}.{key}")
    return float(value)


def parse_joints(raw: Any, field: str = "gait.params.reads") -> tuple[str, ...]:
    """A non-empty list of joint names (coxa, femur, tibia) as a tuple."""
    if isinstance(raw, str):
        raw = [raw]
    if not isinstance(raw, list | tuple) or not raw or any(j not in JOINTS for j in raw):
        raise ConfigError(f"must be a list of joints among {', '.join(JOINTS)}", field=field)
    return tuple(dict.fromkeys(str(j) for j in raw))


def position_error(**kwargs: Any) -> PositionErrorDetector:
    """Strike when |set point − read| > ε ticks (the paper's detector)."""
    return PositionErrorDetector(**kwargs)


def predictive(**kwargs: Any) -> PredictiveDetector:
    """Strike when |servo model − read| > ε ticks (latency-compensating)."""
    return PredictiveDetector(**kwargs)


@hookimpl
def hexa_add_contact_detectors() -> Mapping[str, Factory]:
    return {"position-error": position_error, "predictive": predictive}
