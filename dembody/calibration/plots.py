"""Plots of the calibration studies (matplotlib, Agg; files written atomically)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from dembody.io.plots import _save  # noqa: E402


def _label(ax, xlabel: str, ylabel: str, title: str | None = None, equal: bool = False, **title_kw) -> None:
    """Axis labels, the title (if any) and equal scaling (lengths drawn true to scale)."""
    if equal:
        ax.set_aspect("equal")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title is not None:
        ax.set_title(title, **title_kw)


def _finish(fig, path: Path) -> Path:
    """Lay the figure out, write it to `path` and return the path."""
    fig.tight_layout()
    _save(fig, path)
    return path


def plot_heap(result, path: str | Path) -> Path:
    """Cylinder-lift heap: the 32 surface profiles with their fitted lines, and a top view."""
    fit = result.fit
    path = Path(path)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 5))
    for k in range(fit.heights.shape[0]):
        a1.plot(fit.radii * 1e3, fit.heights[k] * 1e3, color="0.6", lw=0.6)
    for (a, b), (r0, r1) in zip(fit.fits, fit.windows):
        rr = np.array([r0, r1])
        a1.plot(rr * 1e3, (a - b * rr) * 1e3, color="tab:red", lw=0.8)
    _label(a1, "radius [mm]", "surface height [mm]",
           f"{len(fit.angles)} directions: {fit.angle:.2f} +- {fit.angle_std:.2f} deg (fit windows red)", equal=True)
    x, r = result.positions, result.radii
    sc = a2.scatter(x[:, 0] * 1e3, x[:, 1] * 1e3, c=(x[:, 2] + r) * 1e3, s=2, cmap="viridis")
    fig.colorbar(sc, ax=a2, label="top of particle [mm]")
    p = result.parameters
    _label(a2, "x [mm]", "y [mm]", f"mu = {p['friction']}, mu_r = {p['rolling_friction']}, "
           f"{result.particles} particles", equal=True)
    return _finish(fig, path)


def plot_drawdown(result, path: str | Path) -> Path:
    """Draw-down: side view of the final state (x-z) and the upper box's mass over time."""
    path = Path(path)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.8), gridspec_kw={"width_ratios": [1.6, 1]})
    x, r = result.positions, result.radii
    a1.scatter(x[:, 0] * 1e3, x[:, 2] * 1e3, s=(r * 1e3) ** 2 * 0.6, c=x[:, 1] * 1e3, cmap="coolwarm")
    _label(a1, "x [mm]", "z [mm]", f"shear angle {result.shear_angle:.1f} deg, lower box "
           f"{result.lower_angle:.1f} deg", equal=True)
    t = np.array([h[0] for h in result.history])
    m = np.array([h[1] for h in result.history])
    a2.plot(t, m * 1e3)
    _label(a2, "time after opening [s]", "mass in upper box [g]", f"mass flow {result.mass_flow * 1e3:.0f} g/s")
    return _finish(fig, path)


def plot_trough(result, path: str | Path) -> Path:
    """Trough: blade force and dynamic angle over speed, and the pile at the last speed (s-z view)."""
    path = Path(path)
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(15, 4.5))
    rpm = np.array([s.rpm for s in result.speeds])
    a1.plot(rpm, [s.blade_force for s in result.speeds], "o-", label="normal to blade")
    a1.plot(rpm, [s.blade_force_magnitude for s in result.speeds], "s--", label="magnitude")
    _label(a1, "trough speed [rpm]", "blade force [N]")
    a1.legend()
    a2.errorbar(rpm, [s.angle for s in result.speeds], yerr=[s.angle_std for s in result.speeds], fmt="o-")
    _label(a2, "trough speed [rpm]", "dynamic angle of repose [deg]")
    if result.positions is not None:
        x = result.positions
        theta = np.arctan2(x[:, 1], x[:, 0])
        rho = np.hypot(x[:, 0], x[:, 1])
        a3.scatter(rho * theta * 1e3, x[:, 2] * 1e3, s=2, c=rho * 1e3, cmap="viridis")
        a3.set_xlim(-10, max(50.0, float(np.percentile(rho * theta, 99.5)) * 1e3 + 10))
        _label(a3, "arc length from blade [mm]", "z [mm]", f"pile at {result.speeds[-1].rpm:g} rpm (end)", equal=True)
    return _finish(fig, path)


def plot_report(grids, mus, murs, inside, chosen, path: str | Path) -> Path:
    """Contour map per quantity over (particle friction, rolling friction) with the target band
    (experiment +- scatter, hatched) and the intersection / chosen pair."""
    path = Path(path)
    n = len(grids)
    fig, axes = plt.subplots(1, n + 1, figsize=(5.2 * (n + 1), 4.6), squeeze=False)
    axes = axes[0]
    for ax, g in zip(axes, grids):
        M, R = np.meshgrid(g.frictions, g.rolling_frictions, indexing="ij")
        v = np.ma.masked_invalid(g.values)
        t = g.target
        if len(g.frictions) >= 2 and len(g.rolling_frictions) >= 2 and v.count() >= 4:
            cs = ax.contourf(M, R, v, levels=12, cmap="viridis")
            fig.colorbar(cs, ax=ax, label=f"{t.key} [deg]")
            ax.contourf(M, R, v, levels=[t.experiment - t.scatter, t.experiment + t.scatter], colors="none",
                        hatches=["//"])
            ax.contour(M, R, v, levels=[t.experiment - t.scatter, t.experiment, t.experiment + t.scatter],
                       colors=["w", "r", "w"], linewidths=[1, 1.5, 1])
        sc = ax.scatter(M[~v.mask], R[~v.mask], c=v.compressed(), cmap="viridis", edgecolors="k", s=25)
        for a, b in zip(*np.nonzero(~v.mask)):
            ax.annotate(f"{g.values[a, b]:.1f}", (g.frictions[a], g.rolling_frictions[b]), fontsize=6,
                        xytext=(3, 3), textcoords="offset points")
        if g.time_steps is not None and np.isfinite(g.time_steps).any():
            # Points measured at a smaller time step (the larger one blew up) get a square.
            dt0 = np.nanmax(g.time_steps)
            small = np.isfinite(g.time_steps) & (g.time_steps < dt0 * (1 - 1e-9))
            if small.any():
                ax.scatter(M[small], R[small], marker="s", facecolors="none", edgecolors="r", s=70,
                           label=f"dt < {dt0:g} s")
                ax.legend(fontsize=7, loc="lower right")
        if not (len(g.frictions) >= 2 and len(g.rolling_frictions) >= 2 and v.count() >= 4):
            fig.colorbar(sc, ax=ax, label=f"{t.key} [deg]")
        ax.set_xlim(min(mus) - 0.05, max(mus) + 0.05)
        ax.set_ylim(min(murs) - 0.05, max(murs) + 0.05)
        _label(ax, "particle friction", "rolling friction",
               f"{t.label}\nband {t.experiment} +- {t.scatter} deg ({v.count()} points)", fontsize=9)
    ax = axes[-1]
    M, R = np.meshgrid(mus, murs, indexing="ij")
    ax.scatter(M, R, c="0.85", s=20)
    ax.scatter(M[inside], R[inside], c="tab:green", s=60, label="all bands met")
    ax.scatter([0.3], [0.4], marker="x", c="k", s=80, label="dissertation (0.3, 0.4)")
    if chosen:
        ax.scatter([chosen["friction"]], [chosen["rolling_friction"]], marker="*", c="tab:red", s=200,
                   label="chosen" + ("" if chosen["in_intersection"] else " (nearest, no intersection)"))
    _label(ax, "particle friction", "rolling friction", "intersection of the target bands", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    return _finish(fig, path)
