"""Insertion by non-overlapping random packing (random sequential addition) in a box or a vertical
cylinder, up to a count, a mass or a fill height, avoiding particles already present."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from dembody.particles.distributions import SizeDistribution


@dataclass(frozen=True)
class RegionBox:
    """Axis-aligned box [m]."""

    min_corner: tuple[float, float, float]
    max_corner: tuple[float, float, float]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) corners [m]."""
        return np.array(self.min_corner, float), np.array(self.max_corner, float)

    def base_area(self) -> float:
        """Horizontal cross-section [m^2]."""
        lo, hi = self.bounds()
        return float((hi[0] - lo[0]) * (hi[1] - lo[1]))

    def contains(self, x: np.ndarray) -> np.ndarray:
        """Mask of points [N, 3] inside."""
        lo, hi = self.bounds()
        return np.all((x >= lo) & (x <= hi), axis=1)


@dataclass(frozen=True)
class RegionCylinder:
    """Vertical cylinder: axis through (center_x, center_y), radius, from z_min to z_max [m]."""

    center: tuple[float, float]
    radius: float
    z_min: float
    z_max: float

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box (lower, upper) [m]."""
        cx, cy = self.center
        return (np.array([cx - self.radius, cy - self.radius, self.z_min]),
                np.array([cx + self.radius, cy + self.radius, self.z_max]))

    def base_area(self) -> float:
        """Horizontal cross-section [m^2]."""
        return float(np.pi * self.radius ** 2)

    def contains(self, x: np.ndarray) -> np.ndarray:
        """Mask of points [N, 3] inside."""
        cx, cy = self.center
        r2 = (x[:, 0] - cx) ** 2 + (x[:, 1] - cy) ** 2
        return (r2 <= self.radius ** 2) & (x[:, 2] >= self.z_min) & (x[:, 2] <= self.z_max)


Region = RegionBox | RegionCylinder


def diameters_for_target(distribution: SizeDistribution, rng: np.random.Generator, density: float,
                         count: int | None = None, mass: float | None = None,
                         fill_height: float | None = None, region: Region | None = None,
                         packing_fraction: float = 0.6) -> np.ndarray:
    """Diameters [m] for a target: a count, a total mass [kg], or a settled fill height [m] of the
    region's cross-section at `packing_fraction` (solid volume = fraction x area x height)."""
    given = [t is not None for t in (count, mass, fill_height)]
    if sum(given) != 1:
        raise ValueError("insertion: give exactly one of count, mass, fill_height")
    if count is not None:
        return distribution.sample(rng, int(count))
    if mass is not None:
        target_volume = mass / density
    else:
        target_volume = packing_fraction * region.base_area() * fill_height
    # Draw in batches until the solid volume reaches the target; the last particle may overshoot.
    estimate = int(target_volume / distribution.mean_volume() * 1.1) + 16
    d = distribution.sample(rng, estimate)
    while np.sum(np.pi / 6.0 * d ** 3) < target_volume:
        d = np.concatenate([d, distribution.sample(rng, estimate // 4 + 16)])
    cum = np.cumsum(np.pi / 6.0 * d ** 3)
    n = int(np.searchsorted(cum, target_volume) + 1)
    return d[:n]


@njit(cache=True)
def _pack(radii, kind, lo, hi, cyl_cx, cyl_cy, cyl_r, existing_x, existing_r, seed, max_attempts):
    """Random sequential addition; returns (positions, number placed)."""
    np.random.seed(seed)
    n = radii.shape[0]
    r_max = 0.0
    for k in range(n):
        r_max = max(r_max, radii[k])
    for k in range(existing_r.shape[0]):
        r_max = max(r_max, existing_r[k])
    cell = 2.0 * r_max
    pad = 2.0 * r_max
    dims = np.empty(3, np.int64)
    for a in range(3):
        dims[a] = max(1, int((hi[a] - lo[a] + 2 * pad) / cell) + 1)
    ncell = dims[0] * dims[1] * dims[2]
    total = n + existing_r.shape[0]
    head = -np.ones(ncell, np.int64)
    nxt = -np.ones(total, np.int64)
    px = np.zeros((total, 3))
    pr = np.zeros(total)
    m = 0
    for k in range(existing_r.shape[0]):
        inside = True
        for a in range(3):
            if existing_x[k, a] < lo[a] - pad or existing_x[k, a] > hi[a] + pad:
                inside = False
        if not inside:
            continue
        c = 0
        for a in range(2, -1, -1):
            ia = int((existing_x[k, a] - lo[a] + pad) / cell)
            ia = min(max(ia, 0), dims[a] - 1)
            c = c * dims[a] + ia
        for a in range(3):
            px[m, a] = existing_x[k, a]
        pr[m] = existing_r[k]
        nxt[m] = head[c]
        head[c] = m
        m += 1
    out = np.zeros((n, 3))
    placed = 0
    for k in range(n):
        r = radii[k]
        ok = False
        for attempt in range(max_attempts):
            if kind == 0:
                x = lo[0] + r + (hi[0] - lo[0] - 2 * r) * np.random.random()
                y = lo[1] + r + (hi[1] - lo[1] - 2 * r) * np.random.random()
            else:
                rho = (cyl_r - r) * np.sqrt(np.random.random())
                phi = 2.0 * np.pi * np.random.random()
                x = cyl_cx + rho * np.cos(phi)
                y = cyl_cy + rho * np.sin(phi)
            z = lo[2] + r + (hi[2] - lo[2] - 2 * r) * np.random.random()
            ix = min(max(int((x - lo[0] + pad) / cell), 0), dims[0] - 1)
            iy = min(max(int((y - lo[1] + pad) / cell), 0), dims[1] - 1)
            iz = min(max(int((z - lo[2] + pad) / cell), 0), dims[2] - 1)
            free = True
            for dz in range(-1, 2):
                jz = iz + dz
                if jz < 0 or jz >= dims[2] or not free:
                    continue
                for dy in range(-1, 2):
                    jy = iy + dy
                    if jy < 0 or jy >= dims[1] or not free:
                        continue
                    for dx in range(-1, 2):
                        jx = ix + dx
                        if jx < 0 or jx >= dims[0]:
                            continue
                        q = head[(jz * dims[1] + jy) * dims[0] + jx]
                        while q >= 0:
                            ddx = px[q, 0] - x
                            ddy = px[q, 1] - y
                            ddz = px[q, 2] - z
                            rr = pr[q] + r
                            if ddx * ddx + ddy * ddy + ddz * ddz < rr * rr:
                                free = False
                                break
                            q = nxt[q]
                        if not free:
                            break
            if free:
                c = (iz * dims[1] + iy) * dims[0] + ix
                px[m, 0] = x
                px[m, 1] = y
                px[m, 2] = z
                pr[m] = r
                nxt[m] = head[c]
                head[c] = m
                m += 1
                out[k, 0] = x
                out[k, 1] = y
                out[k, 2] = z
                placed += 1
                ok = True
                break
        if not ok:
            return out, placed
    return out, placed


def pack_region(region: Region, diameters: np.ndarray, seed: int, existing_positions: np.ndarray,
                existing_radii: np.ndarray, max_attempts: int = 5000, allow_partial: bool = False):
    """Non-overlapping random positions [m] for spheres of `diameters` [m] fully inside `region`,
    not overlapping the existing spheres. Larger spheres are placed first (their order in the result
    follows the input). Raises ValueError when the region is too small; with `allow_partial` returns
    (positions, placed mask) instead, placing what fits."""
    radii = 0.5 * np.asarray(diameters, float)
    lo, hi = region.bounds()
    if np.any(2 * radii.max(initial=0.0) > hi - lo):
        raise ValueError(f"insertion region {region} is smaller than the largest particle diameter "
                         f"{2 * radii.max():.4g} m")
    order = np.argsort(-radii, kind="stable")
    if isinstance(region, RegionBox):
        kind, cx, cy, cr = 0, 0.0, 0.0, 0.0
    else:
        kind, cx, cy, cr = 1, region.center[0], region.center[1], region.radius
    pos_sorted, placed = _pack(radii[order], kind, lo, hi, cx, cy, cr,
                               np.ascontiguousarray(existing_positions, dtype=np.float64).reshape(-1, 3),
                               np.ascontiguousarray(existing_radii, dtype=np.float64), int(seed), int(max_attempts))
    if allow_partial:
        mask_sorted = np.zeros(len(radii), bool)
        mask_sorted[:placed] = True
        positions = np.empty_like(pos_sorted)
        positions[order] = pos_sorted
        mask = np.empty(len(radii), bool)
        mask[order] = mask_sorted
        return positions[mask], mask
    if placed < len(radii):
        solid = np.sum(4.0 / 3.0 * np.pi * radii ** 3)
        volume = np.prod(hi - lo)
        raise ValueError(
            f"insertion: placed only {placed} of {len(radii)} particles in region {region} "
            f"(solid fraction asked {solid / volume:.2f} of the region's bounding box; random packing "
            f"reaches about 0.3): make the region larger, taller, or insert fewer particles")
    positions = np.empty_like(pos_sorted)
    positions[order] = pos_sorted
    return positions


@dataclass
class RateInsertion:
    """Particles inserted at a mass flow [kg/s] with an initial `velocity` [m/s] into a box `region`
    (for a feed chute: a thin box over the chute's mouth), from `start` to `end` [s], in batches every
    `interval` [s]. Mass that does not fit in a batch (region crowded) is owed to the next one."""

    region: RegionBox
    distribution: SizeDistribution
    material: str
    mass_flow: float
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    start: float = 0.0
    end: float = float("inf")
    interval: float | None = None
    seed: int = 1
    name: str = "insertion"
    inserted_mass: float = 0.0
    inserted_count: int = 0
    batches: int = 0

    def __post_init__(self) -> None:
        if not (self.mass_flow > 0 and np.isfinite(self.mass_flow)):
            raise ValueError(f"insertion '{self.name}': mass_flow = {self.mass_flow!r} is invalid; allowed: > 0 kg/s")
        if self.interval is None:
            # A batch fills the region's depth along the velocity, or 10 ms at rest.
            lo, hi = self.region.bounds()
            speed = float(np.linalg.norm(self.velocity))
            if speed > 0:
                direction = np.abs(np.asarray(self.velocity, float)) / speed
                depth = float(np.min((hi - lo)[direction > 0.5])) if np.any(direction > 0.5) else float(np.min(hi - lo))
                self.interval = max(depth / speed, 1e-4)
            else:
                self.interval = 0.01
        if not self.interval > 0:
            raise ValueError(f"insertion '{self.name}': interval = {self.interval!r} is invalid; allowed: > 0 s")

    def due(self, t: float) -> bool:
        """True when a batch is due at time t [s]."""
        if t < self.start - 1e-12 or t > self.end + 1e-12:
            return False
        return t >= self.start + self.batches * self.interval - 1e-12

    def batch(self, t: float, density: float, existing_positions: np.ndarray, existing_radii: np.ndarray):
        """(positions [m], diameters [m]) of the batch due at t: the mass owed up to t + interval."""
        horizon = min(t + self.interval, self.end) if np.isfinite(self.end) else t + self.interval
        owed = self.mass_flow * (horizon - self.start) - self.inserted_mass
        self.batches += 1
        rng = np.random.default_rng([self.seed, self.batches])
        if owed <= 0:
            return np.zeros((0, 3)), np.zeros(0)
        d = self.distribution.sample(rng, max(1, int(owed / (density * self.distribution.mean_volume())) + 8))
        mass = density * np.pi / 6.0 * d ** 3
        # Take particles while the total stays nearest the owed mass.
        cum = np.cumsum(mass)
        k = int(np.searchsorted(cum, owed))
        if k < len(d) and abs(cum[k] - owed) < abs((cum[k - 1] if k > 0 else 0.0) - owed):
            k += 1
        d = d[:k]
        if len(d) == 0:
            return np.zeros((0, 3)), np.zeros(0)
        positions, placed = pack_region(self.region, d, int(rng.integers(2**31)), existing_positions, existing_radii,
                                        max_attempts=200, allow_partial=True)
        d = d[placed]
        self.inserted_mass += float(np.sum(density * np.pi / 6.0 * d ** 3))
        self.inserted_count += len(d)
        return positions, d
