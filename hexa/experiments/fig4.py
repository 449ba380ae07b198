"""Fig. 4: one leg swings down onto an obstacle; position error, peak error and detection delay.

The twin's single-leg rig (trunk held, a post stopping the femur at 500 ticks) swings the femur
700 → 300 in t_des = 1 s through the real Bus over the twin's loopback in virtual time, at each
t_con of the figure. Per t_con, a run

1. calibrates ε the paper's way: the same swing with the post out of the way (under another
   leg), ε = median |read − set point| + 3 ticks;
2. swings onto the post, reading the femur every step, and notes the first physical contact of
   the foot (MuJoCo contacts, checked every physics step) and the first step whose error
   exceeds ε (the detected strike, at the moment its read came back).

Reported per t_con: the peak |error| up to the detecting step, and the detection delay from
first contact to the detected strike. Where the contact falls between two ticks decides much
of the delay, so ``runs`` swings per t_con move the post by offsets spread evenly over
±``contact_jitter_ticks`` (one run: the paper's 500 exactly) and the figures are their means.
"""

from __future__ import annotations

import functools
import json
import statistics
from pathlib import Path
from typing import Any

from hexa.config.robot import RobotDescription
from hexa.config.sim import SimConfig, TerrainConfig
from hexa.experiments.runner import Result, RunSpec
from hexa.experiments.swing import SwingTrace, hold_then_swing, swing_plan
from hexa.sim.twin import Twin
from hexa.sim.virtual_time import run_virtual
from hexa.sim.world import World

NAME = "fig4"
DEFAULTS: dict[str, Any] = {
    "t_con_ms": [4, 16, 32, 48],
    "t_des_s": 1.0,
    "start_tick": 700,
    "end_tick": 300,
    "contact_tick": 500,
    "leg": "lm",
    "calibration_leg": "lf",
    "epsilon_margin_ticks": 3.0,
    "contact_jitter_ticks": 10,
    "settle_s": 1.0,
    "runs": 5,
}


def offsets(runs: int, jitter: int) -> list[int]:
    """Post offsets [ticks] of ``runs`` swings, spread evenly over ±``jitter``."""
    if runs == 1:
        return [0]
    return [round(-jitter + 2 * jitter * i / (runs - 1)) for i in range(runs)]


def plan(config: dict[str, Any], seed: int) -> list[RunSpec]:
    return [
        RunSpec(f"{__name__}:run",
                {**config, "t_con_ms": t, "post_offset_ticks": off},
                seed, f"t_con={t}ms post={config['contact_tick'] + off}")
        for t in config["t_con_ms"]
        for off in offsets(int(config["runs"]), int(config["contact_jitter_ticks"]))
    ]


class ContactWatch:
    """The twin's ``advance`` callback, stepping one physics step at a time and noting when
    ``leg``'s foot first touches anything."""

    def __init__(self, world: World, leg: str) -> None:
        self.world = world
        self.leg = leg
        self.first: float | None = None
        """World time of the first step ending in contact [s]."""

    def advance(self, t: float) -> None:
        world = self.world
        while world.time < t - 1e-12:
            world.step()
            if self.first is None and world.foot_contacts()[self.leg]:
                self.first = world.time


def _swing(config: dict[str, Any], seed: int, post_leg: str,
           post_tick: int) -> tuple[SwingTrace, float | None]:
    robot = RobotDescription()
    params = {"leg": post_leg, "start_tick": config["start_tick"], "end_tick": config["end_tick"],
              "contact_tick": post_tick}
    sim = SimConfig(seed=seed, terrain=TerrainConfig(name="rig", params=params))
    twin = Twin(robot, sim)
    rig: Any = twin.world.terrain
    coxa, _, tibia = rig.ticks(robot, config["start_tick"])
    swing = swing_plan(robot, config["leg"], (config["start_tick"], config["end_tick"]),
                       coxa, tibia, float(config["t_des_s"]), float(config["t_con_ms"]) / 1e3)
    watch = ContactWatch(twin.world, config["leg"])
    trace = run_virtual(
        hold_then_swing(twin.transport(), robot, swing, settle_s=float(config["settle_s"])),
        advance=watch.advance,
    )
    contact = None if watch.first is None else round(watch.first - trace.origin, 9)
    return trace, contact


@functools.lru_cache(maxsize=16)
def _calibrate(key: str, seed: int) -> tuple[float, bool]:
    """ε = median free-swing |error| + margin, and whether the free swing touched anything."""
    config = json.loads(key)
    free, contact = _swing(config, seed, config["calibration_leg"], config["contact_tick"])
    errors = [abs(e) for e in free.errors() if e is not None]
    return statistics.median(errors) + float(config["epsilon_margin_ticks"]), contact is not None


def run(config: dict[str, Any], seed: int) -> Result:
    """One t_con: calibration swing, then the swing onto the post (see the module docstring)."""
    free_config = {k: v for k, v in config.items() if k != "post_offset_ticks"}
    epsilon, free_contact = _calibrate(json.dumps(free_config, sort_keys=True), seed)
    post = int(config["contact_tick"]) + int(config.get("post_offset_ticks", 0))
    trace, contact = _swing(config, seed, config["leg"], post)
    errors = trace.errors()
    detected = next((k for k, e in enumerate(errors) if e is not None and abs(e) > epsilon), None)
    upto = errors if detected is None else errors[: detected + 1]
    peak = max(abs(e) for e in upto if e is not None)
    strike_s = None if detected is None else trace.done[detected]
    delay = None if strike_s is None or contact is None else round(strike_s - contact, 9)
    return {
        "t_con_ms": config["t_con_ms"],
        "epsilon_ticks": epsilon,
        "contact_tick": post,
        "free_swing_contact": free_contact,
        "contact_s": contact,
        "strike_s": strike_s,
        "strike_step": None if detected is None else detected + 1,
        "peak_error_ticks": peak,
        "detection_delay_s": delay,
        "t_s": trace.t,
        "read_s": trace.done,
        "set_point": trace.set_point,
        "position": trace.position,
        "error": errors,
    }


def _mean(values: list[float | None]) -> float | None:
    known = [v for v in values if v is not None]
    return round(statistics.fmean(known), 9) if known else None


def reduce(config: dict[str, Any], results: list[Result]) -> dict[str, Any]:
    groups = [[r for r in results if r["t_con_ms"] == t] for t in config["t_con_ms"]]
    per_run = ("contact_tick", "peak_error_ticks", "detection_delay_s", "contact_s", "strike_s",
               "free_swing_contact")
    # the trace shown is the swing onto the paper's post (offset 0, or the middle one)
    shown = [g[len(g) // 2] for g in groups]
    return {
        "t_con_ms": list(config["t_con_ms"]),
        "peak_error_ticks": [_mean([r["peak_error_ticks"] for r in g]) for g in groups],
        "detection_delay_s": [_mean([r["detection_delay_s"] for r in g]) for g in groups],
        "undetected": [sum(r["strike_s"] is None for r in g) for g in groups],
        "epsilon_ticks": [g[0]["epsilon_ticks"] for g in groups],
        "per_run": [{k: [r[k] for r in g] for k in per_run} for g in groups],
        "traces": [{k: r[k] for k in ("t_con_ms", "contact_tick", "contact_s", "strike_s",
                                      "read_s", "set_point", "position", "error")}
                   for r in shown],
    }


def _error_panel(ax: Any, doc: dict[str, Any]) -> None:
    for trace, eps in zip(doc["traces"], doc["epsilon_ticks"], strict=True):
        points = [(t, e) for t, e in zip(trace["read_s"], trace["error"], strict=True)
                  if e is not None]
        (line,) = ax.plot([p[0] for p in points], [p[1] for p in points], linewidth=1.2,
                          label=f"t_con = {trace['t_con_ms']} ms (ε = {eps:.0f})")
        ax.axhline(eps, color=line.get_color(), linestyle=":", linewidth=0.8)
        if trace["contact_s"] is not None:
            ax.axvline(trace["contact_s"], color=line.get_color(), linestyle="--", linewidth=0.8)
        strike = trace["strike_s"]
        if strike is not None:
            k = trace["read_s"].index(strike)
            ax.plot([strike], [trace["error"][k]], "o", color=line.get_color())


def plot(doc: dict[str, Any], out_dir: Path) -> list[Path]:
    from hexa.experiments import plots

    fig, axes = plots.grid(1, 2, 11.0, 4.0)
    contacts = [t["contact_s"] for t in doc["traces"] if t["contact_s"] is not None]
    peak = max(p for p in doc["peak_error_ticks"] if p is not None)
    for ax, zoom in ((axes[0][0], False), (axes[0][1], True)):
        ax.grid(True, alpha=0.3)
        _error_panel(ax, doc)
        ax.set_xlabel("time since swing-down start [s]")
        ax.set_ylabel("position error read − set point [ticks]")
        if zoom:
            ax.set_xlim(min(contacts, default=0.5) - 0.15, max(contacts, default=0.5) + 0.1)
            ax.set_ylim(0, 1.6 * peak)
            ax.set_title("around the contact (- - first contact, ● detected strike, ⋯ ε)")
        else:
            ax.set_title("Swing-down onto an obstacle at 500 ticks")
            ax.legend(fontsize=8, loc="upper left")
    files = [plots.save(fig, out_dir / "fig4.png")]

    fig, axes = plots.grid(1, 2, 8.0, 3.2)
    labels = [str(t) for t in doc["t_con_ms"]]
    axes[0][0].bar(labels, doc["peak_error_ticks"], color="tab:blue")
    axes[0][0].set_ylabel("peak |error| before detection [ticks]")
    delays = [1e3 * d if d is not None else 0.0 for d in doc["detection_delay_s"]]
    axes[0][1].bar(labels, delays, color="tab:orange")
    axes[0][1].set_ylabel("detection delay [ms]")
    for ax in axes[0]:
        ax.set_xlabel("t_con [ms]")
        ax.grid(True, axis="y", alpha=0.3)
    files.append(plots.save(fig, out_dir / "fig4_summary.png"))
    return files
