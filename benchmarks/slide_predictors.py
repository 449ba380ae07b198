"""Can the robot predict its stance tripod's slide from what it senses? Fitted on some terrain
seeds, judged on others.

Each run walks ``config/sim-rough.yaml`` through :func:`hexa.runtime.runner.session` (what
``hexa run`` does), as ``benchmarks/track_drift.py`` does, and takes one sample per step (from
one body shift's end, :class:`~hexa.events.LevelingDone`, to the next). The *target* is the
twin's truth: the stance tripod's slide across the start heading in that step (the mean
displacement of the three feet that did not swing, ``slide`` in ``track_drift.py``). The
*predictors* are what the robot has when the step starts, nothing of the twin:

- ``cross_slope``: the slope to the left of the plane through the stance feet's footholds (the
  odometry's, each placed by the kinematics of its read joints at its strike), in the trunk's
  heading frame; ``fwd_slope`` the same forwards;
- ``middle_rise``: the lone middle stance foot's foothold height above the mean of the other two
  stance footholds [m];
- ``roll``, ``pitch``: the IMU's trunk attitude [rad];
- ``tripod``: +1 when the lone middle stance foot is the left one (``lm``), −1 the right;
- ``robot``: all of the above in one linear fit.

One predictor the robot does *not* have is fitted beside them as a bound: ``feet_spread``, the
lone middle stance foot's true displacement across less the mean of the other two in the step —
how the stance triangle deforms, which is all that exact joint encoders could tell of the feet
moving (they see the feet relative to each other, never the tripod moving as a whole).

Each predictor gets an ordinary least-squares fit (with an intercept) to the steps of the
``--train`` seeds and is judged on the ``--test`` seeds: R² per step, and per seed the sum of
the predicted slide against the true one (the part of the lateral offset a track estimate
adding the prediction would recover). Beside them, on the ``--test`` seeds, the trunk's
displacement across from the IMU's accelerometer integrated twice (:func:`accelerometer`)
against the true one. Runs one after the other (one CPU-heavy job).

Usage: ``.venv/bin/python benchmarks/slide_predictors.py [--train 10-19] [--test 0-9]
[--json FILE]``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from track_drift import CONFIG, _seeds

ROBOT = ("cross_slope", "fwd_slope", "middle_rise", "roll", "pitch", "tripod")
PREDICTORS = (*ROBOT, "robot", "feet_spread")
GRAVITY = 9.81


def record(seed: int) -> dict[str, Any]:
    """Walk terrain ``seed``: the per-tick truth of the stance feet, the phases, and at each
    body shift's end the odometry's footholds and trunk pose and the IMU's attitude."""
    from hexa.events import Event, LevelingDone, PhaseChange
    from hexa.runtime.robot import Robot
    from hexa.runtime.runner import run, session

    ticks: list[tuple[float, list[tuple[float, float]]]] = []
    imu: list[tuple[float, float, tuple[float, float], Any, Any]] = []
    swings: list[tuple[float, str]] = []
    downs: list[float] = []
    shifts: list[dict[str, Any]] = []
    start: dict[str, float] = {}

    async def main(robot: Robot) -> dict[str, Any]:
        world = robot.backend.twin.world  # type: ignore[union-attr]
        feet = list(world.rm.foot_geoms)
        ctx = robot.context

        def snap(tick: Any) -> None:
            ticks.append((tick.time, [tuple(world.data.geom_xpos[g][:2]) for g in feet]))
            reading = ctx.imu.latest() if ctx.imu is not None else None
            if reading is not None and reading.acc is not None:
                imu.append((tick.time, float(world.data.time), world.trunk_xy(), reading.quat,
                            reading.acc))

        def tap(event: Event) -> None:
            if isinstance(event, PhaseChange) and event.phase == "swing_up" and event.leg:
                swings.append((event.time, event.leg))
            elif isinstance(event, PhaseChange) and event.phase == "swing_down":
                downs.append(event.time)
            elif isinstance(event, LevelingDone):
                reading = ctx.imu.latest() if ctx.imu is not None else None
                roll, pitch = reading.roll_pitch_yaw[:2] if reading is not None else (0.0, 0.0)
                shifts.append({"time": event.time, "feet": dict(ctx.odometry.feet),
                               "body": ctx.odometry.body.as_tuple(), "roll": roll,
                               "pitch": pitch})

        def started(robot: Robot) -> None:
            start["heading"] = robot.heading()
            robot.loop.add_listener(snap)
            ctx.events.add_tap(tap)

        summary = await session(robot, on_started=started)
        return {"legs": list(world.rm.legs), "lateral_m": summary.lateral_m}

    out = run(main, CONFIG, overrides={"backend.sim.seed": seed})
    out.update(seed=seed, heading=start["heading"], ticks=ticks, swings=swings, shifts=shifts,
               imu=imu, downs=downs)
    return out


def samples(rec: dict[str, Any]) -> list[dict[str, float]]:
    """One row per step: the predictors at its start and its true stance slide [m]."""
    legs: list[str] = rec["legs"]
    h = rec["heading"]
    across = np.array([-math.sin(h), math.cos(h)])
    t = np.array([row[0] for row in rec["ticks"]])
    feet = np.array([row[1] for row in rec["ticks"]]) @ across  # tick, leg
    rows = []
    for a, b in itertools.pairwise(rec["shifts"]):
        group = {leg for time, leg in rec["swings"] if a["time"] <= time < b["time"]}
        stance = [leg for leg in legs if leg not in group]
        middle = next((leg for leg in stance if leg in ("lm", "rm")), None)
        if len(stance) != 3 or middle is None:
            continue
        i, j = np.searchsorted(t, [a["time"], b["time"]])
        moved = {leg: float(feet[j, legs.index(leg)] - feet[i, legs.index(leg)])
                 for leg in stance}
        pair = [leg for leg in stance if leg != middle]
        x, y, _, _, _, yaw = a["body"]
        c, s = math.cos(yaw), math.sin(yaw)
        local = {leg: ((p[0] - x) * c + (p[1] - y) * s, -(p[0] - x) * s + (p[1] - y) * c, p[2])
                 for leg, p in a["feet"].items() if leg in stance}
        pts = np.array([local[leg] for leg in stance])
        try:
            fwd, left, _ = np.linalg.solve(np.c_[pts[:, :2], np.ones(3)], pts[:, 2])
        except np.linalg.LinAlgError:
            fwd = left = 0.0
        rows.append({
            "seed": rec["seed"], "slide": float(np.mean(list(moved.values()))),
            "cross_slope": float(left), "fwd_slope": float(fwd),
            "middle_rise": local[middle][2] - float(np.mean([local[leg][2] for leg in pair])),
            "roll": float(a["roll"]), "pitch": float(a["pitch"]),
            "tripod": 1.0 if middle == "lm" else -1.0,
            "feet_spread": moved[middle] - float(np.mean([moved[leg] for leg in pair])),
        })
    return rows


def accelerometer(rec: dict[str, Any]) -> list[tuple[float, float]]:
    """Per step, the trunk's displacement across the start heading from the IMU as the gait
    reads it (one sample a control tick): its specific force turned to the world by its
    orientation, less gravity, integrated twice from one step's swing-down start to the next
    (the trunk nearly still then), the velocity zero at both ends (a constant bias removed with
    it); beside it the true displacement [m]."""
    h = rec["heading"]
    across = np.array([-math.sin(h), math.cos(h)])
    rows = rec["imu"]
    if len(rows) < 2:
        return []
    loop_t = np.array([row[0] for row in rows])
    t = np.array([row[1] for row in rows])  # the twin's time of each sample
    lateral = np.array([row[2] for row in rows]) @ across
    acc = np.array([_rotate(row[3], row[4]) for row in rows])[:, :2] @ across
    dt = np.diff(t, prepend=t[0])
    starts = []
    for a, b in itertools.pairwise([s["time"] for s in rec["shifts"]]):
        first = min((time for time in rec["downs"] if a <= time < b), default=None)
        if first is not None:
            starts.append(first)
    index = np.searchsorted(loop_t, starts)
    out = []
    for i, j in itertools.pairwise(index):
        if j - i < 2:
            continue
        v = np.cumsum(acc[i + 1:j + 1] * dt[i + 1:j + 1])
        v -= v[-1] * (t[i + 1:j + 1] - t[i]) / (t[j] - t[i])
        out.append((float(np.sum(v * dt[i + 1:j + 1])), float(lateral[j] - lateral[i])))
    return out


def _rotate(q: tuple[float, float, float, float], v: tuple[float, float, float]) -> Any:
    w, x, y, z = q
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    return r @ np.asarray(v) - np.array([0.0, 0.0, GRAVITY])


def _design(rows: list[dict[str, float]], name: str) -> Any:
    cols = ROBOT if name == "robot" else (name,)
    return np.array([[row[k] for k in cols] + [1.0] for row in rows])


def judge(train: list[dict[str, float]], test: list[dict[str, float]]) -> dict[str, Any]:
    """Each predictor fitted on ``train``, judged on ``test`` (module docstring)."""
    y_train = np.array([row["slide"] for row in train])
    y = np.array([row["slide"] for row in test])
    seeds = sorted({int(row["seed"]) for row in test})
    true_sum = {s: float(sum(row["slide"] for row in test if row["seed"] == s)) for s in seeds}
    out: dict[str, Any] = {}
    for name in PREDICTORS:
        w, *_ = np.linalg.lstsq(_design(train, name), y_train, rcond=None)
        p = _design(test, name) @ w
        r2 = 1.0 - float(np.sum((y - p) ** 2) / np.sum((y - y.mean()) ** 2))
        pred_sum = {s: float(sum(p[k] for k, row in enumerate(test) if row["seed"] == s))
                    for s in seeds}
        left = [true_sum[s] - pred_sum[s] for s in seeds]
        out[name] = {"weights": [round(float(v), 5) for v in w], "r2": round(r2, 3),
                     "predicted_cm": {s: round(100 * pred_sum[s], 1) for s in seeds},
                     "rms_left_cm": round(100 * float(np.sqrt(np.mean(np.square(left)))), 1)}
    out["true_cm"] = {s: round(100 * v, 1) for s, v in true_sum.items()}
    out["rms_true_cm"] = round(100 * float(np.sqrt(np.mean(np.square(list(true_sum.values()))))),
                               1)
    out["step_sd_mm"] = round(1000 * float(np.std(y)), 2)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train", default="10-19", help="terrain seeds to fit on")
    parser.add_argument("--test", default="0-9", help="terrain seeds to judge on")
    parser.add_argument("--json", type=Path, help="write the fits and per-seed sums here")
    args = parser.parse_args()
    rows: dict[str, list[dict[str, float]]] = {}
    integrated: list[tuple[float, float]] = []
    for part in ("train", "test"):
        rows[part] = []
        for seed in _seeds(getattr(args, part)):
            rec = record(seed)
            rows[part].extend(samples(rec))
            if part == "test":
                integrated.extend(accelerometer(rec))
            print(f"{part} seed {seed}: {len(rows[part])} steps", flush=True)
    result = judge(rows["train"], rows["test"])
    est, true = np.array(integrated).T if integrated else (np.zeros(1), np.zeros(1))
    result["accelerometer"] = {
        "steps": len(integrated), "rms_error_mm": round(1000 * float(np.sqrt(np.mean(
            (est - true) ** 2))), 1), "true_sd_mm": round(1000 * float(np.std(true)), 1)}
    print(f"held-out steps: {len(rows['test'])}, slide sd {result['step_sd_mm']} mm a step; "
          f"per-seed slide rms {result['rms_true_cm']} cm")
    print("predictor      R² per step   per-seed slide rms left [cm]")
    for name in PREDICTORS:
        r = result[name]
        print(f"{name:13s}  {r['r2']:+.3f}        {r['rms_left_cm']:.1f}")
    acc = result["accelerometer"]
    print(f"accelerometer, integrated twice over {acc['steps']} held-out steps: "
          f"{acc['rms_error_mm']} mm rms error across, the true step {acc['true_sd_mm']} mm sd")
    if args.json is not None:
        args.json.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
