"""Plots of a run: the time series and a side view of the particles (matplotlib, no display needed)."""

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


def plot_timeseries(run_dir: str | Path, path: str | Path | None = None) -> Path:
    """Kinetic energy, contacts, max overlap and particle count over time from timeseries.csv."""
    run_dir = Path(run_dir)
    with open(run_dir / "timeseries.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["time"]) for r in rows])

    def col(name):
        return np.array([float(r[name]) for r in rows])

    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True)
    energy = col("kinetic_energy")
    floor = max(float(energy.max(initial=0.0)) * 1e-12, 1e-300)
    axes[0, 0].semilogy(t, np.maximum(energy, floor))
    axes[0, 0].set_ylabel("kinetic energy [J]")
    axes[0, 1].plot(t, col("contacts"))
    axes[0, 1].set_ylabel("contacts [-]")
    axes[1, 0].plot(t, 100 * col("max_overlap_ratio"))
    axes[1, 0].set_ylabel("max overlap / radius [%]")
    axes[1, 1].plot(t, col("particles"), label="particles in the domain")
    axes[1, 1].set_ylabel("particles [-]")
    ax2 = axes[1, 1].twinx()
    ax2.plot(t, col("deleted_mass"), color="tab:red", label="removed")
    if "inserted_mass" in rows[0]:
        ax2.plot(t, col("inserted_mass"), color="tab:green", label="inserted")
    ax2.set_ylabel("mass inserted / removed [kg]")
    ax2.legend(loc="center right", fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    fig.suptitle(f"{run_dir.name}: time series")
    fig.tight_layout()
    out = Path(path) if path else run_dir / "timeseries.png"
    _save(fig, out)
    return out


def plot_side_views(vtu_files: list[str | Path], times: list[float], path: str | Path,
                    axes_pair: tuple[int, int] = (0, 2)) -> Path:
    """Side views (x-z by default) of particle frames, coloured by speed, circles to scale."""
    from matplotlib.collections import EllipseCollection

    fig, axes = plt.subplots(1, len(vtu_files), figsize=(3.2 * len(vtu_files), 4.2), squeeze=False)
    for ax, f, t in zip(axes[0], vtu_files, times):
        mesh = meshio.read(f)
        x = mesh.points[:, axes_pair[0]]
        z = mesh.points[:, axes_pair[1]]
        d = mesh.point_data["diameter"]
        speed = mesh.point_data["speed"]
        order = np.argsort(mesh.points[:, 3 - sum(axes_pair)])  # back to front
        coll = EllipseCollection(d[order], d[order], np.zeros(len(d)), units="xy", offsets=np.c_[x, z][order],
                                 offset_transform=ax.transData, cmap="viridis", edgecolors="k", linewidths=0.1)
        coll.set_array(speed[order])
        coll.set_clim(0.0, max(float(speed.max(initial=0.0)), 1e-3))
        ax.add_collection(coll)
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.set_title(f"t = {t:.3g} s, {len(d)} particles", fontsize=9)
        ax.set_xlabel("xyz"[axes_pair[0]] + " [m]")
        ax.set_ylabel("xyz"[axes_pair[1]] + " [m]")
        fig.colorbar(coll, ax=ax, shrink=0.6, label="speed [m/s]")
    fig.tight_layout()
    out = Path(path)
    _save(fig, out)
    return out
