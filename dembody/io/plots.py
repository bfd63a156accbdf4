"""Plots of a run: the time series (with body loads) and side views of the particles (matplotlib, no display needed)."""

from __future__ import annotations

import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import meshio  # noqa: E402
import numpy as np  # noqa: E402

from dembody.io.files import give_default_permissions, temporary_sibling  # noqa: E402


def _save(fig, path: Path) -> None:
    tmp = temporary_sibling(path, ".png")
    try:
        fig.savefig(tmp, dpi=110)
        give_default_permissions(tmp)
        tmp.replace(path)
    finally:
        plt.close(fig)
        if tmp.exists():
            tmp.unlink()


PROJECTIONS = {"xz": (0, 2), "yz": (1, 2), "xy": (0, 1)}  # plane of a side view: (horizontal, vertical) axes


def _read_csv(path: Path) -> list[dict]:
    """Rows of a run's CSV, columns of files older than the unit suffixes renamed to today's."""
    from dembody.io.output import LEGACY_COLUMNS

    with open(path, newline="") as f:
        return [{LEGACY_COLUMNS.get(k, k): v for k, v in row.items()} for row in csv.DictReader(f)]


def plot_timeseries(run_dir: str | Path, path: str | Path | None = None) -> Path:
    """Particle kinetic energy (total, translational, rotational; the machine's energy when it was
    written), contacts, max overlap and particle count over time from timeseries.csv; with a
    bodies.csv, a second row of panels with each body's force [N] and torque [N m] components."""
    run_dir = Path(run_dir)
    rows = _read_csv(run_dir / "timeseries.csv")
    body_file = run_dir / "bodies.csv"
    body_rows = _read_csv(body_file) if body_file.exists() else []
    t = np.array([float(r["time_s"]) for r in rows])

    def col(name, source=rows):
        return np.array([float(r[name]) if r[name] != "" else np.nan for r in source])

    fig, axes = plt.subplots(3 if body_rows else 2, 2, figsize=(10, 9.5 if body_rows else 6.5), sharex=True)
    energy = col("kinetic_energy_J")
    floor = max(float(np.nanmax(energy, initial=0.0)) * 1e-12, 1e-300)
    axes[0, 0].semilogy(t, np.maximum(energy, floor), label="particles, total")
    for name, label, style in (("translational_energy_J", "translational", "--"),
                               ("rotational_energy_J", "rotational (spin)", ":")):
        if name in rows[0]:
            axes[0, 0].semilogy(t, np.maximum(col(name), floor), style, label=label)
    if "machine_energy_J" in rows[0]:
        axes[0, 0].semilogy(t, np.maximum(col("machine_energy_J"), floor), "-.", label="machine")
    axes[0, 0].set_ylabel("energy [J]")
    axes[0, 0].legend(fontsize=8)
    axes[0, 1].plot(t, col("contacts"))
    axes[0, 1].set_ylabel("contacts [-]")
    axes[1, 0].plot(t, 100 * col("max_overlap_ratio"))
    axes[1, 0].set_ylabel("max overlap / radius [%]")
    axes[1, 1].plot(t, col("particles"), label="particles in the domain")
    axes[1, 1].set_ylabel("particles [-]")
    ax2 = axes[1, 1].twinx()
    ax2.plot(t, col("deleted_mass_kg"), color="tab:red", label="removed")
    if "inserted_mass_kg" in rows[0]:
        ax2.plot(t, col("inserted_mass_kg"), color="tab:green", label="inserted")
    ax2.set_ylabel("mass inserted / removed [kg]")
    ax2.legend(loc="center right", fontsize=8)
    if body_rows:
        names = list(dict.fromkeys(r["body"] for r in body_rows))
        for name in names:
            mine = [r for r in body_rows if r["body"] == name]
            tb = col("time_s", mine)
            for c, color in zip("xyz", ("tab:blue", "tab:orange", "tab:green")):
                style = "-" if len(names) == 1 or name == names[0] else "--"
                axes[2, 0].plot(tb, col(f"f{c}_N", mine), style, color=color, label=f"{name} f{c}")
                axes[2, 1].plot(tb, col(f"t{c}_N_m", mine), style, color=color, label=f"{name} t{c}")
        axes[2, 0].set_ylabel("body force [N]")
        axes[2, 1].set_ylabel("body torque about its reference point [N m]")
        for ax in axes[2]:
            ax.legend(fontsize=7, ncol=3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    fig.suptitle(f"{run_dir.name}: time series")
    fig.tight_layout()
    out = Path(path) if path else run_dir / "timeseries.png"
    _save(fig, out)
    return out


def plot_side_views(vtu_files: list[str | Path], times: list[float], path: str | Path,
                    projection: str = "xz") -> Path:
    """Side views of particle frames projected on `projection` ("xz", "yz" or "xy"), circles to
    scale, coloured by speed [m/s]: one axis range [m] and one colour scale for all panels of the
    figure, so the frames compare directly."""
    from matplotlib.collections import EllipseCollection
    from matplotlib.colors import Normalize

    if projection not in PROJECTIONS:
        raise ValueError(f"projection = {projection!r} is invalid; allowed: {', '.join(PROJECTIONS)}")
    h, v = PROJECTIONS[projection]
    depth = 3 - h - v
    meshes = [meshio.read(f) for f in vtu_files]
    # One range and one colour scale over every frame.
    lows, highs, top_speed = [], [], 1e-3
    for mesh in meshes:
        if len(mesh.points):
            r = 0.5 * mesh.point_data["diameter"]
            lows.append((mesh.points[:, [h, v]] - r[:, None]).min(axis=0))
            highs.append((mesh.points[:, [h, v]] + r[:, None]).max(axis=0))
            top_speed = max(top_speed, float(mesh.point_data["speed"].max()))
    lo = np.min(lows, axis=0) if lows else np.zeros(2)
    hi = np.max(highs, axis=0) if highs else np.ones(2)
    pad = 0.03 * float(max(hi - lo)) + 1e-9
    norm = Normalize(0.0, top_speed)
    fig, axes = plt.subplots(1, len(meshes), figsize=(3.2 * len(meshes) + 1.0, 4.2), squeeze=False)
    for ax, mesh, t in zip(axes[0], meshes, times):
        d = mesh.point_data["diameter"]
        speed = mesh.point_data["speed"]
        order = np.argsort(mesh.points[:, depth])  # back to front
        coll = EllipseCollection(d[order], d[order], np.zeros(len(d)), units="xy",
                                 offsets=mesh.points[order][:, [h, v]], offset_transform=ax.transData,
                                 cmap="viridis", norm=norm, edgecolors="k", linewidths=0.1)
        coll.set_array(speed[order])
        ax.add_collection(coll)
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_aspect("equal")
        ax.set_title(f"t = {t:.3g} s, {len(d)} particles", fontsize=9)
        ax.set_xlabel("xyz"[h] + " [m]")
        ax.set_ylabel("xyz"[v] + " [m]")
    mappable = plt.cm.ScalarMappable(norm=norm, cmap="viridis")
    fig.tight_layout()
    fig.colorbar(mappable, ax=list(axes[0]), shrink=0.6, label="speed [m/s]")
    out = Path(path)
    _save(fig, out)
    return out
