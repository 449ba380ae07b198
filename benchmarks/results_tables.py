"""Print docs/results.md's tables of Fig. 5, Table 1 and the sweep from their JSON files.

Every number in those tables is read from what ``hexa experiment`` wrote; this prints them as
Markdown so the page is filled from the JSON, not copied by hand.

Usage: ``.venv/bin/python benchmarks/results_tables.py [DIR]`` (default ``docs/results``).
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
PAPER = {(4, 1.0): (58.6, 3.6), (48, 1.0): (62.3, 3.4), (4, 0.5): (47.3, 4.7),
         (48, 0.5): (83.1, 2.9)}


def _contact(objects: list[dict[str, Any] | None]) -> str:
    """strikes / true / false / missed summed over runs."""
    got = [c for c in objects if c]
    keys = ("strikes", "true", "false", "missed")
    return " / ".join(str(sum(int(c[k]) for c in got)) for k in keys)


def _f(value: float | None, digits: int = 1, scale: float = 1.0) -> str:
    return "–" if value is None else f"{value * scale:.{digits}f}"


def _five(values: list[float]) -> str:
    return f"{values[0]:.2f} … {values[4]:.2f}".replace("-", "−")


def fig5(doc: dict[str, Any]) -> list[str]:
    lines = ["| cell (t_con, t_des) | roll IQR [°] | roll min…max | roll σ | pitch IQR | "
             "pitch min…max | pitch σ | acc_z IQR [m/s²] | acc_z σ | ε [ticks] | "
             "contact: strikes / true / false / missed |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for c in doc["cells"]:
        eps = c.get("epsilon_ticks") or {}
        lines.append(
            f"| {c['t_con_ms']} ms, {c['t_des_s']:g} s | {c['roll'][3] - c['roll'][1]:.2f} | "
            f"{_five(c['roll'])} | {c['roll_std']:.2f} | {c['pitch'][3] - c['pitch'][1]:.2f} | "
            f"{_five(c['pitch'])} | {c['pitch_std']:.2f} | "
            f"{c['acc_z'][3] - c['acc_z'][1]:.2f} | {c['acc_z_std']:.2f} | "
            f"{_eps(eps)} | {_contact([c.get('contact')])} |")
    return lines


def _eps(eps: dict[str, float]) -> str:
    if not eps:
        return "–"
    low, high = min(eps.values()), max(eps.values())
    return f"{low:g}" if low == high else f"{low:g}–{high:g}"


def table1(doc: dict[str, Any]) -> list[str]:
    cells = doc["cells"]
    head = " | ".join(f"t_des {c['t_des_s']:g} s, t_con {c['t_con_ms']} ms" for c in cells)
    rows: list[tuple[str, list[str]]] = []
    paper = [PAPER.get((c["t_con_ms"], c["t_des_s"]), (None, None)) for c in cells]
    rows.append(("paper: traverse time [s]", [_f(p[0]) for p in paper]))
    rows.append(("paper: velocity [cm/s]", [_f(p[1]) for p in paper]))
    twin, spread, crossed, falls, yaw, lateral, att, contact, delay, eps = (
        [], [], [], [], [], [], [], [], [], [])
    for c, p in zip(cells, paper, strict=True):
        pr = c["per_run"]
        done = [t for t, fell in zip(pr["traverse_time_s"], pr["fell"], strict=True)
                if t is not None and not fell]
        mean = c["traverse_time_s"]
        rel = "" if mean is None or p[0] is None else f" ({100 * (mean / p[0] - 1):+.0f} %)"
        twin.append(f"{_f(mean)}{rel}")
        spread.append(f"{min(done):.1f}–{max(done):.1f} ({statistics.pstdev(done):.1f})"
                      if done else "–")
        crossed.append(f"{len(done)}/{c['runs']}")
        falls.append(f"{c['fell']} / {c['incomplete']}")
        ok = [i for i, (t, fell) in enumerate(zip(pr["traverse_time_s"], pr["fell"],
                                                   strict=True)) if t is not None and not fell]
        yaws = [abs(pr["yaw_deg"][i]) for i in ok if pr["yaw_deg"][i] is not None]
        lats = [abs(pr["lateral_m"][i]) for i in ok if pr["lateral_m"][i] is not None]
        yaw.append(_f(max(yaws) if yaws else None))
        lateral.append(_f(max(lats) if lats else None, 3))
        att.append(f"{statistics.fmean(pr['roll_deg_std']):.1f} / "
                   f"{statistics.fmean(pr['pitch_deg_std']):.1f}")
        contact.append(_contact(pr["contact"]))
        delays = [x["delay_ms_median"] for x in pr["contact"] if x and x["delay_ms_median"]]
        delay.append(_f(statistics.median(delays) if delays else None, 0))
        eps.append(_eps(c.get("epsilon_ticks") or {}))
    rows += [
        ("twin: traverse time [s] (mean of crossings)", twin),
        ("twin: range (sd) [s]", spread),
        ("twin: velocity [cm/s] (5 s windows)", [_f(c["velocity_m_s"], 2, 100) for c in cells]),
        ("twin: crossed without a fall", crossed),
        ("twin: falls / incomplete", falls),
        ("twin: \\|yaw\\| at the end [°] (max of crossings)", yaw),
        ("twin: \\|lateral\\| at the end [m] (max of crossings)", lateral),
        ("twin: roll σ / pitch σ [°] (mean)", att),
        ("contact: strikes / true / false / missed", contact),
        ("contact: delay median [ms] (median of runs)", delay),
        ("ε [ticks]", eps),
    ]
    lines = [f"| | {head} |", "| --- |" + " --- |" * len(cells)]
    lines += [f"| {name} | {' | '.join(values)} |" for name, values in rows]
    lines.append("")
    lines.append(f"speed-up (48 ms, 1 s) → (4 ms, 0.5 s): {_f(doc.get('speedup'), 2)}×")
    for c in cells:
        pr = c["per_run"]
        runs = ", ".join(
            "fell" if fell else ("stalled" if t is None else f"{t:.1f}")
            for t, fell in zip(pr["traverse_time_s"], pr["fell"], strict=True))
        lines.append(f"- {c['t_con_ms']} ms · {c['t_des_s']:g} s: {runs}")
    return lines


def sweep(doc: dict[str, Any]) -> list[str]:
    config = doc["config"]
    t_cons = config["t_con_ms"]
    lines = ["| velocity [cm/s] / spread [°] / false strikes | "
             + " | ".join(f"{t} ms" for t in t_cons) + " |",
             "| --- |" + " --- |" * len(t_cons)]
    for detector in config["detectors"]:
        for t_des in config["t_des_s"]:
            cells = {g["t_con_ms"]: g for g in doc["grid"]
                     if g["detector"] == detector and g["t_des_s"] == t_des}
            values = []
            for t in t_cons:
                g = cells[t]
                c = g.get("contact") or {}
                missed = f" ({c['missed']} missed)" if c.get("missed") else ""
                mark = " fell" if g["fell"] else ""
                values.append(f"{100 * g['velocity_m_s']:.1f} / {g['stability_deg']:.2f} / "
                              f"{c.get('false', '–')} of {c.get('strikes', '–')}{missed}{mark}")
            lines.append(f"| {detector}, t_des {t_des:g} s | {' | '.join(values)} |")
    delays = {(g["detector"], g["t_des_s"], g["t_con_ms"]): (g.get("contact") or {}).get(
        "delay_ms_median") for g in doc["grid"]}
    lines.append("")
    lines.append("median delay first contact → strike [ms]: " + "; ".join(
        f"{d} t_des {td:g}: " + " / ".join(_f(delays[(d, td, t)], 0) for t in t_cons)
        for d in config["detectors"] for td in config["t_des_s"]))
    return lines


def main() -> int:
    folder = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "results"
    for name, make in (("fig5", fig5), ("table1", table1), ("sweep", sweep)):
        path = folder / f"{name}.json"
        if not path.is_file():
            continue
        print(f"## {name}\n")
        print("\n".join(make(json.loads(path.read_text()))))
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
