"""The belt trajectory: a closed, piecewise planar curve in the x-z plane (docs/reference_dissertation.md section 7).

Frame: x horizontal, z up, y = z x x points *into* the x-z picture (x right, z up). The elevator
axis is z; the tail (boot) drum centre is at (0, 0), the head drum centre at (0, H).

Angles are rotations about +y (the protocol's quaternion axis for a planar bucket), so a tangent
angle phi gives the unit tangent t = (cos phi, -sin phi) and the bucket-side normal
n = (sin phi, cos phi) (t rotated by -90 deg about y). Signed curvature kappa = d phi / ds; with
kappa > 0 the centre of curvature lies at -n, i.e. n points *away* from the drum centre, which is
where the buckets hang. The elevator belt runs clockwise in the x-z picture (a positive rotation
about +y): up the strand at x = -r_T, over the head drum, down the strand at x = +r_T.

Arc length s starts at the entry of the tail drum arc (the tangent point (r_T, 0)) and follows the
states of Fig. 5-5: tail arc -> up straight -> head arc -> down straight. The bottom of the tail drum
(the origin s0 of Fig. 5-24) is at s = pi r_T / 2 (`ElevatorTrajectory.s_tail_bottom`).

A segment only has to give its point, tangent angle, curvature and curvature rate over its own arc
length u in [0, length]; a clothoid (kappa linear in u, Fresnel integrals, chapter 6) fits the same
interface later. All evaluations are vectorised over numpy arrays of s.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np


def _tangent(phi):
    """Unit tangent (x, z) of tangent angle phi [rad] (rotation about +y)."""
    return np.stack([np.cos(phi), -np.sin(phi)], axis=-1)


def _normal(phi):
    """Bucket-side unit normal (x, z) of tangent angle phi [rad]."""
    return np.stack([np.sin(phi), np.cos(phi)], axis=-1)


@dataclass(frozen=True)
class Segment(ABC):
    """One piece of the trajectory, parameterised by its own arc length u in [0, length] [m].

    start: (x, z) [m] of the first point; angle0: tangent angle there [rad]. Subclasses give
    `angle(u)`, `curvature(u)` [1/m], `curvature_rate(u)` [1/m^2] and `point(u)` [m].
    """

    name: str
    start: tuple[float, float]
    angle0: float
    length: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.length) and self.length > 0.0):
            raise ValueError(f"segment {self.name!r}: length = {self.length} m must be finite and > 0")

    @abstractmethod
    def angle(self, u: np.ndarray) -> np.ndarray:
        """Tangent angle [rad] (rotation about +y) at local arc length u [m]."""

    @abstractmethod
    def curvature(self, u: np.ndarray) -> np.ndarray:
        """Signed curvature d(angle)/du [1/m]."""

    @abstractmethod
    def curvature_rate(self, u: np.ndarray) -> np.ndarray:
        """d(curvature)/du [1/m^2] (zero for lines and arcs; constant for a clothoid)."""

    @abstractmethod
    def point(self, u: np.ndarray) -> np.ndarray:
        """Point (x, z) [m], shape u.shape + (2,)."""

    @property
    def end(self) -> np.ndarray:
        return self.point(np.asarray(self.length))

    @property
    def end_angle(self) -> float:
        return float(self.angle(np.asarray(self.length)))


@dataclass(frozen=True)
class Line(Segment):
    """Straight line from `start` along tangent angle `angle0`."""

    def angle(self, u):
        return np.full(np.shape(u), self.angle0, dtype=float)

    def curvature(self, u):
        return np.zeros(np.shape(u))

    def curvature_rate(self, u):
        return np.zeros(np.shape(u))

    def point(self, u):
        u = np.asarray(u, dtype=float)
        return np.asarray(self.start, dtype=float) + u[..., None] * _tangent(self.angle0)


@dataclass(frozen=True)
class Arc(Segment):
    """Circular arc of signed curvature `kappa` [1/m] (> 0: turns in +y, buckets outside)."""

    kappa: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (math.isfinite(self.kappa) and self.kappa != 0.0):
            raise ValueError(f"arc {self.name!r}: kappa = {self.kappa} 1/m must be finite and "
                             f"non-zero (use a Line for kappa = 0)")

    def angle(self, u):
        return self.angle0 + self.kappa * np.asarray(u, dtype=float)

    def curvature(self, u):
        return np.full(np.shape(u), self.kappa, dtype=float)

    def curvature_rate(self, u):
        return np.zeros(np.shape(u))

    def point(self, u):
        phi = self.angle(u)
        k, p0 = self.kappa, self.angle0
        # integral of the tangent (cos phi, -sin phi) over u, exact
        dx = (np.sin(phi) - math.sin(p0)) / k
        dz = (np.cos(phi) - math.cos(p0)) / k
        return np.asarray(self.start, dtype=float) + np.stack([dx, dz], axis=-1)

    @property
    def centre(self) -> np.ndarray:
        """Centre of curvature (x, z) [m]: start - n(angle0) / kappa."""
        return np.asarray(self.start, dtype=float) - _normal(self.angle0) / self.kappa


_GL_X, _GL_W = np.polynomial.legendre.leggauss(32)


@dataclass(frozen=True)
class Clothoid(Segment):
    """Clothoid (Euler spiral): curvature linear from kappa0 to kappa1 [1/m] over the length.

    The point is the integral of the tangent by 32-point Gauss-Legendre quadrature (exact to
    round-off for turning angles of a few radians; chapter 6 uses <= 90 deg). A clothoid between a
    straight and an arc gives a finite belt-direction angular acceleration v^2 kappa' (a jerk
    limit) instead of the Dirac pulse at a tangent point.
    """

    kappa0: float = 0.0
    kappa1: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (math.isfinite(self.kappa0) and math.isfinite(self.kappa1)):
            raise ValueError(f"clothoid {self.name!r}: kappa0 = {self.kappa0}, kappa1 = {self.kappa1} "
                             f"1/m must be finite")

    @property
    def rate(self) -> float:
        return (self.kappa1 - self.kappa0) / self.length

    def angle(self, u):
        u = np.asarray(u, dtype=float)
        return self.angle0 + self.kappa0 * u + 0.5 * self.rate * u * u

    def curvature(self, u):
        return self.kappa0 + self.rate * np.asarray(u, dtype=float)

    def curvature_rate(self, u):
        return np.full(np.shape(u), self.rate, dtype=float)

    def point(self, u):
        u = np.asarray(u, dtype=float)
        sig = 0.5 * u[..., None] * (_GL_X + 1.0)          # nodes on [0, u]
        tang = _tangent(self.angle(sig))                  # (..., 32, 2)
        integral = 0.5 * u[..., None] * np.einsum("...ij,i->...j", tang, _GL_W)
        return np.asarray(self.start, dtype=float) + integral


class Trajectory:
    """A closed chain of segments; s in [0, length) wraps (any real s is taken modulo length).

    Angles are unwrapped over one lap: `angle(s)` runs from angle0 of the first segment to
    angle0 + (total turning) at s -> length (2 pi for a convex belt loop).
    """

    def __init__(self, segments: list[Segment], tol_m: float = 1e-9, tol_rad: float = 1e-9):
        if not segments:
            raise ValueError("trajectory: segments must not be empty")
        self.segments = list(segments)
        for i, seg in enumerate(self.segments):
            nxt = self.segments[(i + 1) % len(self.segments)]
            gap = float(np.linalg.norm(seg.end - np.asarray(nxt.start, dtype=float)))
            if gap > tol_m:
                raise ValueError(f"trajectory: segment {seg.name!r} ends {gap:.3g} m away from the "
                                 f"start of {nxt.name!r} (allowed: <= {tol_m} m); the curve must be "
                                 f"closed and continuous")
            turn = (nxt.angle0 - seg.end_angle) / (2.0 * math.pi)
            if abs(turn - round(turn)) * 2.0 * math.pi > tol_rad:
                raise ValueError(f"trajectory: tangent angle jumps from {seg.end_angle:.6g} rad "
                                 f"(end of {seg.name!r}) to {nxt.angle0:.6g} rad (start of "
                                 f"{nxt.name!r}); a belt has a continuous tangent")
        self.lengths = np.array([seg.length for seg in self.segments])
        self.starts = np.concatenate([[0.0], np.cumsum(self.lengths)])  # n+1 entries, last = length
        self.length = float(self.starts[-1])
        # unwrapped angle offsets so angle(s) is continuous along one lap
        offsets = [0.0]
        for i in range(1, len(self.segments)):
            prev, seg = self.segments[i - 1], self.segments[i]
            target = prev.end_angle + offsets[-1]
            offsets.append(target - seg.angle0)
        self._angle_offsets = np.array(offsets)
        # curvature jump entering segment i from segment i-1 [1/m]: the impulse the bucket sees
        self.curvature_jumps = np.array([
            float(seg.curvature(np.asarray(0.0)))
            - float(self.segments[i - 1].curvature(np.asarray(self.segments[i - 1].length)))
            for i, seg in enumerate(self.segments)])
        self.names = [seg.name for seg in self.segments]

    # ------------------------------------------------------------------ location
    def wrap(self, s) -> np.ndarray:
        """s modulo the length, in [0, length) [m]."""
        w = np.mod(np.asarray(s, dtype=float), self.length)
        return np.where(w >= self.length, 0.0, w)  # mod can round up to length

    def segment_at(self, s) -> np.ndarray:
        """Index of the segment (state of Fig. 5-5) holding s; a boundary belongs to the next one."""
        idx = np.searchsorted(self.starts, self.wrap(s), side="right") - 1
        return np.clip(idx, 0, len(self.segments) - 1)

    def locate(self, s) -> tuple[np.ndarray, np.ndarray]:
        """(segment index, local arc length u [m]) of s."""
        w = self.wrap(s)
        idx = self.segment_at(w)
        return idx, w - self.starts[idx]

    def _eval(self, s, what: str, trailing: tuple = ()) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        idx, u = self.locate(s)
        out = np.empty(s.shape + trailing)
        for i, seg in enumerate(self.segments):
            mask = idx == i
            if np.any(mask):
                out[mask] = getattr(seg, what)(u[mask])
        return out

    # ------------------------------------------------------------------ geometry
    def point(self, s) -> np.ndarray:
        """Point (x, z) [m] at arc length s, shape s.shape + (2,)."""
        return self._eval(s, "point", (2,))

    def angle(self, s) -> np.ndarray:
        """Tangent angle [rad] (rotation about +y), unwrapped over one lap."""
        idx, _ = self.locate(s)
        return self._eval(s, "angle") + self._angle_offsets[idx]

    def tangent(self, s) -> np.ndarray:
        """Unit tangent (x, z) in the direction of increasing s."""
        return _tangent(self.angle(s))

    def normal(self, s) -> np.ndarray:
        """Bucket-side unit normal (x, z): away from the drum centre on the drums."""
        return _normal(self.angle(s))

    def curvature(self, s) -> np.ndarray:
        """Signed curvature [1/m] (right-hand limit at a boundary)."""
        return self._eval(s, "curvature")

    def curvature_rate(self, s) -> np.ndarray:
        """d(curvature)/ds [1/m^2] inside the segments (the jumps are in `curvature_jumps`)."""
        return self._eval(s, "curvature_rate")

    def frame(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(segment index, angle [rad], curvature [1/m], curvature rate [1/m^2]) in one pass."""
        s = np.asarray(s, dtype=float)
        idx, u = self.locate(s)
        ang, kap, rate = np.empty(s.shape), np.empty(s.shape), np.empty(s.shape)
        for i, seg in enumerate(self.segments):
            mask = idx == i
            if np.any(mask):
                um = u[mask]
                ang[mask] = seg.angle(um) + self._angle_offsets[i]
                kap[mask] = seg.curvature(um)
                rate[mask] = seg.curvature_rate(um)
        return idx, ang, kap, rate

    def segment_name(self, s) -> list[str]:
        return [self.names[i] for i in np.atleast_1d(self.segment_at(s))]

    @property
    def max_abs_curvature(self) -> float:
        """Largest |kappa| [1/m], sampled (exact for lines and arcs)."""
        best = 0.0
        for seg in self.segments:
            u = np.linspace(0.0, seg.length, 17)
            best = max(best, float(np.max(np.abs(seg.curvature(u)))))
        return best


class ElevatorTrajectory(Trajectory):
    """Belt line of a vertical elevator with two equal drums (radius r_T at the bucket line)."""

    def __init__(self, r_t: float, axis_distance: float):
        self.r_t, self.axis_distance = float(r_t), float(axis_distance)
        r, h = self.r_t, self.axis_distance
        kappa = 1.0 / r
        super().__init__([
            Arc("tail_arc", (r, 0.0), 0.5 * math.pi, math.pi * r, kappa),
            Line("up_straight", (-r, 0.0), 1.5 * math.pi, h),
            Arc("head_arc", (-r, h), 1.5 * math.pi, math.pi * r, kappa),
            Line("down_straight", (r, h), 2.5 * math.pi, h),
        ])

    @property
    def s_tail_bottom(self) -> float:
        """Arc length of the bottom point (0, -r_T) of the tail drum [m] (s0 of Fig. 5-24)."""
        return 0.5 * math.pi * self.r_t


def smoothed_elevator_trajectory(r_t: float, axis_distance: float,
                                 transition_length: float) -> Trajectory:
    """Elevator belt line with clothoid transitions (a jerk limit) at all four tangent points.

    Each drum: clothoid (kappa 0 -> 1/r_t, length transition_length [m]) + arc of radius r_t about
    the drum centre + clothoid back to 0. The clothoids turn by L / (2 r_t) each; the straights move
    outward a little (|x| > r_t), as in variant I of chapter 6 (drum radius kept).
    """
    if not (math.isfinite(r_t) and r_t > 0.0):
        raise ValueError(f"r_t = {r_t} m is not allowed (allowed: finite, > 0)")
    limit = math.pi * r_t  # both clothoids together may turn at most pi
    if not (math.isfinite(transition_length) and 0.0 < transition_length < limit):
        raise ValueError(f"transition_length = {transition_length} m is not allowed (allowed: "
                         f"0 < transition_length < pi r_t = {limit:.6g} m)")
    k, lc = 1.0 / r_t, float(transition_length)
    turn = 0.5 * lc * k
    # tail part built from the origin, then shifted so the arc centre is the drum centre (0, 0)
    c1 = Clothoid("tail_in", (0.0, 0.0), 0.5 * math.pi, lc, 0.0, k)
    p1 = c1.end
    centre = p1 - _normal(c1.end_angle) / k
    shift = -centre
    c1 = Clothoid("tail_in", tuple(shift), 0.5 * math.pi, lc, 0.0, k)
    arc_len = (math.pi - 2.0 * turn) * r_t
    a1 = Arc("tail_arc", tuple(c1.end), c1.end_angle, arc_len, k)
    c2 = Clothoid("tail_out", tuple(a1.end), a1.end_angle, lc, k, 0.0)
    p0, p3 = np.asarray(c1.start), c2.end
    straight = axis_distance - p0[1] - p3[1]
    if not straight > 0.0:
        raise ValueError(f"axis_distance = {axis_distance} m is not allowed (allowed: > "
                         f"{p0[1] + p3[1]:.6g} m for these transitions)")
    up = Line("up_straight", tuple(p3), c2.end_angle, straight)
    h1 = Clothoid("head_in", tuple(up.end), up.angle0, lc, 0.0, k)
    a2 = Arc("head_arc", tuple(h1.end), h1.end_angle, arc_len, k)
    h2 = Clothoid("head_out", tuple(a2.end), a2.end_angle, lc, k, 0.0)
    down = Line("down_straight", tuple(h2.end), h2.end_angle, straight)
    return Trajectory([c1, a1, c2, up, h1, a2, h2, down])


def elevator_trajectory(r_t: float, axis_distance: float) -> ElevatorTrajectory:
    """The belt line of a vertical elevator: length 2 H + 2 pi r_T.

    r_t: drum radius plus belt thickness [m] (0.205 for the test elevator); axis_distance: head
    to tail drum centre H [m] (5.5). Errors name the field, value and allowed range.
    """
    if not (math.isfinite(r_t) and r_t > 0.0):
        raise ValueError(f"r_t = {r_t} m is not allowed (allowed: finite, > 0)")
    if not (math.isfinite(axis_distance) and axis_distance > 2.0 * r_t):
        raise ValueError(f"axis_distance = {axis_distance} m is not allowed (allowed: > 2 r_t = "
                         f"{2.0 * r_t:.6g} m, so the drums do not overlap)")
    return ElevatorTrajectory(r_t, axis_distance)


def lowest_point_s(trajectory: Trajectory) -> float:
    """Arc length [m] of the lowest point of the belt line (s0 of Fig. 5-24)."""
    exact = getattr(trajectory, "s_tail_bottom", None)
    if exact is not None:
        return float(exact)
    s = np.linspace(0.0, trajectory.length, 20001)
    k = int(np.argmin(trajectory.point(s)[:, 1]))
    lo, hi = s[max(k - 1, 0)], s[min(k + 1, len(s) - 1)]
    for _ in range(80):                                  # golden section on z(s)
        m1, m2 = lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo)
        if trajectory.point(m1)[1] < trajectory.point(m2)[1]:
            hi = m2
        else:
            lo = m1
    return float(0.5 * (lo + hi))


# ------------------------------------------------------------------ clothoid boots (chapter 6)
BOOT_SHAPES = ("circle", "clothoid-I", "clothoid-II", "clothoid")
VARIANT_I_TAU_DEG = 60.0                 # section 6.2.1: the tangent angle chosen
VARIANT_II_HALF_SPACING_M = 0.2          # section 6.2.2: P0 = [0.2, 0.2] m, strands kept at x = +-0.2 m
VARIANT_II_APEX_DEPTH_M = 0.2            # section 6.2.2: apex P = [0, -0.2] m


def clothoid_end(tau_rad: float, radius_m: float) -> tuple[float, float]:
    """End of a clothoid from a straight (curvature 0) to radius R [m] turning by the tangent angle
    tau [rad] (Eq. 135-138: L = 2 tau R, a^2 = L R): (X, Z) [m], X across and Z along the straight's
    direction, by the exact Fresnel integrals X = a sqrt(pi) S(L / (a sqrt(pi))), Z = a sqrt(pi) C(...)
    (Eq. 136-137; the series Eq. 139-140 are their expansions)."""
    from scipy.special import fresnel

    tau, r = _positive("tau_rad", tau_rad), _positive("radius_m", radius_m)
    a = r * math.sqrt(2.0 * tau)
    s, c = fresnel(math.sqrt(2.0 * tau / math.pi))
    return float(a * math.sqrt(math.pi) * s), float(a * math.sqrt(math.pi) * c)


def circle_shift(tau_rad: float, radius_m: float) -> float:
    """Circle deviation Delta R [m] of a clothoid transition (Fig. 6-1, 6-2): how far the straight
    lies outside a circle of radius R [m] that the clothoid of tangent angle tau [rad] runs into,
    X(L) - R (1 - cos tau). A belt on clothoid + arc + clothoid about the drum centre has its
    strands at R + Delta R."""
    x, _ = clothoid_end(tau_rad, radius_m)
    return x - radius_m * (1.0 - math.cos(tau_rad))


def apex_radius_for_half_spacing(half_spacing_m: float, tau_rad: float = 0.5 * math.pi) -> float:
    """Radius R [m] at the apex of two clothoids without an arc (tangent angle tau [rad] each) whose
    strands lie half_spacing_m [m] beside the apex, X(L) = half spacing (Eq. 142-145 exactly: X is
    proportional to R). Variant II: 0.2 m, tau = 90 deg give R = 0.1453 m (the text: 0.145 m)."""
    x1, _ = clothoid_end(tau_rad, 1.0)
    return _positive("half_spacing_m", half_spacing_m) / x1


def _positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} = {value!r} is not allowed (allowed: finite, > 0)")
    return float(value)


class TransitionTrajectory(Trajectory):
    """Belt line whose tail is clothoid + arc + clothoid (chapter 6) and whose head is a circle
    through the strands: tail_in (curvature 0 -> 1/R over L = 2 tau R), tail_arc (radius R, turning
    pi - 2 tau; left out at tau = 90 deg), tail_out, up_straight, head_arc, down_straight. The tail's
    lowest point (the apex) is at (0, -apex_depth_m); the strands at x = +-half_spacing_m; the axis
    distance is set so the belt is `belt_length_m` long (the circle's, so the same belt and buckets
    fit). Attributes (SI): tau_rad, apex_radius_m, apex_depth_m, half_spacing_m, circle_shift_m,
    axis_distance, tail_top_m (height where the tail curves join the strands)."""

    def __init__(self, tau_rad: float, apex_radius_m: float, belt_length_m: float, apex_depth_m: float | None = None):
        tau = _positive("tau_rad", tau_rad)
        if tau > 0.5 * math.pi * (1.0 + 1e-12):
            raise ValueError(f"tau = {math.degrees(tau):.6g} deg is not allowed (allowed: 0 < tau <= 90 deg: two "
                             "clothoids turn the belt by at most 180 deg)")
        tau = min(tau, 0.5 * math.pi)
        r = _positive("apex_radius_m", apex_radius_m)
        depth = r if apex_depth_m is None else _positive("apex_depth_m", apex_depth_m)
        k, lc = 1.0 / r, 2.0 * tau * r
        arc_len = (math.pi - 2.0 * tau) * r
        x_c, z_c = clothoid_end(tau, r)
        # tail_in ends turned by tau, (x_c, z_c) from its start; the arc about (0, z) is symmetric
        half = x_c + r * math.cos(tau)                    # = R + Delta R
        z_top = -depth + z_c - r * math.sin(tau) + r      # the apex (arc middle) at (0, -depth)
        segs = [Clothoid("tail_in", (half, z_top), 0.5 * math.pi, lc, 0.0, k)]
        if arc_len > 1e-12 * r:
            segs.append(Arc("tail_arc", tuple(segs[-1].end), segs[-1].end_angle, arc_len, k))
        else:
            arc_len = 0.0
        segs.append(Clothoid("tail_out", tuple(segs[-1].end), segs[-1].end_angle, lc, k, 0.0))
        tail_len = 2.0 * lc + arc_len
        straight = 0.5 * (_positive("belt_length_m", belt_length_m) - tail_len - math.pi * half)
        if straight <= 2.0 * half:
            raise ValueError(f"belt_length_m = {belt_length_m} m is not allowed (allowed: > "
                             f"{tail_len + 5.0 * math.pi * half:.6g} m for this tail)")
        h = z_top + straight
        segs += [Line("up_straight", (-half, z_top), 1.5 * math.pi, straight),
                 Arc("head_arc", (-half, h), 1.5 * math.pi, math.pi * half, 1.0 / half),
                 Line("down_straight", (half, h), 2.5 * math.pi, straight)]
        super().__init__(segs, tol_m=1e-8)
        self.tau_rad, self.apex_radius_m, self.apex_depth_m = tau, r, depth
        self.half_spacing_m, self.circle_shift_m = half, half - r
        self.axis_distance, self.tail_top_m = h, z_top
        self.tail_length_m = tail_len

    @property
    def s_tail_bottom(self) -> float:
        """Arc length [m] of the apex (the lowest point, s0 of Fig. 5-24): the middle of the tail."""
        return 0.5 * self.tail_length_m


def boot_trajectory(shape: str = "circle", r_t: float = 0.205, axis_distance: float = 5.5,
                    tau_deg: float | None = None, apex_radius_m: float | None = None) -> Trajectory:
    """The belt line of a boot shape (BOOT_SHAPES), all with the circle's belt length 2 H + 2 pi r_T:
    'circle' the drum (r_t [m], axis distance H [m]); 'clothoid-I' variant I (section 6.2.1: the
    drum radius kept, clothoid + arc + clothoid about the drum centre, tau = 60 deg); 'clothoid-II'
    variant II (section 6.2.2: no arc, tau = 90 deg, strands at x = +-0.2 m, apex at (0, -0.2) m,
    R = 0.1453 m); 'clothoid' variant I's family at `tau_deg` in (0, 90] and `apex_radius_m`
    (default r_t), the arc about the drum centre."""
    if shape not in BOOT_SHAPES:
        raise ValueError(f"boot = {shape!r} is not allowed (allowed: {', '.join(BOOT_SHAPES)})")
    if shape == "circle":
        if tau_deg is not None or apex_radius_m is not None:
            raise ValueError("tau_deg / apex_radius_m are not allowed with boot = 'circle' (allowed: a clothoid boot)")
        return elevator_trajectory(r_t, axis_distance)
    length = elevator_trajectory(r_t, axis_distance).length
    if shape == "clothoid-II":
        if apex_radius_m is not None:
            raise ValueError("apex_radius_m is not allowed with boot = 'clothoid-II' (it follows from the strand "
                             "spacing; allowed: boot = 'clothoid')")
        tau = math.radians(90.0 if tau_deg is None else tau_deg)
        return TransitionTrajectory(tau, apex_radius_for_half_spacing(VARIANT_II_HALF_SPACING_M, tau), length,
                                    VARIANT_II_APEX_DEPTH_M)
    if tau_deg is None:
        tau_deg = VARIANT_I_TAU_DEG
    if shape == "clothoid-I" and tau_deg != VARIANT_I_TAU_DEG:
        raise ValueError(f"tau_deg = {tau_deg!r} is not allowed with boot = 'clothoid-I' (allowed: "
                         f"{VARIANT_I_TAU_DEG:g}; another angle: boot = 'clothoid')")
    if not (isinstance(tau_deg, (int, float)) and math.isfinite(tau_deg) and 0.0 < tau_deg <= 90.0):
        raise ValueError(f"tau_deg = {tau_deg!r} is not allowed (allowed: 0 < tau_deg <= 90)")
    r = r_t if apex_radius_m is None else _positive("apex_radius_m", apex_radius_m)
    return TransitionTrajectory(math.radians(tau_deg), r, length)
