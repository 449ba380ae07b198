"""One walk of the twin as a pure run: config overrides + seed → traverse, speed and IMU figures.

Shared by Fig. 5, Table 1 and the sweep. A run builds a :class:`~hexa.runtime.Robot` from
``HexaConfig`` defaults with the experiment's dotted ``hexa`` overrides (the seed sets the
terrain seed ``backend.sim.seed`` and the run seed ``seed``), stands it up, then walks to the
run's ``limits`` while a control-loop listener samples the twin's true trunk position every
tick and drains the 400 Hz IMU. Reported (all from simulated time, so equal on any host):

- ``distance_m``, ``walk_time_s``, ``traverse_time_s`` (first time the trunk was ``distance_m``
  of the limits ahead, None if never), ``velocity_m_s`` (mean over whole ``window_s`` windows,
  as the paper's 5 s windows; the overall mean when the walk is shorter than one window);
- ``fell``, ``reason`` (``done``, ``fell`` or ``fault: …``), gait cycles and foot strikes;
- ``contact``: the strikes against the twin's truth (:mod:`hexa.runtime.contact_truth`:
  ``strikes``, ``true``, ``false``, ``missed``, ``delay_ms_median``, ``delay_ms_p95``);
- ``roll_deg``, ``pitch_deg``, ``acc_z`` — five-number summaries [min, q1, median, q3, max] of
  the IMU's roll, pitch and vertical specific force with their means removed, and their
  standard deviations (``*_std``).

With ``calibrate`` (``{"swings": N}``, optionally ``"margin": M``) the contact thresholds are the
paper's, for this setup:
first :func:`hexa.calibration.calibrate` swings every leg freely on a twin standing on flat
ground with the run's gait, detector, t_con and t_des (so ε does not depend on the terrain
seed), ε = median + 3 ticks (or + M) per leg; the walk then runs with those
``calibration.epsilon_ticks`` (reported as ``epsilon_ticks``). :func:`walk_spec` makes that
calibration a run of its own (:func:`calibration_run`) that the walk ``needs``, so an experiment
calibrates each setup once, whatever the number of walks and workers; a walk run without it
(``epsilon_ticks`` absent from its config) calibrates itself, once per setup and process.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from hexa.calibration import MARGIN_TICKS
from hexa.errors import HexaError
from hexa.experiments.runner import RunSpec

if TYPE_CHECKING:
    from hexa.config.models import HexaConfig
    from hexa.kinematics import BodyPose
    from hexa.runtime import Robot
    from hexa.runtime.control_loop import Tick


def hexa_config(overrides: dict[str, Any], seed: int) -> HexaConfig:
    """``HexaConfig`` defaults with ``overrides`` (dotted paths) and the seed applied."""
    from hexa.config.loader import apply_overrides, validate
    from hexa.config.models import HexaConfig

    data = apply_overrides({}, {"backend.sim.seed": seed, "seed": seed, **overrides})
    config: HexaConfig = validate(HexaConfig, data, "<experiment>")
    return config


def five_numbers(values: np.ndarray[Any, Any]) -> list[float]:
    """[min, q1, median, q3, max] of ``values`` (empty: five zeros)."""
    if len(values) == 0:
        return [0.0] * 5
    q = np.percentile(values, [0, 25, 50, 75, 100])
    return [float(v) for v in q]


@dataclass(slots=True)
class _Sampler:
    """Loop listener: the twin's true trunk x/y at every tick, and every IMU sample up to the
    last tick it saw, from when it is attached until :meth:`finish`.

    The IMU ring is drained only when it is half full and at :meth:`finish` (the samples and
    their order are those of a drain at every tick: a drain is elementwise), keeping no more
    than what had been recorded at the last tick."""

    robot: Robot
    t: list[float] = field(default_factory=list)
    xy: list[tuple[float, float]] = field(default_factory=list)
    roll: list[np.ndarray[Any, Any]] = field(default_factory=list)
    pitch: list[np.ndarray[Any, Any]] = field(default_factory=list)
    acc_z: list[np.ndarray[Any, Any]] = field(default_factory=list)
    _held: int = 0
    """IMU samples in the ring at the last tick."""

    def __call__(self, tick: Tick) -> None:
        twin = self.robot.backend.twin
        if twin is None:
            return
        world = twin.world
        self.t.append(tick.time)
        self.xy.append(world.trunk_xy())
        imu = world.imu
        held = self._held = len(imu)
        if 2 * held >= imu.capacity:
            self._take(held)

    def finish(self) -> None:
        """Take the IMU samples recorded up to the last tick seen."""
        if self._held:
            self._take(self._held)

    def _take(self, count: int) -> None:
        twin = self.robot.backend.twin
        assert twin is not None
        samples = twin.world.imu.drain()
        self._held = 0
        if count:
            self.roll.append(np.degrees(samples.roll[:count]))
            self.pitch.append(np.degrees(samples.pitch[:count]))
            self.acc_z.append(samples.acc[:count, 2].copy())


def _imu_figures(sampler: _Sampler) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name, chunks in (("roll_deg", sampler.roll), ("pitch_deg", sampler.pitch),
                         ("acc_z", sampler.acc_z)):
        values = np.concatenate(chunks) if chunks else np.zeros(0)
        values = values - values.mean() if len(values) else values
        out[name] = five_numbers(values)
        out[f"{name}_std"] = float(values.std()) if len(values) else 0.0
    out["imu_samples"] = int(sum(len(c) for c in sampler.acc_z))
    return out


def _motion_figures(sampler: _Sampler, heading: float, goal: float | None,
                    window_s: float) -> dict[str, Any]:
    if len(sampler.t) < 2:
        return {"distance_m": 0.0, "walk_time_s": 0.0, "traverse_time_s": None,
                "velocity_m_s": 0.0, "window_velocities_m_s": []}
    t = np.array(sampler.t) - sampler.t[0]
    xy = np.array(sampler.xy)
    along = (xy[:, 0] - xy[0, 0]) * math.cos(heading) + (xy[:, 1] - xy[0, 1]) * math.sin(heading)
    traverse = None
    if goal is not None and along.max() >= goal:
        traverse = float(t[int(np.argmax(along >= goal))])
    end = traverse if traverse is not None else float(t[-1])
    edges = np.arange(0.0, end - window_s + 1e-9, window_s)
    windows = [float((np.interp(a + window_s, t, along) - np.interp(a, t, along)) / window_s)
               for a in edges]
    mean = float(np.mean(windows)) if windows else float(np.interp(end, t, along) / max(end, 1e-9))
    return {"distance_m": float(along[-1]), "walk_time_s": float(t[-1]),
            "traverse_time_s": traverse, "velocity_m_s": mean, "window_velocities_m_s": windows}


def _track_figures(start: BodyPose | None, end: BodyPose | None,
                   heading: float) -> dict[str, Any]:
    """``yaw_deg`` (trunk yaw change) and ``lateral_m`` (offset across the walking direction,
    left positive) from the walk's start to its end, as ``hexa run`` reports them."""
    if start is None or end is None:
        return {"yaw_deg": None, "lateral_m": None}
    dx, dy = end.x - start.x, end.y - start.y
    return {"yaw_deg": math.degrees(math.remainder(end.yaw - start.yaw, math.tau)),
            "lateral_m": -dx * math.sin(heading) + dy * math.cos(heading)}


CALIBRATION_KEYS = ("gait.", "plugins.", "bus.", "robot")
"""Overrides that shape a free swing (the terrain and seeds do not)."""


@functools.lru_cache(maxsize=64)
def _epsilon(key: str, swings: int, margin: float) -> tuple[tuple[str, float], ...]:
    from hexa.calibration import calibrate
    from hexa.runtime import run

    overrides = {**json.loads(key), "backend.sim.terrain.name": "flat"}

    async def main(robot: Robot) -> tuple[tuple[str, float], ...]:
        result = await calibrate(robot, swings=swings, margin=margin)
        return tuple(sorted(result.epsilon_ticks.items()))

    eps: tuple[tuple[str, float], ...] = run(main, hexa_config(overrides, 0))
    return eps


def calibrated_epsilon(overrides: dict[str, Any], swings: int = 1,
                       margin: float = MARGIN_TICKS) -> dict[str, float]:
    """ε per leg for the setup ``overrides`` describe (see the module docstring)."""
    shaping = {k: v for k, v in overrides.items() if k.startswith(CALIBRATION_KEYS)}
    return dict(_epsilon(json.dumps(shaping, sort_keys=True), swings, margin))


def calibration_run(config: dict[str, Any], seed: int) -> dict[str, Any]:
    """The run :func:`walk_spec` makes of a walk's calibration: ``config`` holds the setup's
    ``hexa`` overrides, ``swings`` and ``margin``; returns ``{"epsilon_ticks": {leg: ε}}``
    (the seed is unused: the free swings are on flat ground)."""
    return {"epsilon_ticks": calibrated_epsilon(dict(config["hexa"]), int(config["swings"]),
                                                float(config["margin"]))}


TICK_CPU_S = 5.3e-4
"""Rough CPU time of one control tick of a walk on the twin [s] (for :func:`walk_cost`)."""
SIM_CPU = 0.028
"""Rough CPU time per simulated second besides the ticks: the physics [s/s]."""


def expected_walk_s(overrides: dict[str, Any], limits: dict[str, Any]) -> float:
    """A rough guess of a walk's simulated duration from its limits and the tripod's timing
    (two groups a cycle, each up, forward, settle, most of t_des down, level)."""
    def value(key: str, default: float) -> float:
        return float(overrides.get(key, default))

    params = overrides.get("gait.params") or {}
    group_s = (value("gait.swing_up_s", 0.15) + value("gait.swing_forward_s", 0.25)
               + float(params.get("settle_s", 0.15)) + 0.6 * value("gait.t_des_s", 0.5)
               + value("gait.leveling_s", 0.3))
    cycle_s = 2 * group_s
    guesses = [float(limits["duration_s"])] if limits.get("duration_s") else []
    if limits.get("gait_cycles"):
        guesses.append(float(limits["gait_cycles"]) * cycle_s)
    if limits.get("distance_m"):
        guesses.append(float(limits["distance_m"]) / max(value("gait.stride_m", 0.04), 1e-3)
                       * cycle_s)
    return min(guesses) if guesses else 60.0


def walk_cost(config: dict[str, Any]) -> float:
    """A walk run's expected CPU time [s], roughly: what the scheduler orders runs by."""
    overrides = config.get("hexa", {})
    walk_s = expected_walk_s(overrides, dict(config.get("limits", {})))
    t_con_s = float(overrides.get("gait.t_con_ms", 4.0)) / 1000.0
    return 1.0 + walk_s * (SIM_CPU + TICK_CPU_S / t_con_s)


def walk_spec(config: dict[str, Any], seed: int, label: str = "") -> RunSpec:
    """The :class:`RunSpec` of :func:`walk_run` for ``config`` and ``seed``, with its cost and,
    when it calibrates, the :func:`calibration_run` it needs."""
    needs = None
    calib = config.get("calibrate")
    if calib:
        overrides = dict(config.get("hexa", {}))
        shaping = {k: v for k, v in overrides.items() if k.startswith(CALIBRATION_KEYS)}
        needs = RunSpec(
            f"{__name__}:calibration_run",
            {"hexa": shaping, "swings": int(calib.get("swings", 1)),
             "margin": float(calib.get("margin", MARGIN_TICKS))},
            0, f"calibrate {label}".strip(), cost=2.0,
        )
    return RunSpec(f"{__name__}:walk_run", config, seed, label, cost=walk_cost(config),
                   needs=needs)


def walk_run(config: dict[str, Any], seed: int) -> dict[str, Any]:
    """One walk (see the module docstring). ``config``: ``hexa`` (dotted overrides),
    ``limits`` (``duration_s``/``distance_m``/``gait_cycles``), ``window_s``,
    ``calibrate`` (None, or ``{"swings": N}`` with an optional ``"margin"`` in ticks) and
    ``epsilon_ticks`` (that calibration's result, when it was run beforehand)."""
    from hexa.runtime import run

    overrides = dict(config.get("hexa", {}))
    epsilon: dict[str, float] | None = None
    if config.get("calibrate") and config.get("epsilon_ticks") is not None:
        epsilon = dict(config["epsilon_ticks"])
        overrides["calibration.epsilon_ticks"] = epsilon
    elif config.get("calibrate"):
        calib = config["calibrate"]
        epsilon = calibrated_epsilon(overrides, int(calib.get("swings", 1)),
                                     float(calib.get("margin", MARGIN_TICKS)))
        overrides["calibration.epsilon_ticks"] = epsilon
    cfg = hexa_config(overrides, seed)
    limits = dict(config.get("limits", {}))
    window_s = float(config.get("window_s", 5.0))

    async def main(robot: Robot) -> dict[str, Any]:
        await robot.stand_up()
        robot.backend.drain_imu()
        sampler = _Sampler(robot)
        remove = robot.loop.add_listener(sampler)
        heading = robot.heading()
        start = robot.backend.trunk_pose()
        reason = "done"
        try:
            await robot.walk(**limits)
        except HexaError as exc:
            reason = f"fault: {exc}"
        finally:
            remove()
            sampler.finish()
        fell = robot.backend.fell()
        return {
            "epsilon_ticks": epsilon,
            "reason": "fell" if fell and reason == "done" else reason,
            "fell": fell,
            "gait_cycles": robot.progress.cycles,
            "foot_strikes": robot.progress.foot_strikes,
            "contact": (None if robot.contact_truth is None
                        else robot.contact_truth.summary().as_dict()),
            **_motion_figures(sampler, heading, limits.get("distance_m"), window_s),
            **_track_figures(start, robot.backend.trunk_pose(), heading),
            **_imu_figures(sampler),
        }

    result: dict[str, Any] = run(main, cfg)
    return result
