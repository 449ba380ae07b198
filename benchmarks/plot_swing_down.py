"""Regenerate docs/img/adaptive-swing-down.png: one swing-down of a twin run, step by step.

Walks ``config/sim-rough.yaml`` on flat ground on the twin, once with each contact detector:
``predictive`` (the config's, with its calibrated thresholds) and ``position-error`` (its
thresholds calibrated here first with :func:`hexa.calibration.calibrate`, the paper's rule).
For the first swing-down of leg ``--leg`` that ends in a foot strike, it plots the femur's set
points (the eq. 1 staircase), the positions read back at every step, what the detector expected,
the ±ε band around it, the step the detector fired, and the step the twin's foot touched down.

Usage: ``.venv/bin/python benchmarks/plot_swing_down.py [--leg lf] [--out FILE]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "config" / "sim-rough.yaml"
FLAT = {"backend.sim.terrain": {"name": "flat"}}


def record(detector: str, leg: str) -> dict[str, Any]:
    """Calibrate (position-error) or take the config's ε (predictive), then walk one cycle and
    keep the steps of ``leg``'s first swing-down."""
    from hexa.calibration import calibrate
    from hexa.runtime.robot import Robot
    from hexa.runtime.runner import run

    overrides: dict[str, Any] = {**FLAT, "plugins.contact_detector": detector}
    if detector != "predictive":
        overrides["calibration.file"] = None

        async def cal(robot: Robot) -> float:
            return (await calibrate(robot, legs=[leg], swings=2)).epsilon_ticks[leg]

        overrides["calibration.epsilon_ticks"] = {leg: run(cal, CONFIG, overrides=overrides)}

    async def walk(robot: Robot) -> dict[str, Any]:
        await robot.stand_up()
        world = robot.backend.twin.world  # type: ignore[union-attr]
        det: Any = robot.detector
        steps: list[dict[str, float]] = []
        measure = det.errors

        def errors(step: Any) -> list[tuple[int, float, float, float]]:
            found = measure(step)
            if step.leg == leg and found and (not steps or step.k > steps[-1]["k"]):
                _, read, expected, _ = found[0]
                steps.append({
                    "k": step.k, "t": step.time, "set_point": step.set_points[1],
                    "read": read, "expected": expected, "contact": world.foot_contacts()[leg],
                })
            return found

        det.errors = errors
        await robot.walk(gait_cycles=1)
        return {"steps": steps, "eps": robot.config.calibration.epsilon(leg),
                "t_con_ms": robot.config.gait.t_con_ms, "t_des_s": robot.config.gait.t_des_s}

    data: dict[str, Any] = run(walk, CONFIG, overrides=overrides)
    data["detector"] = detector
    return data


def plot(runs: list[dict[str, Any]], leg: str, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(runs), figsize=(6 * len(runs), 4.2), squeeze=False)
    for ax, data in zip(axes[0], runs, strict=True):
        steps = data["steps"]
        t0 = steps[0]["t"]
        t = [(s["t"] - t0) * 1e3 for s in steps]
        eps = data["eps"]
        ax.step(t, [s["set_point"] for s in steps], where="post", label="set point", lw=1)
        ax.plot(t, [s["expected"] for s in steps], color="tab:green", lw=1, label="expected")
        ax.fill_between(t, [s["expected"] - eps for s in steps],
                        [s["expected"] + eps for s in steps], color="tab:green", alpha=0.2,
                        label=f"expected ± ε ({eps:g} ticks)")
        ax.plot(t, [s["read"] for s in steps], ".", ms=3, color="tab:red", label="read (femur)")
        touch = next((x for x, s in zip(t, steps, strict=True) if s["contact"]), None)
        if touch is not None:
            ax.axvline(touch, color="grey", ls=":", label="foot touches (twin)")
        ax.axvline(t[-1], color="black", ls="--", label="foot strike detected")
        ax.set_title(f"{data['detector']}: leg {leg}, t_con {data['t_con_ms']:g} ms, "
                     f"t_des {data['t_des_s']:g} s")
        ax.set_xlabel("time into the swing-down [ms]")
        ax.set_ylabel("femur [ticks]")
        ax.legend(fontsize=7)
        lo = min(min(s["read"], s["set_point"]) for s in steps[-40:]) - 10
        hi = max(max(s["read"], s["set_point"]) for s in steps[-40:]) + 10
        ax.set_xlim(t[max(0, len(t) - 40)], t[-1] + 10)
        ax.set_ylim(lo, hi)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--leg", default="lf")
    parser.add_argument("--out", default=str(ROOT / "docs" / "img" / "adaptive-swing-down.png"))
    args = parser.parse_args()
    runs = [record(d, args.leg) for d in ("predictive", "position-error")]
    for data in runs:
        s = data["steps"]
        touch = next((x["k"] for x in s if x["contact"]), None)
        error = abs(s[-1]["read"] - s[-1]["expected"])
        print(f"{data['detector']}: eps {data['eps']:g}, {len(s)} steps, touch at step {touch}, "
              f"strike at step {s[-1]['k']}, error then {error:.1f}")
    plot(runs, args.leg, Path(args.out))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
