"""Contact-threshold calibration: ε per leg from free swings (the paper's rule, Section 3.2).

With the robot standing, each leg in turn is lifted and swung down *in the air* — every other
leg supporting, the trunk first swayed over them where they alone would not hold it steady
(:mod:`hexa.gaits.sway`: a quadruped on three feet) — exactly as the gait would swing it down
(same θ_init, θ_fin, t_des, t_con, the same joints read), but stopped ``clearance_m`` above
the ground it was lifted from, so the foot never touches anything. At every step the run's
contact detector measures its error (:meth:`errors` of the detectors in
:mod:`hexa_plugins.detectors`: |set point − read| for ``position-error``, the lag behind the
model for ``predictive``) without judging it. A leg's threshold is then

    ε = median(free-swing error) + 3 ticks,

valid for that setup (detector, t_con, t_des, swing height) only. :func:`calibrate` works on
any started :class:`~hexa.runtime.robot.Robot` — the twin or a real robot over a serial port,
the same code — and :func:`write_thresholds` writes the file a config's ``calibration.file``
references (``epsilon_ticks: {leg: ticks}``, plus what it was measured with).
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import yaml

from hexa.errors import ConfigError
from hexa.gaits import Gait, GaitContext, SwingDown, SwingDownStep, Ticks, move_body, move_feet
from hexa.gaits.sway import OWNER as SWAY_OWNER
from hexa.gaits.sway import sway

if TYPE_CHECKING:
    from hexa.runtime.robot import Robot

MARGIN_TICKS = 3.0
"""The paper's margin over the median free-swing error."""
CLEARANCE_M = 0.01
"""A calibration swing-down stops this far above the ground it started from."""


class ErrorMeasure(Protocol):
    """What calibration needs of a contact detector: its error at a step, unjudged."""

    def begin(self, swing: SwingDown) -> None: ...

    def errors(self, step: SwingDownStep) -> list[tuple[int, float, float, float]]: ...


@dataclass(frozen=True, slots=True)
class LegCalibration:
    """The free-swing errors measured on one leg, and the threshold they give."""

    leg: str
    errors: tuple[float, ...]
    margin: float = MARGIN_TICKS

    @property
    def median(self) -> float:
        return statistics.median(self.errors)

    @property
    def epsilon(self) -> float:
        """median + margin, rounded to 0.5 tick."""
        return round(2 * (self.median + self.margin)) / 2

    def summary(self) -> dict[str, float]:
        return {
            "epsilon_ticks": self.epsilon, "median_ticks": self.median,
            "max_ticks": max(self.errors), "samples": len(self.errors),
        }


@dataclass(slots=True)
class Calibration:
    """Every leg's calibration, and the setup it is valid for."""

    legs: dict[str, LegCalibration] = field(default_factory=dict)
    setup: dict[str, Any] = field(default_factory=dict)

    @property
    def epsilon_ticks(self) -> dict[str, float]:
        return {leg: c.epsilon for leg, c in self.legs.items()}

    def as_dict(self) -> dict[str, Any]:
        """What :func:`write_thresholds` writes (and ``hexa calibrate --json`` prints)."""
        return {
            "epsilon_ticks": self.epsilon_ticks,
            "setup": dict(self.setup),
            "legs": {leg: c.summary() for leg, c in self.legs.items()},
        }


async def free_swing(
    ctx: GaitContext,
    gait: Gait,
    detector: ErrorMeasure,
    leg: str,
    *,
    clearance_m: float = CLEARANCE_M,
) -> list[float]:
    """Lift ``leg``, swing it down in the air as ``gait`` would, put it back; returns the
    detector's largest error over the read joints at every step judged."""
    owner = f"calibrate:{leg}"
    start = ctx.odometry.foot(leg)
    cfg = gait.gait
    top = (start[0], start[1], start[2] + cfg.swing_height_m)
    target, _ = gait.swing_down_target(ctx, leg, start)
    kin = ctx.kinematics.leg(leg)
    body = ctx.odometry.body
    ids = ctx.joints.leg_ids(leg)
    ignored = getattr(detector, "ignored", None)
    errors: list[float] = []
    with ctx.joints.owned(owner, ids):
        await move_feet(ctx, owner, {leg: top}, cfg.swing_up_s + cfg.swing_forward_s)
        settle = getattr(gait, "settle", None)  # come to rest at the top, as the gait does
        if callable(settle):
            await settle(ctx, leg)
        else:
            await ctx.loop.ticks_for(0.1)
        swing = SwingDown(
            leg, ids, _ticks(ctx, leg, top), _ticks(ctx, leg, target),
            gait.swing_down_steps(ctx, top, start, target), ctx.t_con, ctx.now(), kin.joints,
        )
        detector.begin(swing)
        reads = tuple(gait.swing_down_reads(ctx, swing))
        last = swing.set_point(0)
        for k in range(1, swing.n_steps + 1):
            set_points = swing.set_point(k)
            if body.to_world(kin.foot_from_ticks(set_points))[2] < start[2] + clearance_m:
                break
            last = set_points
            ctx.joints.command_leg(owner, leg, set_points)
            tick = await ctx.tick(read=reads)
            step = SwingDownStep.of_tick(swing, k, set_points, tick, reads)
            found = detector.errors(step)
            if found and not (callable(ignored) and ignored(step)):
                errors.append(max(e[3] for e in found))
        ctx.odometry.set_foot_from_ticks(leg, last)
        await move_feet(ctx, owner, {leg: start}, cfg.swing_up_s)
    return errors


def _ticks(ctx: GaitContext, leg: str, p: tuple[float, float, float]) -> Ticks:
    kin = ctx.kinematics.leg(leg)
    local = ctx.odometry.body.to_trunk(p)
    kin.set_points(local)
    return tuple(kin.to_ticks(kin.ik(local)))


async def calibrate(
    robot: Robot, *, legs: Iterable[str] | None = None, swings: int = 3,
    margin: float = MARGIN_TICKS, on_swing: Callable[[str, int, int], None] | None = None,
) -> Calibration:
    """Stand ``robot`` up and calibrate ``legs`` (all by default) with ``swings`` free swings
    each; ε = median + ``margin`` (the paper's 3 ticks by default). ``on_swing(leg, done,
    total)`` is called after every swing (a progress line). Raises
    :class:`ConfigError` when the config has no contact detector that measures errors
    (``plugins.contact_detector``)."""
    detector = robot.detector
    if detector is None or not callable(getattr(detector, "errors", None)):
        raise ConfigError(
            f"gait {robot.config.gait.name!r} runs without a contact detector that measures "
            "position errors; name one (e.g. position-error)", field="plugins.contact_detector",
        )
    if swings < 1:
        raise ConfigError("must be at least 1", field="--swings")
    await robot.stand_up()
    ctx, gait = robot.context, robot.gait
    attach = getattr(detector, "attach", None)
    if callable(attach):
        attach(ctx)
    result = Calibration(setup={**_setup(robot, detector), "margin_ticks": margin})
    chosen = list(legs or ctx.joints.legs)
    total, done = len(chosen) * swings, 0
    stood = ctx.odometry.body
    for leg in chosen:
        await sway(ctx, [leg])
        errors: list[float] = []
        for _ in range(swings):
            errors += await free_swing(ctx, gait, detector, leg)  # type: ignore[arg-type]
            done += 1
            if on_swing is not None:
                on_swing(leg, done, total)
        if not errors:
            raise ConfigError(
                f"leg {leg}: no reading during its free swing (swing height too small for "
                f"t_des / t_con steps above {CLEARANCE_M} m?)", field="gait.swing_height_m",
            )
        result.legs[leg] = LegCalibration(leg, tuple(errors), margin)
    if ctx.odometry.body != stood:  # swayed: back over the feet
        with ctx.joints.owned(SWAY_OWNER, ctx.joints.ids):
            await move_body(ctx, SWAY_OWNER, stood, ctx.config.gait.leveling_s)
    return result


def _setup(robot: Robot, detector: object) -> dict[str, Any]:
    cfg = robot.config
    return {
        "detector": getattr(detector, "name", type(detector).__name__),
        "unit": getattr(detector, "unit", "ticks"),
        "gait": cfg.gait.name, "t_con_ms": cfg.gait.t_con_ms, "t_des_s": cfg.gait.t_des_s,
        "swing_height_m": cfg.gait.swing_height_m, "backend": robot.backend.kind,
    }


def write_thresholds(calibration: Calibration, path: str | Path) -> Path:
    """Write ``calibration`` as YAML to ``path`` (directories created); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    margin = calibration.setup.get("margin_ticks", MARGIN_TICKS)
    unit = calibration.setup.get("unit", "ticks")
    header = (
        f"# Contact thresholds from `hexa calibrate`: eps = median free-swing error + {margin:g}"
        f" {unit}.\n"
        "# Valid for the setup below only; reference it as calibration.file in a config.\n"
    )
    path.write_text(header + yaml.safe_dump(calibration.as_dict(), sort_keys=False), "utf-8")
    return path


def read_thresholds(path: str | Path) -> dict[str, float]:
    """The ``epsilon_ticks`` of a thresholds file (ConfigError naming the file if malformed)."""
    from hexa.config.loader import read_yaml

    data = read_yaml(path)
    eps = data.get("epsilon_ticks") if isinstance(data, Mapping) else None
    if not isinstance(eps, Mapping):
        raise ConfigError(f"{path}: epsilon_ticks: a thresholds file holds {{leg: ticks}}")
    return {str(k): float(v) for k, v in eps.items()}


def legs_argument(raw: Sequence[str] | None, known: Sequence[str]) -> list[str] | None:
    """Validate ``--leg`` values against the robot's legs."""
    if not raw:
        return None
    for leg in raw:
        if leg not in known:
            raise ConfigError(f"unknown leg {leg!r} (legs: {', '.join(known)})", field="--leg")
    return list(raw)
