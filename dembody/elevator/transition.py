"""Clothoid boots (chapter 6, issue 23): what a transition curve costs in width, and the tangent-angle
sweep of coupled scooping runs that picks the best one.

- `transition_table`: the circle deviation Delta R against the tangent angle (Fig. 6-2) at the drum
  radius, the strand spacing, axis distance and belt length each curve implies (variant I's family,
  the belt length kept), and variant II's row.
- `tail_kinematics`: the bucket's angular velocity and acceleration through the tail of a belt line
  (`bucket_belt.revolution_kinematics`): the circle's jumps against the clothoids' finite values.
- `tau_sweep`: coupled scooping runs (`scoop.run_all`, the Dask runner) over tangent angles, each
  case's W_SS, fill grade, resting boot mass and peak bucket angular acceleration beside its housing
  width and strand spacing, and the best point (the least W_SS,mean among the steady ones).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from dembody.elevator.bucket_belt import BucketBeltParams, revolution_kinematics
from dembody.elevator.trajectory import (
    Trajectory,
    boot_trajectory,
    circle_shift,
    elevator_trajectory,
)

SWEEP_FILE = "sweep.json"


def transition_table(r_t: float = 0.205, axis_distance: float = 5.5, taus_deg=None) -> dict:
    """Fig. 6-2 as data: per tangent angle tau [deg] (default 1 ... 90) the circle deviation Delta R
    [m] of clothoids into a circle of r_t [m], the strand spacing 2 (r_t + Delta R) [m] and the axis
    distance [m] that keeps the circle's belt length (2 H + 2 pi r_t); rows of variant I (60 deg) and
    variant II (no arc, strands at +-0.2 m) and the circle."""
    taus = np.arange(1.0, 90.5, 1.0) if taus_deg is None else np.asarray(taus_deg, float)
    shifts = [circle_shift(math.radians(t), r_t) for t in taus]
    axis = [boot_trajectory("clothoid", r_t, axis_distance, float(t)).axis_distance for t in taus]
    rows = {}
    for name in ("circle", "clothoid-I", "clothoid-II"):
        tr = boot_trajectory(name, r_t, axis_distance)
        rows[name] = {"tau_deg": None if name == "circle" else math.degrees(tr.tau_rad),
                      "apex_radius_m": r_t if name == "circle" else tr.apex_radius_m,
                      "strand_spacing_m": 2.0 * getattr(tr, "half_spacing_m", r_t),
                      "circle_shift_m": getattr(tr, "circle_shift_m", 0.0),
                      "axis_distance_m": tr.axis_distance, "belt_length_m": tr.length,
                      "apex_m": tr.point(getattr(tr, "s_tail_bottom", 0.5 * math.pi * r_t)).tolist()}
    return {"r_t_m": r_t, "tau_deg": taus.tolist(), "circle_shift_m": shifts,
            "strand_spacing_m": [2.0 * (r_t + d) for d in shifts], "axis_distance_m": axis, "variants": rows,
            "note": "variant I's family: clothoid + arc + clothoid about the drum centre, the arc at r_T; "
                    "the belt length of the circle kept by the axis distance"}


def plot_transition_table(table: dict, path: str | Path) -> Path:
    """Delta R and the strand spacing against the tangent angle (Fig. 6-2), the variants marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    tau = np.asarray(table["tau_deg"])
    ax.plot(tau, 1e3 * np.asarray(table["circle_shift_m"]), "k-", label="circle deviation $\\Delta R$")
    ax.set_xlabel("tangent angle $\\tau$ [deg]")
    ax.set_ylabel("$\\Delta R$ [mm]")
    ax2 = ax.twinx()
    ax2.plot(tau, 1e3 * np.asarray(table["strand_spacing_m"]), "b--", label="strand spacing")
    ax2.set_ylabel("strand spacing [mm]", color="b")
    for name, marker in (("clothoid-I", "o"), ("clothoid-II", "s"), ("circle", "^")):
        row = table["variants"][name]
        t = row["tau_deg"] if row["tau_deg"] is not None else 0.0
        ax2.plot([t], [1e3 * row["strand_spacing_m"]], "b" + marker, label=f"{name}: {1e3 * row['strand_spacing_m']:.0f} mm")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, loc="upper left", fontsize=8)
    ax.set_title(f"Clothoid transitions into r_T = {1e3 * table['r_t_m']:.0f} mm (Fig. 6-2)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)


def tail_kinematics(trajectory: Trajectory | None = None, params: BucketBeltParams | None = None) -> dict:
    """One bucket through the tail (0.3 revolutions from the down strand, no bulk): the largest
    |angular acceleration| of the bucket [rad/s^2] between tangent points, and the jumps of its
    angular velocity [rad/s] at tangent points (the circle: +-v / r_T, Dirac pulses of acceleration)."""
    p = params if params is not None else BucketBeltParams()
    tr = trajectory if trajectory is not None else elevator_trajectory(p.pitch_radius_m, p.axis_distance_m)
    kin = revolution_kinematics(p, tr, revolutions=0.3)
    return {"peak_bucket_angular_acceleration_rad_per_s2": float(np.max(np.abs(kin.bucket_angular_acceleration_rad_per_s2))),
            "peak_belt_angular_acceleration_rad_per_s2": float(np.max(np.abs(kin.belt_angular_acceleration_rad_per_s2))),
            "angular_velocity_jumps_rad_per_s": [float(j) for j in kin.jump_delta_omega_rad_per_s]}


def geometry_row(spec) -> dict:
    """Housing width [m] (outer wall to outer wall, chute left out), strand spacing [m], axis
    distance [m] and the tail kinematics of a scoop spec's boot."""
    from dembody.elevator.scoop import check_spec

    boot = check_spec(spec)
    walls = np.r_[boot.lower_wall, boot.upper_wall]
    tr = boot.trajectory
    return {"housing_width_m": float(walls[:, 0].max() - walls[:, 0].min()),
            "strand_spacing_m": 2.0 * float(getattr(tr, "half_spacing_m", BucketBeltParams().pitch_radius_m)),
            "axis_distance_m": float(tr.axis_distance)} | tail_kinematics(tr, BucketBeltParams(
                belt_speed_m_per_s=spec.speed_m_per_s))


def sweep_specs(base, taus_deg) -> list:
    """The circle and the clothoid boot at each tangent angle [deg] (0 < tau <= 90), the other
    fields of `base` (a ScoopSpec)."""
    taus = [float(t) for t in taus_deg]
    if len(taus) < 1:
        raise ValueError("sweep_tau: no tangent angle given; allowed: a list of angles in (0, 90] deg")
    specs = [type(base)(**(base.model_dump() | {"boot_shape": "circle", "tau_deg": None, "apex_radius_m": None}))]
    for t in taus:
        if not (math.isfinite(t) and 0.0 < t <= 90.0):
            raise ValueError(f"sweep_tau: tau = {t:g} deg is not allowed (allowed: 0 < tau <= 90)")
        specs.append(type(base)(**(base.model_dump() | {"boot_shape": "clothoid", "tau_deg": t})))
    return specs


def tau_sweep(base, taus_deg, folder: Path, scheduler: str | None = None, workers: int = 2, fresh: bool = False,
              progress: bool = True, command: str | None = None) -> dict:
    """Coupled scooping runs over tangent angles (`sweep_specs`) through `scoop.run_all` (resumable,
    one sub-folder per case), then folder/sweep.json and sweep.png: per case W_SS,mean [J/kg], fill
    grade, resting boot mass at the end [kg], steady or not, beside `geometry_row`; `best`: the least
    W_SS,mean among the steady clothoid cases (None if none is steady) with its constraints."""
    from dembody.elevator.scoop import run_all
    from dembody.io.files import atomic_write_text

    specs = sweep_specs(base, taus_deg)
    outcome = run_all(specs, folder, scheduler=scheduler, workers=workers, fresh=fresh, progress=progress,
                      command=command)
    by_label = {c["case"]: c for c in outcome["cases"]}
    rows = []
    for spec in specs:
        summary = by_label.get(spec.label())
        held = None
        result_path = folder / spec.label() / "result.json"
        if result_path.exists():
            held = (json.loads(result_path.read_text()).get("boot_fill") or {}).get("held_kg_end")
        rows.append({"case": spec.label(), "boot_shape": spec.boot_shape, "tau_deg": spec.tau_deg,
                     "wss_mean_j_per_kg": summary and summary["wss_mean_of_means_j_per_kg"],
                     "fill_grade_mean": summary and summary["fill_grade_mean"],
                     "work_mean_j": summary and summary["work_mean_j"],
                     "steady": bool(summary and summary["steady"]), "held_kg_end": held,
                     "simulated_time_s": summary and summary["simulated_time_s"],
                     "failed": outcome["failed"].get(spec.label())} | geometry_row(spec))
    steady = [r for r in rows if r["boot_shape"] != "circle" and r["steady"] and r["wss_mean_j_per_kg"] is not None]
    best = min(steady, key=lambda r: r["wss_mean_j_per_kg"]) if steady else None
    sweep = {"rows": rows, "best": best, "criterion": "least W_SS,mean among the steady clothoid cases",
             "base": base.model_dump(mode="json"), "command": command}
    atomic_write_text(folder / SWEEP_FILE, json.dumps(sweep, indent=2) + "\n")
    plot_sweep(sweep, folder / "sweep.png")
    return sweep


def plot_sweep(sweep: dict, path: str | Path) -> Path:
    """W_SS,mean, fill grade, resting boot mass and peak bucket angular acceleration against the
    tangent angle, the circle as a dashed line; open markers: not steady."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in sweep["rows"] if r["boot_shape"] != "circle"]
    circle = next((r for r in sweep["rows"] if r["boot_shape"] == "circle"), None)
    keys = (("wss_mean_j_per_kg", "W_SS,mean [J/kg]"), ("fill_grade_mean", "fill grade [-]"),
            ("held_kg_end", "resting boot mass [kg]"),
            ("peak_bucket_angular_acceleration_rad_per_s2", "peak bucket ang. acc. [rad/s^2]"))
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5), sharex=True)
    for ax, (key, label) in zip(axes.ravel(), keys):
        for r in rows:
            if r[key] is None:
                continue
            ax.plot([r["tau_deg"]], [r[key]], "o", color="C0", mfc="C0" if r["steady"] else "none")
        pts = [(r["tau_deg"], r[key]) for r in rows if r[key] is not None]
        if pts:
            ax.plot(*zip(*sorted(pts)), "-", color="C0", alpha=0.5)
        if circle is not None and circle[key] is not None and key != "peak_bucket_angular_acceleration_rad_per_s2":
            ax.axhline(circle[key], color="k", ls="--", label="circle")
            ax.legend(fontsize=8)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("tangent angle tau [deg]")
    best = sweep.get("best")
    fig.suptitle("Clothoid boot sweep" + (f": best tau = {best['tau_deg']:g} deg" if best else ": no steady case yet"))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)
