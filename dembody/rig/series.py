"""The rig's test series (thesis section 4.4.3.3-4.4.3.5): runs, stored results, plots, tables.

Series I: no load, 5 ... 50 Hz; series II: 4 kg at 0.129 m, 5 ... 35 Hz (5 Hz to show whether it
starts); series III: the bucket scooping PVC (coupled DEM), 5, 10, 15 Hz. Each run lasts the ramp
plus at least three revolutions.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from dembody.io.files import atomic_write_text
from dembody.rig.drive import DriveRun, RigDrive, check_frequency, plot_drive_curves, run_drive
from dembody.rig.geometry import RigGeometry
from dembody.rig.scoop import QUICK_SETTINGS, ScoopRun, ScoopSettings, make_bed, plot_scoop, run_scoop

SERIES = ("I", "II", "III")
SERIES_FREQUENCIES = {"I": [5.0 * k for k in range(1, 11)], "II": [5.0 * k for k in range(1, 8)],
                      "III": [5.0, 10.0, 15.0]}
ECCENTRIC_MASS = 4.0  # kg, series II


def check_series(series: str) -> str:
    """'I', 'II' or 'III' (case-insensitive)."""
    s = str(series).upper()
    if s not in SERIES:
        raise ValueError(f"rig: series = {series!r} is unknown; allowed: I, II, III")
    return s


def drive_for(series: str, drive: RigDrive | None = None) -> RigDrive:
    """The drive of a series: series II adds the 4 kg eccentric mass."""
    drive = drive or RigDrive()
    return replace(drive, eccentric_mass=ECCENTRIC_MASS) if series == "II" else drive


def drive_duration(drive: RigDrive, frequency: float, revolutions: float = 3.0) -> float:
    """Ramp time plus `revolutions` at the steady no-load speed, plus 0.5 s [s]."""
    return frequency / drive.ramp_rate + revolutions * 2.0 * math.pi / drive.steady_cross_speed(frequency) + 0.5


def run_drive_series(series: str, frequency: float, drive: RigDrive | None = None, machine: str = "builtin",
                     revolutions: float = 3.0, dt: float = 1e-3, allow_above_rated: bool = False) -> DriveRun:
    """One run of series I or II at `frequency` [Hz]."""
    series = check_series(series)
    if series == "III":
        raise ValueError("rig: series III is coupled with the bulk; use run_scoop")
    frequency = check_frequency(frequency, allow_above_rated)
    d = drive_for(series, drive)
    return run_drive(d, frequency, drive_duration(d, frequency, revolutions), machine, dt=dt)


def drive_summary(run: DriveRun, series: str) -> dict:
    """Peak power [W], steady speed [rpm] (mean of the last revolution), and whether the cross turned."""
    t = run.t
    speed = run.cross_speed_rpm
    w = float(np.mean(speed[t > t[-1] - 0.5])) if run.started else 0.0
    period = 60.0 / w if w > 0 else math.nan
    last = t > t[-1] - period if w > 0 else t > t[-1] - 0.5
    return {"series": series, "frequency_Hz": run.frequency, "peak_power_W": run.peak_power,
            "started": run.started, "steady_speed_rpm": float(np.mean(speed[last])),
            "steady_power_W": float(np.mean(run.power_W[last])),
            "power_swing_W": float(np.ptp(run.power_W[last])) if w > 0 else 0.0,
            "revolutions": float(run.angle_rad[-1] / (2.0 * math.pi))}


def plot_sections(run: ScoopRun, path: Path, geometry: RigGeometry | None = None) -> Path:
    """Section views through the middle of the bin at the snapshot angles, particles colored by speed
    0 ... 2 m/s (the thesis' Fig. 4-30). `run` needs only `.snapshots` and `.frequency`; a stored
    `series_III_<f>Hz_sections.json` can be re-plotted with `replot_sections`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    geometry = geometry or RigGeometry()
    snaps = run.snapshots
    n = max(1, len(snaps))
    cols = min(3, n)
    rows = int(math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 2.9 * rows + 0.8), squeeze=False, layout="constrained")
    hw = 0.5 * geometry.bin_width
    top = geometry.resolved_axis_height() + geometry.outer_radius + 0.01   # the bucket's highest point
    mappable = None
    for k, s in enumerate(snaps):
        a = axes[k // cols][k % cols]
        circles = [Circle((x, z), r) for x, z, r in zip(s["x"], s["z"], s["r"])]
        pc = PatchCollection(circles, cmap="jet", linewidths=0)
        pc.set_array(np.asarray(s["speed"]))
        pc.set_clim(0.0, 2.0)
        a.add_collection(pc)
        mappable = pc
        a.plot(s["bucket_x"], s["bucket_z"], color="k", lw=1.5)
        a.plot([-hw, -hw, hw, hw], [top, 0.0, 0.0, top], color="0.3", lw=1.0)
        a.set_xlim(-hw, hw)
        a.set_ylim(-0.01, top)
        a.set_aspect("equal")
        a.set_title(f"{s['angle_deg']:+.0f} deg from the bottom, t = {s['time']:.3f} s after the start", fontsize=8)
        a.tick_params(labelsize=7)
    for k in range(len(snaps), rows * cols):
        axes[k // cols][k % cols].axis("off")
    if mappable is not None:
        fig.colorbar(mappable, ax=axes.ravel().tolist(), shrink=0.9, label="particle speed [m/s]")
    fig.suptitle(f"series III, {run.frequency:g} Hz: section |y| < 30 mm through the bucket", fontsize=10)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def replot_sections(sections_json: Path, frequency: float, path: Path | None = None) -> Path:
    """Re-draw the section views from a stored `series_III_<f>Hz_sections.json`."""
    from types import SimpleNamespace

    sections_json = Path(sections_json)
    snaps = json.loads(sections_json.read_text())
    target = path or sections_json.with_suffix(".png")
    return plot_sections(SimpleNamespace(snapshots=snaps, frequency=frequency), Path(target))


def peak_power_table(summaries: list[dict]) -> str:
    """Markdown table of peak power per frequency for series I and II (Table 4-7's analogue)."""
    freqs = sorted({s["frequency_Hz"] for s in summaries})
    by = {(s["series"], s["frequency_Hz"]): s for s in summaries}
    lines = ["| f [Hz] | series I peak [W] | series II peak [W] | series II starts |", "| --- | --- | --- | --- |"]
    for f in freqs:
        one, two = by.get(("I", f)), by.get(("II", f))
        lines.append(f"| {f:g} | {one['peak_power_W']:.1f} | " if one else f"| {f:g} | - | ")
        lines[-1] += (f"{two['peak_power_W']:.1f} | {'yes' if two['started'] else 'no'} |" if two else "- | - |")
    return "\n".join(lines)


def run_all(out: Path, machine: str = "builtin", quick: bool = False, drive: RigDrive | None = None,
            geometry: RigGeometry | None = None, settings: ScoopSettings | None = None,
            series: tuple[str, ...] = SERIES, frequencies: dict | None = None, progress=print) -> dict:
    """Run the series of the dissertation into `out` (JSON per run, plots, the peak-power table,
    summary.json). Series III shares one settled bed (`bed.npz`, made once and kept)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    freqs = dict(SERIES_FREQUENCIES)
    freqs.update(frequencies or {})
    geometry = geometry or RigGeometry()
    settings = settings or (QUICK_SETTINGS if quick else ScoopSettings())
    summaries: list[dict] = []
    result: dict = {"machine": machine, "quick": quick, "drive": _drive_dict(drive or RigDrive()),
                    "geometry": {"axis_height_m": geometry.resolved_axis_height(),
                                 "bucket_outer_radius_m": geometry.outer_radius,
                                 "bucket_water_fill_volume_dm3": geometry.water_fill_volume() * 1e3,
                                 "bucket_mass_kg": geometry.bucket_mass(),
                                 "cross_inertia_kg_m2": geometry.cross_inertia()}}
    for s in series:
        if s == "III":
            continue
        runs = []
        for f in freqs[s]:
            r = run_drive_series(s, f, drive, machine)
            runs.append(r)
            summaries.append(drive_summary(r, s))
            progress(f"series {s} {f:g} Hz: peak {r.peak_power:.1f} W, started {r.started}")
        atomic_write_text(out / f"series_{s}.json", json.dumps([r.to_dict(stride=10) for r in runs]))
        plot_drive_curves(runs, f"series {s}: {'no load' if s == 'I' else '4 kg at 0.129 m'} ({machine} machine)",
                     out / f"series_{s}.png")
    if summaries:
        result["drive_series"] = summaries
    if "III" in series:
        bed_path = out / bed_file_name(geometry, settings)
        if bed_path.exists():
            bed = dict(np.load(bed_path))
            progress(f"series III: bed from {bed_path}")
        else:
            sim = make_bed(geometry, settings, progress)
            bed = sim.state_dict()
            tmp = bed_path.with_suffix(".partial.npz")
            np.savez_compressed(tmp, **bed)
            tmp.replace(bed_path)
        scoops = []
        for f in freqs["III"]:
            r = run_scoop(f, geometry, drive, settings, machine, bed=bed, progress=progress)
            atomic_write_text(out / f"series_III_{f:g}Hz.json", json.dumps(r.to_dict()))
            atomic_write_text(out / f"series_III_{f:g}Hz_sections.json", json.dumps(r.snapshots))
            plot_scoop(r, out / f"series_III_{f:g}Hz.png")
            plot_sections(r, out / f"series_III_{f:g}Hz_sections.png", geometry)
            scoops.append({"frequency_Hz": f, "particles": r.particles, "particle_scale": r.particle_scale,
                           "bed_mass_kg": r.bed_mass, "scoops": r.scoops, "wall_seconds": r.wall_seconds,
                           "peak_power_W": float(np.max(r.power_W)),
                           "no_load_peak_power_W": run_drive_series("I", f, drive, machine).peak_power})
            progress(f"series III {f:g} Hz: scoops {r.scoops}")
        result["series_III"] = scoops
    merged = _merge_summary(out / "summary.json", result)
    if merged.get("drive_series"):
        atomic_write_text(out / "peak_power.md", peak_power_table(merged["drive_series"]) + "\n")
    return result


def _merge_summary(path: Path, result: dict) -> dict:
    """Write `result` into summary.json, keeping the runs of other series / frequencies stored there."""
    old = json.loads(path.read_text()) if path.exists() else {}
    merged = dict(old)
    merged.update({k: v for k, v in result.items() if k not in ("drive_series", "series_III")})
    runs = {(r["series"], r["frequency_Hz"]): r for r in old.get("drive_series", [])}
    runs.update({(r["series"], r["frequency_Hz"]): r for r in result.get("drive_series", [])})
    if runs:
        merged["drive_series"] = [runs[k] for k in sorted(runs, key=lambda k: (SERIES.index(k[0]), k[1]))]
    scoops = {r["frequency_Hz"]: r for r in old.get("series_III", [])}
    scoops.update({r["frequency_Hz"]: r for r in result.get("series_III", [])})
    if scoops:
        merged["series_III"] = [scoops[f] for f in sorted(scoops)]
    atomic_write_text(path, json.dumps(merged, indent=1))
    return merged


def bed_file_name(geometry: RigGeometry, settings: ScoopSettings) -> str:
    """File name of a settled bed, keyed by what makes the bed (bin, fill, grains, seed, times), so a
    quick-mode bed is never reused for a full run or the other way round."""
    import hashlib

    key = repr((geometry.bin_width, geometry.bin_depth, geometry.bin_height, geometry.fill_height,
                settings.particle_scale, settings.min_diameter, settings.max_diameter, settings.dt, settings.overfill,
                settings.settle_time, settings.resettle_time, settings.seed, settings.youngs_modulus))
    return f"bed_x{settings.particle_scale:g}_{hashlib.sha1(key.encode()).hexdigest()[:8]}.npz"


def _drive_dict(d: RigDrive) -> dict:
    return {"ratio": d.ratio, "cross_inertia_kg_m2": d.cross_inertia, "rotor_inertia_kg_m2": d.rotor_inertia,
            "coulomb_friction_N_m": d.coulomb_friction, "viscous_friction_N_m_s": d.viscous_friction,
            "ramp_rate_Hz_per_s": d.ramp_rate, "breakdown_scaling": d.breakdown_scaling,
            "breakdown_torque_N_m": d.motor.breakdown_torque}
