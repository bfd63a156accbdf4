"""Angle of a heap from particle positions: surface profiles along radial directions and line fits.

Method (docs/calibration.md, "Heap angle"):
1. The heap axis is the cylinder axis (x0, y0); particle azimuths are split into `directions` equal
   sectors (32 by default, as in the dissertation's measurement, docs/reference_dissertation.md section 5) centred on
   the directions theta_k = 2 pi k / directions.
2. In each sector the surface height h(r) is the top of the highest particle (z + radius) in radial
   bins of width `bin_width` (default one mean particle diameter).
3. The fit window is one pair of radial bounds for all directions, chosen from the median profile
   over the directions (median per radial bin): from the bin after the last one at or above `high`
   x H to the last bin above `low` x H, H = the median profile's maximum (defaults 0.85 and 0.15:
   the rounded top and the toe are left out). One window for all directions keeps a direction whose
   own surface never reaches 0.85 H (a narrow sector near the axis often holds no top particle)
   from fitting across the rounded top.
4. A least-squares line h = a - b r through the window gives the angle atan(b) of that direction;
   the heap angle is the mean over the directions (their standard deviation is reported).
The highest particle in a bin sits at the bin's inner edge on a straight slope, a constant offset of
bin_width x tan(angle): it does not change the slope.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

# Version of the fit: "median-window" = one radial window for all directions from the median profile.
FIT_METHOD = "median-window"


@dataclass
class HeapFit:
    """Angle of a heap: mean and spread over the directions [deg], per-direction angles [deg] and fit
    windows [m], heap height H above the floor [m], the profiles (radii [m], heights [m])."""

    angle: float
    angle_std: float
    angles: list[float]
    windows: list[tuple[float, float]]
    heap_height: float  # maximum of the median profile
    directions: int
    bin_width: float
    radii: np.ndarray = field(repr=False)
    heights: np.ndarray = field(repr=False)
    fits: list[tuple[float, float]] = field(repr=False, default_factory=list)  # (a [m], b) of h = a - b r

    def summary(self) -> dict:
        """JSON-ready numbers."""
        return {"method": FIT_METHOD, "angle_deg": self.angle, "angle_std_deg": self.angle_std, "angles_deg": self.angles,
                "windows_m": [list(w) for w in self.windows], "heap_height_m": self.heap_height,
                "directions": self.directions, "bin_width_m": self.bin_width}


def surface_profiles(positions: np.ndarray, radii: np.ndarray, center=(0.0, 0.0), directions: int = 32,
                     bin_width: float | None = None, r_max: float | None = None,
                     floor: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Surface height [m above `floor`] along `directions` radial sectors around `center` (x, y) [m].

    Returns (bin centre radii [B], heights [directions, B]); a bin without particles is NaN."""
    x = np.asarray(positions, float)
    r = np.asarray(radii, float)
    if len(r) == 0:
        raise ValueError("heap: no particles to measure")
    if directions < 1:
        raise ValueError(f"directions = {directions} is invalid; allowed: >= 1")
    dx, dy = x[:, 0] - center[0], x[:, 1] - center[1]
    rho = np.hypot(dx, dy)
    width = float(bin_width) if bin_width is not None else float(2.0 * r.mean())
    if not width > 0:
        raise ValueError(f"bin_width = {bin_width} is invalid; allowed: > 0 m")
    outer = float(r_max) if r_max is not None else float(rho.max() + width)
    bins = max(1, int(math.ceil(outer / width)))
    sector = np.floor((np.arctan2(dy, dx) % (2 * np.pi)) / (2 * np.pi) * directions + 0.5).astype(int) % directions
    rbin = np.minimum((rho / width).astype(int), bins - 1)
    top = x[:, 2] + r - floor
    heights = np.full((directions, bins), -np.inf)
    np.maximum.at(heights, (sector, rbin), top)
    heights[~np.isfinite(heights)] = np.nan
    return (np.arange(bins) + 0.5) * width, heights


def fit_profile(radii: np.ndarray, heights: np.ndarray, heap_height: float, low: float = 0.15,
                high: float = 0.85) -> tuple[float, float, float, float] | None:
    """Fit h = a - b r to the part of one profile between `low` x H and `high` x H (see module doc).

    Returns (angle [deg], a [m], r_start [m], r_end [m]) or None when fewer than 3 bins are in the window."""
    ok = np.isfinite(heights)
    r, h = radii[ok], heights[ok]
    if len(r) < 3:
        return None
    above_high = np.nonzero(h >= high * heap_height)[0]
    start = above_high[-1] + 1 if len(above_high) else 0
    below_low = np.nonzero((h <= low * heap_height) & (np.arange(len(h)) >= start))[0]
    end = below_low[0] if len(below_low) else len(h)
    if end - start < 3:
        return None
    rr, hh = r[start:end], h[start:end]
    slope, intercept = np.polyfit(rr, hh, 1)
    return float(math.degrees(math.atan(-slope))), float(intercept), float(rr[0]), float(rr[-1])


def heap_angle(positions: np.ndarray, radii: np.ndarray, center=(0.0, 0.0), floor: float = 0.0,
               directions: int = 32, bin_width: float | None = None, low: float = 0.15, high: float = 0.85,
               r_max: float | None = None) -> HeapFit:
    """Angle of a conical heap around `center` on a floor at z = `floor` [m] (module doc: method).

    `low`, `high`: fit window as fractions of the heap height; raises ValueError when no direction
    can be fitted."""
    if not (0.0 <= low < high <= 1.0):
        raise ValueError(f"fit window low = {low}, high = {high} is invalid; allowed: 0 <= low < high <= 1")
    radii_c, heights = surface_profiles(positions, radii, center, directions, bin_width, r_max, floor)
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            median = np.nanmedian(heights, axis=0)
    ok = np.isfinite(median)
    if ok.sum() < 3:
        raise ValueError("heap: fewer than 3 radial bins hold particles")
    heap_h = float(np.nanmax(median))
    above = np.nonzero(ok & (median >= high * heap_h))[0]
    start = int(above[-1]) + 1 if len(above) else 0
    below = np.nonzero(ok & (median <= low * heap_h) & (np.arange(len(median)) >= start))[0]
    end = int(below[0]) if len(below) else len(median)
    angles, windows, fits = [], [], []
    for k in range(directions):
        h = heights[k, start:end]
        r = radii_c[start:end]
        good = np.isfinite(h)
        if good.sum() < 3:
            continue
        slope, intercept = np.polyfit(r[good], h[good], 1)
        angle = float(math.degrees(math.atan(-slope)))
        angles.append(angle)
        windows.append((float(r[good][0]), float(r[good][-1])))
        fits.append((float(intercept), float(-slope)))
    if not angles:
        raise ValueError(f"heap: no direction has 3 or more surface bins between {low} and {high} of the "
                         f"heap height {heap_h:.4g} m (heap too small for bin width "
                         f"{radii_c[0] * 2:.4g} m)")
    width = float(radii_c[1] - radii_c[0]) if len(radii_c) > 1 else float(2 * radii_c[0])
    return HeapFit(angle=float(np.mean(angles)), angle_std=float(np.std(angles)), angles=angles, windows=windows,
                   heap_height=heap_h, directions=directions, bin_width=width, radii=radii_c, heights=heights,
                   fits=fits)


def slope_angle(positions: np.ndarray, radii: np.ndarray, axis: int, lo: float, hi: float,
                bin_width: float, floor: float = 0.0, descending: bool | None = None) -> tuple[float, int]:
    """Angle [deg] of a plane slope along horizontal `axis` (0 = x, 1 = y) between coordinates lo and
    hi [m]: surface = top of the highest particle per bin of `bin_width` [m], least-squares line.
    Returns (angle [deg, positive], number of bins fitted); used for the draw-down boxes."""
    x = np.asarray(positions, float)
    r = np.asarray(radii, float)
    sel = (x[:, axis] >= lo) & (x[:, axis] < hi)
    if sel.sum() == 0:
        raise ValueError(f"slope: no particles between {lo:.4g} and {hi:.4g} m")
    nb = max(1, int(math.ceil((hi - lo) / bin_width)))
    b = np.minimum(((x[sel, axis] - lo) / bin_width).astype(int), nb - 1)
    h = np.full(nb, -np.inf)
    np.maximum.at(h, b, x[sel, 2] + r[sel] - floor)
    c = lo + (np.arange(nb) + 0.5) * bin_width
    ok = np.isfinite(h)
    if ok.sum() < 3:
        raise ValueError(f"slope: fewer than 3 surface bins between {lo:.4g} and {hi:.4g} m")
    slope, _ = np.polyfit(c[ok], h[ok], 1)
    return float(abs(math.degrees(math.atan(slope)))), int(ok.sum())
