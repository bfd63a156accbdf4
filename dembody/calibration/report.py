"""Calibration report: contour maps of the measured angles over particle friction x rolling friction
(Fig. 4-16), the target bands from the experiments, their intersection and the chosen pair
(Table 4-3, docs/reference_dissertation.md section 5).

Targets (experiment +- scatter of the dissertation): cylinder-lift angle 31.19 +- 2 deg; draw-down
shear angle 36.3 +- 1.5 deg and lower-box angle 32.8 +- 1.5 deg. A grid point is in the intersection
when every quantity measured there lies in its band; the chosen pair is the point of the intersection
with the smallest sum of squared deviations in units of the scatter (without an intersection: the
point with the smallest sum, flagged).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dembody.calibration.common import LOST_FRACTION_LIMIT
from dembody.calibration.sweep import load_results
from dembody.io.files import atomic_write_text, ensure_writable_folder


@dataclass(frozen=True)
class Target:
    """A measured quantity: result key, label, experiment [deg], scatter [deg], dissertation's simulation [deg]."""

    key: str
    label: str
    experiment: float
    scatter: float
    simulated: float


TARGETS: dict[str, list[Target]] = {
    "aor": [Target("angle", "cylinder-lift angle", 31.19, 2.0, 32.25)],
    "drawdown": [Target("shear_angle", "draw-down shear angle (upper box)", 36.3, 1.5, 37.25),
                 Target("lower_angle", "draw-down angle of repose (lower box)", 32.8, 1.5, 33.85)],
    "synthetic": [Target("angle", "synthetic angle", 20.0, 2.0, float("nan"))],
}


@dataclass
class QuantityGrid:
    """Values [deg] of one quantity on the grid (NaN where not yet run)."""

    target: Target
    frictions: list[float]
    rolling_frictions: list[float]
    values: np.ndarray  # [len(frictions), len(rolling_frictions)]
    source: str
    time_steps: np.ndarray | None = None  # dt [s] each value was measured with (NaN: not run)


def failed(result: dict) -> bool:
    """True for a run whose particles blew out of the test (lost fraction above LOST_FRACTION_LIMIT)."""
    lost, kept = result.get("particles_lost", 0) or 0, result.get("particles", 0) or 0
    return lost > LOST_FRACTION_LIMIT * max(1, lost + kept)


def grids_of(folder: str | Path) -> list[QuantityGrid]:
    """The quantity grids of one sweep folder; failed runs (`failed`) stay NaN."""
    spec, results = load_results(folder)
    results = {k: r for k, r in results.items() if not failed(r)}
    mus = sorted(set(spec["frictions"]))
    murs = sorted(set(spec["rolling_frictions"]))
    out = []
    for t in TARGETS[spec["study"]]:
        v = np.full((len(mus), len(murs)), np.nan)
        dts = np.full((len(mus), len(murs)), np.nan)
        for (mu, mur), r in results.items():
            if mu in mus and mur in murs and t.key in r and r[t.key] is not None:
                v[mus.index(mu), murs.index(mur)] = float(r[t.key])
                dts[mus.index(mu), murs.index(mur)] = float(r.get("config", {}).get("dt", np.nan))
        out.append(QuantityGrid(t, mus, murs, v, f"{spec['study']} ({spec['mode']}) in {folder}", dts))
    return out


def _at_rest(r: dict) -> bool | None:
    """Whether the column and the heap came to rest (None: not recorded; older results: from the
    simulated time, which reaches settle_max + lift + rest_max only when neither did)."""
    flags = [r.get(k) for k in ("column_at_rest", "heap_at_rest") if r.get(k) is not None]
    if flags:
        return all(flags)
    cfg = r.get("config", {})
    if "settle_max" in cfg and "rest_max" in cfg and "lift_time" in r and "simulated_time" in r:
        from dembody.calibration.cylinder_lift import CHECK_INTERVAL

        # Both phases at their maxima add up to settle_max + rest_max (to within one check interval).
        return r["simulated_time"] - r["lift_time"] < cfg["settle_max"] + cfg["rest_max"] - 0.5 * CHECK_INTERVAL
    return None


def point_table(folder: str | Path) -> list[dict]:
    """One row per stored point of a sweep folder: friction, rolling friction, the measured values,
    the time step used [s] and the ones that blew up before it, grains lost, wall time [s], failed."""
    spec, results = load_results(folder)
    rows = []
    for (mu, mur), r in sorted(results.items()):
        attempts = r.get("dt_attempts") or []
        rows.append({"friction": mu, "rolling_friction": mur,
                     **{t.key: r.get(t.key) for t in TARGETS[spec["study"]]},
                     "dt": r.get("config", {}).get("dt"),
                     "dt_blown_up": [a["dt"] for a in attempts if a.get("unstable")],
                     "particles_lost": r.get("particles_lost"), "wall_seconds": r.get("wall_seconds"),
                     "at_rest": _at_rest(r), "failed": failed(r)})
    return rows


def build_report(folders: list[str | Path], out: str | Path) -> dict:
    """Write report.json, report.png and report.md to `out` from the sweep `folders`; returns the summary."""
    from dembody.calibration.plots import plot_report

    grids = [g for f in folders for g in grids_of(f)]
    if not grids:
        raise ValueError("report: no sweep folders given")
    mus = sorted({m for g in grids for m in g.frictions})
    murs = sorted({m for g in grids for m in g.rolling_frictions})
    score = np.zeros((len(mus), len(murs)))
    inside = np.ones((len(mus), len(murs)), bool)
    measured = np.zeros((len(mus), len(murs)), bool)
    for g in grids:
        for i, mu in enumerate(g.frictions):
            for j, mur in enumerate(g.rolling_frictions):
                a, b = mus.index(mu), murs.index(mur)
                v = g.values[i, j]
                if math.isnan(v):
                    inside[a, b] = False
                    score[a, b] = np.inf
                    continue
                measured[a, b] = True
                dev = (v - g.target.experiment) / g.target.scatter
                score[a, b] += dev * dev
                inside[a, b] &= abs(dev) <= 1.0
    inside &= measured
    pool = np.where(inside, score, np.inf) if inside.any() else np.where(measured, score, np.inf)
    chosen = None
    if np.isfinite(pool).any():
        a, b = np.unravel_index(int(np.argmin(pool)), pool.shape)
        chosen = {"friction": mus[a], "rolling_friction": murs[b], "in_intersection": bool(inside.any()),
                  "angles": {g.target.key: _value_at(g, mus[a], murs[b]) for g in grids}}
    summary = {
        "grid": {"frictions": mus, "rolling_frictions": murs, "measured_points": int(measured.sum())},
        "quantities": [{"key": g.target.key, "label": g.target.label, "experiment": g.target.experiment,
                        "scatter": g.target.scatter, "dissertation_simulation": g.target.simulated,
                        "source": g.source, "points": int(np.isfinite(g.values).sum()),
                        "at_calibrated_point_0.3_0.4": _value_at(g, 0.3, 0.4)} for g in grids],
        "intersection": [{"friction": mus[a], "rolling_friction": murs[b]} for a, b in zip(*np.nonzero(inside))],
        "intersection_contains_0.3_0.4": bool(0.3 in mus and 0.4 in murs and inside[mus.index(0.3), murs.index(0.4)]),
        "chosen": chosen,
        "dissertation_choice": {"friction": 0.3, "rolling_friction": 0.4},
        "points": {str(f): point_table(f) for f in folders},
    }
    out = ensure_writable_folder(out)
    plot_report(grids, mus, murs, inside, chosen, out / "report.png")
    atomic_write_text(out / "report.json", json.dumps(summary, indent=2) + "\n")
    atomic_write_text(out / "report.md", _markdown(summary))
    return summary


def _value_at(g: QuantityGrid, mu: float, mur: float) -> float | None:
    if mu in g.frictions and mur in g.rolling_frictions:
        v = g.values[g.frictions.index(mu), g.rolling_frictions.index(mur)]
        return None if math.isnan(v) else float(v)
    return None


def _markdown(s: dict) -> str:
    lines = ["# Calibration report", "",
             f"Grid: {len(s['grid']['frictions'])} x {len(s['grid']['rolling_frictions'])} points, "
             f"{s['grid']['measured_points']} measured.", "",
             "| quantity | experiment | dissertation (sim.) | here at (0.3, 0.4) | points |", "| --- | --- | --- | --- | --- |"]
    for q in s["quantities"]:
        here = q["at_calibrated_point_0.3_0.4"]
        lines.append(f"| {q['label']} | {q['experiment']} +- {q['scatter']} deg | {q['dissertation_simulation']} deg | "
                     f"{'not run' if here is None else f'{here:.2f} deg'} | {q['points']} |")
    lines.append("")
    inter = s["intersection"]
    lines.append(f"Intersection of the bands: {len(inter)} grid points"
                 + (": " + ", ".join(f"({p['friction']:g}, {p['rolling_friction']:g})" for p in inter) if inter else "."))
    lines.append(f"Contains (0.3, 0.4): {s['intersection_contains_0.3_0.4']}.")
    if not s["intersection_contains_0.3_0.4"]:
        lines.append("")
        lines.append("Why (0.3, 0.4) is not in the intersection:")
        for q in s["quantities"]:
            here = q["at_calibrated_point_0.3_0.4"]
            if here is None:
                lines.append(f"- {q['label']}: not measured at (0.3, 0.4).")
                continue
            low, high = q["experiment"] - q["scatter"], q["experiment"] + q["scatter"]
            where = ("inside" if low <= here <= high else
                     f"{here - high:.2f} deg above" if here > high else f"{low - here:.2f} deg below")
            lines.append(f"- {q['label']}: {here:.2f} deg, {where} the band {low:.2f} ... {high:.2f} deg "
                         f"(the dissertation's simulation: {q['dissertation_simulation']} deg).")
        missing = sorted({k for k in ("aor", "drawdown") if not any(q["key"] in {t.key for t in TARGETS[k]}
                                                                      for q in s["quantities"])})
        for k in missing:
            lines.append(f"- {', '.join(t.label for t in TARGETS[k])}: no sweep given, so the intersection "
                         "is not narrowed by it.")
        lines.append("")
    c = s["chosen"]
    if c:
        flag = "" if c["in_intersection"] else " (no intersection: nearest point)"
        lines.append(f"Chosen pair: friction {c['friction']:g}, rolling friction {c['rolling_friction']:g}{flag}; "
                     + ", ".join(f"{k} {v:.2f} deg" for k, v in c["angles"].items() if v is not None) + ".")
    for folder, rows in s.get("points", {}).items():
        if not rows:
            continue
        keys = [k for k in rows[0] if k not in ("friction", "rolling_friction", "dt", "dt_blown_up", "particles_lost",
                                               "wall_seconds", "at_rest", "failed")]
        lines += ["", f"## Points of {folder}", "",
                  "| friction | rolling friction | " + " | ".join(f"{k} [deg]" for k in keys)
                  + " | dt [s] | blew up at dt [s] | grains lost | came to rest | wall [s] |",
                  "| --- | --- | " + " | ".join("---" for _ in keys) + " | --- | --- | --- | --- | --- |"]
        for r in rows:
            vals = " | ".join("failed" if r["failed"] else ("" if r[k] is None else f"{r[k]:.2f}") for k in keys)
            blown = ", ".join(f"{d:g}" for d in r["dt_blown_up"]) or "-"
            wall = "" if r["wall_seconds"] is None else f"{r['wall_seconds']:.0f}"
            dt = "" if r["dt"] is None else f"{r['dt']:g}"
            lines.append(f"| {r['friction']:g} | {r['rolling_friction']:g} | {vals} | {dt} | {blown} | "
                         f"{'' if r['particles_lost'] is None else r['particles_lost']} | "
                         f"{'' if r['at_rest'] is None else ('yes' if r['at_rest'] else 'no')} | {wall} |")
    return "\n".join(lines) + "\n"
