"""Per-bucket scooping measures of the dissertation (section 5.2.3, Eq. 134, Fig. 5-24, Table 5-3).

Path coordinate: s [m] is the belt arc length of a bucket's joint measured from s0, the lowest
point of the belt line ((0, -r_i) with r_i = r_T = 0.205 m for the circular boot, Fig. 5-24),
positive in the belt's travel (towards the loaded, up-going strand), negative before it (the
return, down-going strand). The measured range is s = -0.5 ... 1.5 m.

Quadrants (Fig. 5-24; our numbering in travel order, the axes through the tail drum centre):
    1: s < s_a           return strand above the drum centre (down-going)
    2: s_a <= s < 0      first quarter of the drum, to the bottom s0
    3: 0 <= s < s_b      second quarter of the drum, up to the loaded strand
    4: s >= s_b          loaded strand above the drum centre (up-going)
s_a, s_b are where the belt line crosses the drum centre's height: -+pi r_T / 2 = -+0.322 m for the
circular boot (`quadrant_boundaries` computes them for any belt line).

Measures of one bucket (`bucket_measures`), from its contact-force history F_B(t) [N] (all grains on
the bucket) and its velocity history v(t) [m/s] sampled at the same times:
- scooping resistance F_S = -F_B . v / |v|                         (Eq. 134) [N]
  (a force against the motion is positive: the bulk resists; bulk pushing the bucket along is
  negative);
- scooping work W_S = integral of F_S ds over s = -0.5 ... 1.5 m   [N m = J], the trapezoid rule
  over the samples, with F_S interpolated linearly to the range ends (exact for F_S linear in s);
  W_S(s) is the running integral (Figs. 5-27 / 5-29);
- lifting resistance F_H [N]: the mean of F_S over the lifting window s = 1.0 ... 1.5 m on the
  loaded straight (above the chute, whose top edge is at s = 0.67 m on the loaded side of the
  default boot, and above the bed), where only the weight of the carried load remains at constant
  speed: F_H = m0 g;
- carried mass m0 [kg]: the mass counted in the bucket at removal when given, else F_H / g (the
  dissertation's reading: Table 5-3 has m0 = F_H / g within 5 %);
- fill grade eta = m0 / (rho_bulk V_bucket) with V_bucket = the parametric bucket's water-fill
  volume 0.9033 dm^3 (`dembody.geometry.bucket.water_fill_volume(BucketGeometry())`; the
  dissertation's F_H / eta = 5.96 N implies 0.900 dm^3 at 675 kg/m^3) [-];
- specific scooping work W_SS = W_S / m0 [N m/kg = J/kg].

Means over buckets (`scooping_result`): W_S,mean and m0,mean are arithmetic means over the buckets
at steady state; W_SS,mean is given both as mean(W_S) / mean(m0) (`wss_mean_of_means`) and as the
mean of the buckets' W_SS (`wss_mean_of_ratios`); Table 5-3 does not say which it printed.

Steady state (`steady_state`): the running means of W_S and of m0 over the last N buckets and over
the N buckets before them differ by less than rel_tol of the last mean, both (default N = 10,
rel_tol = 0.05). The criterion is written into the result.
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import asdict, dataclass, field

import numpy as np

from dembody.geometry.bucket import BucketGeometry, water_fill_volume

GRAVITY = 9.81                                           # m/s^2
BULK_DENSITY_PVC = 675.0                                 # kg/m^3 (docs/reference_dissertation.md section 5)
BUCKET_VOLUME_M3 = water_fill_volume(BucketGeometry())   # 9.033e-4 m^3 = 0.9033 dm^3
MEASURE_RANGE_M = (-0.5, 1.5)                            # Fig. 5-24
LIFT_WINDOW_M = (1.0, 1.5)                               # straight part for F_H
STEADY_WINDOW = 10                                       # buckets
STEADY_REL_TOL = 0.05
MASS_BALANCE_TOL = 0.005                                 # issue 18: within 0.5 %
FEED_SIDES = ("return", "loaded")


def _range_error(name: str, value, allowed: str) -> ValueError:
    return ValueError(f"scooping: {name} = {value!r} is not allowed (allowed: {allowed})")


def _finite(name: str, value, lo: float = -math.inf, strict: bool = False) -> float:
    ok = isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool) \
        and math.isfinite(value) and (value > lo if strict else value >= lo)
    if not ok:
        raise _range_error(name, value, "finite" + ("" if lo == -math.inf else f", {'>' if strict else '>='} {lo:g}"))
    return float(value)


# ------------------------------------------------------------------------------ path
def path_coordinate(s_belt, s0: float, belt_length: float) -> np.ndarray:
    """Path coordinate s [m] in [-L/2, L/2) of belt arc lengths s_belt [m]: 0 at the lowest point
    s0 [m] of the belt line, positive in travel (see the module docstring)."""
    half = 0.5 * belt_length
    return np.mod(np.asarray(s_belt, float) - s0 + half, belt_length) - half


def quadrant_boundaries(trajectory=None, s0: float | None = None, centre_z: float = 0.0) -> tuple[float, float]:
    """(s_a, s_b) [m]: the path coordinates where the belt line crosses the drum centre's height
    centre_z [m] before and after the lowest point (default: the test elevator, -+pi r_T / 2)."""
    if trajectory is None:
        from dembody.elevator.trajectory import elevator_trajectory
        trajectory = elevator_trajectory(0.205, 5.5)
    if s0 is None:
        from dembody.elevator.trajectory import lowest_point_s
        s0 = lowest_point_s(trajectory)
    out = []
    for side in (-1.0, 1.0):
        lo, hi = 0.0, side * 0.499 * trajectory.length
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            if trajectory.point(trajectory.wrap(s0 + mid))[1] < centre_z:
                lo = mid
            else:
                hi = mid
        out.append(float(0.5 * (lo + hi)))
    return out[0], out[1]


def quadrant(s, boundaries: tuple[float, float] | None = None) -> np.ndarray:
    """Quadrant 1 ... 4 of path coordinates s [m] (module docstring); a boundary belongs to the next."""
    s_a, s_b = boundaries if boundaries is not None else quadrant_boundaries()
    s = np.asarray(s, float)
    return 1 + (s >= s_a).astype(int) + (s >= 0.0).astype(int) + (s >= s_b).astype(int)


# ------------------------------------------------------------------------------ measures
def scooping_resistance(force_n, velocity_m_per_s) -> np.ndarray:
    """F_S = -F_B . v / |v| [N] per sample (Eq. 134); force and velocity [n, 2] (x, z) or [n, 3].
    A sample with |v| = 0 (or not finite) raises: the direction of motion is undefined there."""
    f = np.atleast_2d(np.asarray(force_n, float))
    v = np.atleast_2d(np.asarray(velocity_m_per_s, float))
    if f.shape != v.shape or f.shape[-1] not in (2, 3):
        raise _range_error("force_n / velocity_m_per_s shapes", (f.shape, v.shape),
                           "equal shapes [n, 2] or [n, 3]")
    speed = np.linalg.norm(v, axis=1)
    bad = ~(np.isfinite(speed) & (speed > 0.0))
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise _range_error(f"velocity_m_per_s[{k}]", v[k].tolist(), "finite, non-zero (|v| > 0)")
    if not np.all(np.isfinite(f)):
        raise _range_error("force_n", "non-finite values", "finite")
    return -np.einsum("ij,ij->i", f, v) / speed


def _window(s: np.ndarray, y: np.ndarray, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """Samples of y(s) inside [lo, hi] with linearly interpolated values at lo and hi added."""
    inside = (s > lo) & (s < hi)
    ss = np.r_[lo, s[inside], hi]
    return ss, np.r_[np.interp(lo, s, y), y[inside], np.interp(hi, s, y)]


def scooping_work(s, f_s, s_range: tuple[float, float] = MEASURE_RANGE_M) -> float:
    """W_S = integral of F_S ds over s_range [m] [J], trapezoid rule over the samples with F_S
    interpolated linearly to the range ends. s must increase strictly and cover s_range."""
    s, f = _check_path(s, f_s, s_range)
    ss, ff = _window(s, f, *s_range)
    return float(np.trapezoid(ff, ss) if hasattr(np, "trapezoid") else np.trapz(ff, ss))


def cumulative_work(s, f_s, s_range: tuple[float, float] = MEASURE_RANGE_M) -> tuple[np.ndarray, np.ndarray]:
    """(s, W_S(s)) [m, J]: the running trapezoid integral of F_S from the start of s_range."""
    s, f = _check_path(s, f_s, s_range)
    ss, ff = _window(s, f, *s_range)
    return ss, np.r_[0.0, np.cumsum(0.5 * (ff[1:] + ff[:-1]) * np.diff(ss))]


def lifting_resistance(s, f_s, window: tuple[float, float] = LIFT_WINDOW_M) -> float:
    """F_H [N]: the path-mean of F_S over the lifting window (integral / length, trapezoid)."""
    s, f = _check_path(s, f_s, window)
    ss, ff = _window(s, f, *window)
    work = float(np.sum(0.5 * (ff[1:] + ff[:-1]) * np.diff(ss)))
    return work / (window[1] - window[0])


def _check_path(s, f_s, s_range) -> tuple[np.ndarray, np.ndarray]:
    s, f = np.asarray(s, float).ravel(), np.asarray(f_s, float).ravel()
    if s.shape != f.shape or len(s) < 2:
        raise _range_error("s / f_s lengths", (len(s), len(f)), "equal, >= 2 samples")
    if not np.all(np.isfinite(s)) or np.any(np.diff(s) <= 0.0):
        raise _range_error("s", "not strictly increasing", "strictly increasing, finite path coordinates")
    lo, hi = s_range
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise _range_error("s_range", s_range, "finite (lo, hi) with lo < hi")
    if s[0] > lo or s[-1] < hi:
        raise _range_error("s", f"{s[0]:.6g} ... {s[-1]:.6g} m", f"samples covering {lo:g} ... {hi:g} m")
    return s, f


@dataclass
class BucketMeasures:
    """Measures of one bucket (SI; module docstring). work_by_quadrant_j: W_S split at the quadrant
    boundaries (sums to work_j)."""

    bucket: int
    work_j: float
    lifting_resistance_n: float
    carried_mass_kg: float
    carried_mass_from_lift_kg: float
    mass_source: str
    fill_grade: float
    specific_work_j_per_kg: float
    peak_resistance_n: float
    peak_resistance_s_m: float
    work_by_quadrant_j: list[float]
    bucket_volume_m3: float
    bulk_density_kg_per_m3: float
    s_range_m: tuple[float, float]
    lift_window_m: tuple[float, float]
    s_m: np.ndarray = field(repr=False)
    resistance_n: np.ndarray = field(repr=False)
    work_curve_s_m: np.ndarray = field(repr=False)
    work_curve_j: np.ndarray = field(repr=False)

    def to_dict(self, curves: bool = False) -> dict:
        d = {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()
             if not isinstance(v, np.ndarray)}
        if curves:
            d.update(s_m=self.s_m.tolist(), resistance_n=self.resistance_n.tolist(),
                     work_curve_s_m=self.work_curve_s_m.tolist(), work_curve_j=self.work_curve_j.tolist())
        return d


def bucket_measures(s, force_n, velocity_m_per_s, bucket: int = 0, carried_mass_kg: float | None = None,
                    bucket_volume_m3: float = BUCKET_VOLUME_M3, bulk_density_kg_per_m3: float = BULK_DENSITY_PVC,
                    s_range: tuple[float, float] = MEASURE_RANGE_M, lift_window: tuple[float, float] = LIFT_WINDOW_M,
                    boundaries: tuple[float, float] | None = None, gravity: float = GRAVITY) -> BucketMeasures:
    """All measures of one bucket from its path coordinates s [m] (increasing), contact force [N]
    and velocity [m/s] histories ([n, 2] or [n, 3]); carried_mass_kg [kg] counted at removal, or
    None for F_H / g. Raises on |v| = 0, a non-increasing s, a history not covering the ranges,
    or a non-positive carried mass (W_SS undefined)."""
    v_b = _finite("bucket_volume_m3", bucket_volume_m3, 0.0, strict=True)
    rho = _finite("bulk_density_kg_per_m3", bulk_density_kg_per_m3, 0.0, strict=True)
    g = _finite("gravity", gravity, 0.0, strict=True)
    f_s = scooping_resistance(force_n, velocity_m_per_s)
    s_arr = np.asarray(s, float).ravel()
    work = scooping_work(s_arr, f_s, s_range)
    curve_s, curve_w = cumulative_work(s_arr, f_s, s_range)
    f_h = lifting_resistance(s_arr, f_s, lift_window)
    m_lift = f_h / g
    if carried_mass_kg is None:
        m0, source = m_lift, "lifting resistance F_H / g"
    else:
        m0, source = _finite("carried_mass_kg", carried_mass_kg, 0.0), "counted at removal"
    if not m0 > 0.0:
        raise _range_error("carried mass m0", m0, "> 0 kg (W_SS = W_S / m0 is undefined for an empty bucket)")
    b = boundaries if boundaries is not None else quadrant_boundaries()
    cuts = [s_range[0]] + [c for c in (b[0], 0.0, b[1]) if s_range[0] < c < s_range[1]] + [s_range[1]]
    by_quadrant = [0.0, 0.0, 0.0, 0.0]
    for lo, hi in itertools.pairwise(cuts):
        by_quadrant[int(quadrant(0.5 * (lo + hi), b)) - 1] += scooping_work(s_arr, f_s, (lo, hi))
    inside = (s_arr >= s_range[0]) & (s_arr <= s_range[1])
    k = int(np.argmax(np.where(inside, f_s, -np.inf)))
    return BucketMeasures(bucket=int(bucket), work_j=work, lifting_resistance_n=f_h, carried_mass_kg=float(m0),
                          carried_mass_from_lift_kg=float(m_lift), mass_source=source,
                          fill_grade=float(m0 / (rho * v_b)), specific_work_j_per_kg=float(work / m0),
                          peak_resistance_n=float(f_s[k]), peak_resistance_s_m=float(s_arr[k]),
                          work_by_quadrant_j=by_quadrant, bucket_volume_m3=v_b, bulk_density_kg_per_m3=rho,
                          s_range_m=tuple(map(float, s_range)), lift_window_m=tuple(map(float, lift_window)),
                          s_m=s_arr, resistance_n=f_s,
                          work_curve_s_m=curve_s, work_curve_j=curve_w)


# ------------------------------------------------------------------------------ steady state
@dataclass
class SteadyState:
    """Result of the steady-state test (module docstring), with the criterion in words."""

    steady: bool
    window: int
    rel_tol: float
    buckets: int
    work_change: float | None
    mass_change: float | None
    first_steady_bucket: int | None
    criterion: str

    def to_dict(self) -> dict:
        return asdict(self)


def _window_change(x: np.ndarray, end: int, n: int) -> float:
    last, prev = x[end - n:end].mean(), x[end - 2 * n:end - n].mean()
    return abs(last - prev) / abs(last) if last != 0.0 else (0.0 if prev == 0.0 else math.inf)


def steady_state(work_j, carried_mass_kg, window: int = STEADY_WINDOW, rel_tol: float = STEADY_REL_TOL) -> SteadyState:
    """Is the run steady after the buckets given (in the order they passed the boot)? Steady when
    the mean of W_S over the last `window` buckets and the mean over the `window` before them differ
    by less than rel_tol of the last mean, and the same holds for m0. Needs 2 window buckets;
    first_steady_bucket is the first bucket count (index + 1) at which the test held."""
    if isinstance(window, bool) or not isinstance(window, (int, np.integer)) or window < 1:
        raise _range_error("window", window, "integer >= 1 (buckets)")
    tol = _finite("rel_tol", rel_tol, 0.0, strict=True)
    w, m = np.asarray(work_j, float).ravel(), np.asarray(carried_mass_kg, float).ravel()
    if w.shape != m.shape:
        raise _range_error("work_j / carried_mass_kg lengths", (len(w), len(m)), "equal")
    text = (f"steady when the mean of W_S and the mean of m0 over the last {window} buckets each differ "
            f"from the mean over the {window} buckets before by less than {tol:g} (relative to the last mean)")
    n = len(w)
    if n < 2 * window:
        return SteadyState(False, int(window), tol, n, None, None, None, text + f"; {n} < {2 * window} buckets")
    first = None
    for end in range(2 * window, n + 1):
        if _window_change(w, end, window) < tol and _window_change(m, end, window) < tol:
            first = end
            break
    dw, dm = _window_change(w, n, window), _window_change(m, n, window)
    return SteadyState(bool(dw < tol and dm < tol), int(window), tol, n, float(dw), float(dm), first, text)


# ------------------------------------------------------------------------------ result
@dataclass
class ScoopingResult:
    """Per-bucket measures, their means over the steady buckets and the steady-state verdict."""

    buckets: list[BucketMeasures]
    steady: SteadyState
    mean_over: str
    work_mean_j: float
    lifting_resistance_mean_n: float
    carried_mass_mean_kg: float
    fill_grade_mean: float
    wss_mean_of_means_j_per_kg: float
    wss_mean_of_ratios_j_per_kg: float
    bucket_volume_m3: float
    bulk_density_kg_per_m3: float
    s_range_m: tuple[float, float]
    lift_window_m: tuple[float, float]

    def to_dict(self, curves: bool = False) -> dict:
        return {"buckets": [b.to_dict(curves) for b in self.buckets], "steady_state": self.steady.to_dict(),
                "mean_over": self.mean_over, "work_mean_j": self.work_mean_j,
                "lifting_resistance_mean_n": self.lifting_resistance_mean_n,
                "carried_mass_mean_kg": self.carried_mass_mean_kg, "fill_grade_mean": self.fill_grade_mean,
                "wss_mean_of_means_j_per_kg": self.wss_mean_of_means_j_per_kg,
                "wss_mean_of_ratios_j_per_kg": self.wss_mean_of_ratios_j_per_kg,
                "bucket_volume_m3": self.bucket_volume_m3, "bucket_volume_dm3": self.bucket_volume_m3 * 1e3,
                "bulk_density_kg_per_m3": self.bulk_density_kg_per_m3,
                "s_range_m": list(self.s_range_m), "lift_window_m": list(self.lift_window_m),
                "definitions": {"F_S": "-F_B . v / |v| (Eq. 134)", "W_S": "trapezoid integral of F_S ds over s_range_m",
                                "F_H": "path-mean of F_S over lift_window_m", "m0": "counted at removal, else F_H / g",
                                "eta": "m0 / (bulk density * bucket volume)", "W_SS": "W_S / m0"}}


def scooping_result(measures: list[BucketMeasures], window: int = STEADY_WINDOW,
                    rel_tol: float = STEADY_REL_TOL) -> ScoopingResult:
    """Means over the buckets and the steady-state test; the means are over the last `window`
    buckets when the run is steady (or not yet: then the result says so), in passing order."""
    if not measures:
        raise _range_error("measures", "[]", "at least one bucket")
    st = steady_state([b.work_j for b in measures], [b.carried_mass_kg for b in measures], window, rel_tol)
    use = measures[-window:] if len(measures) >= window else measures
    mean_over = (f"last {len(use)} buckets" + ("" if st.steady else " (NOT steady)"))
    w = np.array([b.work_j for b in use])
    m = np.array([b.carried_mass_kg for b in use])
    first = measures[0]
    return ScoopingResult(buckets=list(measures), steady=st, mean_over=mean_over, work_mean_j=float(w.mean()),
                          lifting_resistance_mean_n=float(np.mean([b.lifting_resistance_n for b in use])),
                          carried_mass_mean_kg=float(m.mean()),
                          fill_grade_mean=float(np.mean([b.fill_grade for b in use])),
                          wss_mean_of_means_j_per_kg=float(w.mean() / m.mean()),
                          wss_mean_of_ratios_j_per_kg=float(np.mean(w / m)),
                          bucket_volume_m3=first.bucket_volume_m3,
                          bulk_density_kg_per_m3=first.bulk_density_kg_per_m3,
                          s_range_m=first.s_range_m, lift_window_m=first.lift_window_m)


# ------------------------------------------------------------------------------ balances and feed
def assign_to_buckets(grain_s, bucket_s, behind_m: float = 0.0478, ahead_m: float = 0.0522) -> np.ndarray:
    """Index of the bucket each removed grain belongs to, from path coordinates [m]: grain_s of the
    grains (projected on the belt line) and bucket_s of the joints. A bucket spans joint - behind_m
    ... joint + ahead_m (defaults: the parametric bucket's bottom 47.8 mm behind and rim 52.2 mm
    ahead of its joint); a grain outside every span goes to the nearest span."""
    g = np.asarray(grain_s, float).ravel()
    b = np.asarray(bucket_s, float).ravel()
    if len(b) == 0:
        raise _range_error("bucket_s", "[]", "at least one bucket")
    lo, hi = b - behind_m, b + ahead_m
    dist = np.maximum(lo[None, :] - g[:, None], 0.0) + np.maximum(g[:, None] - hi[None, :], 0.0)
    return np.argmin(dist, axis=1)


def mass_balance(fed_kg: float, resting_kg: float, carried_out_kg: float, removed_elsewhere_kg: float,
                 tol: float = MASS_BALANCE_TOL) -> dict:
    """fed = resting in the boot + carried out + removed elsewhere [kg]: the residual [kg], its
    relative error (residual / fed) and whether it is within tol (default 0.5 %)."""
    fed = _finite("fed_kg", fed_kg, 0.0)
    parts = {name: _finite(name, val, 0.0) for name, val in
             (("resting_kg", resting_kg), ("carried_out_kg", carried_out_kg),
              ("removed_elsewhere_kg", removed_elsewhere_kg))}
    residual = fed - sum(parts.values())
    rel = abs(residual) / fed if fed > 0.0 else (0.0 if residual == 0.0 else math.inf)
    return {"fed_kg": fed, **parts, "residual_kg": residual, "relative_error": rel, "tolerance": tol,
            "ok": bool(rel <= tol)}


def carried_rate_check(carried_mass_mean_kg: float, belt_speed_m_per_s: float, mass_flow_kg_per_s: float,
                       pitch_m: float = 0.138, tol: float = 0.05) -> dict:
    """At steady state the buckets carry out what is fed: m0,mean v / pitch [kg/s] against the feed,
    relative difference and whether within tol (default 5 %)."""
    v = _finite("belt_speed_m_per_s", belt_speed_m_per_s, 0.0, strict=True)
    m = _finite("mass_flow_kg_per_s", mass_flow_kg_per_s, 0.0, strict=True)
    rate = _finite("carried_mass_mean_kg", carried_mass_mean_kg, 0.0) * v / _finite("pitch_m", pitch_m, 0.0, strict=True)
    rel = abs(rate - m) / m
    return {"carried_rate_kg_per_s": rate, "feed_kg_per_s": m, "relative_difference": rel, "tolerance": tol,
            "ok": bool(rel <= tol)}


FILL_TREND_WINDOW_S = 1.0          # s: the held mass's trend over the last second of the run
BALANCE_SHARE = 0.05               # within this share of the feed the boot is in balance
CHOKED_SHARE = 0.9                 # a chute passing less than this share of the feed is choked
CHOKE_BIN_S = 0.1                  # s: bins of the fed mass for the time the chute choked


def _slope(t: np.ndarray, y: np.ndarray) -> float:
    return float(np.polyfit(t, y, 1)[0])


def boot_fill_trend(time_s, held_kg, feed_kg_per_s: float, fed_kg=None, window_s: float = FILL_TREND_WINDOW_S) -> dict:
    """Whether the boot floods, from the run's time series: the least-squares slopes [kg/s] over the
    last `window_s` [s] of the mass the boot holds and (with `fed_kg`, the fed mass so far) of the
    mass fed, against the feed asked. Verdicts: 'chute choked' when less than CHOKED_SHARE of the
    feed gets in (the boot is full up to the chute and the stream backs up: flooded), 'filling' /
    'emptying' when the held mass grows / falls by more than BALANCE_SHARE of the feed (a boot still
    filling at the end of a long run is flooding; early on it is the fill-up), 'in balance' within
    it; 'too short' when the run is shorter than the window.
    `choked_since_s`: the start of the first CHOKE_BIN_S bin after which every bin fed less than
    CHOKED_SHARE of the feed (None if the chute never choked)."""
    t = np.asarray(time_s, float)
    m = np.asarray(held_kg, float)
    if t.shape != m.shape or t.ndim != 1:
        raise _range_error("held_kg", m.shape, f"one value per time, shape {t.shape}")
    fed = None if fed_kg is None else np.asarray(fed_kg, float)
    if fed is not None and fed.shape != t.shape:
        raise _range_error("fed_kg", fed.shape, f"one value per time, shape {t.shape}")
    feed = _finite("feed_kg_per_s", feed_kg_per_s, 0.0)
    window = _finite("window_s", window_s, 0.0, strict=True)
    out = {"window_s": window, "feed_kg_per_s": feed, "held_kg_end": float(m[-1]) if len(m) else 0.0,
           "growth_kg_per_s": None, "share_of_feed": None, "fed_in_kg_per_s": None, "choked_since_s": None,
           "verdict": "too short",
           "criterion": f"slopes over the last {window:g} s against the feed: fed < {CHOKED_SHARE:g} chute choked, "
                        f"held within +-{BALANCE_SHARE:g} in balance, else filling / emptying"}
    if len(t) < 3 or t[-1] - t[0] < window:
        return out
    sel = t >= t[-1] - window
    slope = _slope(t[sel], m[sel])
    out["growth_kg_per_s"] = slope
    if feed <= 0.0:
        return out
    share = slope / feed
    out["share_of_feed"] = share
    choked = False
    if fed is not None:
        out["fed_in_kg_per_s"] = fed_in = _slope(t[sel], fed[sel])
        choked = fed_in < CHOKED_SHARE * feed
        edges = np.arange(t[0], t[-1] + 1e-12, CHOKE_BIN_S)
        if len(edges) > 2:
            rates = np.diff(np.interp(edges, t, fed)) / CHOKE_BIN_S
            low = rates < CHOKED_SHARE * feed
            if low[-1]:
                first = len(low) - int(np.argmin(low[::-1])) if not low.all() else 0
                out["choked_since_s"] = float(edges[first])
    out["verdict"] = ("chute choked" if choked else "in balance" if abs(share) <= BALANCE_SHARE
                      else "filling" if share > 0 else "emptying")
    return out


def bucket_capacity(belt_speed_m_per_s: float, pitch_m: float = 0.138, bucket_volume_m3: float = BUCKET_VOLUME_M3,
                    bulk_density_kg_per_m3: float = BULK_DENSITY_PVC) -> float:
    """Nominal mass flow the buckets can carry, v / pitch * V * rho_bulk [kg/s] (full buckets)."""
    v = _finite("belt_speed_m_per_s", belt_speed_m_per_s, 0.0, strict=True)
    return v / _finite("pitch_m", pitch_m, 0.0, strict=True) * _finite("bucket_volume_m3", bucket_volume_m3, 0.0, True) \
        * _finite("bulk_density_kg_per_m3", bulk_density_kg_per_m3, 0.0, True)


def check_feed(belt_speed_m_per_s: float, mass_flow_kg_per_s: float, feed_side: str = "return",
               pitch_m: float = 0.138, bucket_volume_m3: float | None = None,
               bulk_density_kg_per_m3: float = BULK_DENSITY_PVC) -> dict:
    """Check a case before it runs: the speed must be > 0, the feed side 'return' or 'loaded', the
    mass flow >= 0 (ValueError naming field, value, allowed range); a mass flow above the buckets'
    nominal capacity v / pitch * V * rho_bulk warns (RuntimeWarning) with both numbers. Returns the
    capacity [kg/s], the offered mass per bucket mass_flow * pitch / v [kg] and the ratio."""
    if not (isinstance(belt_speed_m_per_s, (int, float)) and not isinstance(belt_speed_m_per_s, bool)
            and math.isfinite(belt_speed_m_per_s) and belt_speed_m_per_s > 0.0):
        raise _range_error("belt_speed_m_per_s", belt_speed_m_per_s, "finite, > 0 m/s")
    if feed_side not in FEED_SIDES:
        raise _range_error("feed_side", feed_side, "'return' (the down-going strand) or 'loaded' (the up-going strand)")
    m = _finite("mass_flow_kg_per_s", mass_flow_kg_per_s, 0.0)
    vol = BUCKET_VOLUME_M3 if bucket_volume_m3 is None else bucket_volume_m3
    cap = bucket_capacity(belt_speed_m_per_s, pitch_m, vol, bulk_density_kg_per_m3)
    per_bucket = m * pitch_m / belt_speed_m_per_s
    if m > cap:
        warnings.warn(f"mass_flow_kg_per_s = {m:g} kg/s is above what the buckets can carry at "
                      f"{belt_speed_m_per_s:g} m/s: {cap:.4g} kg/s (v / pitch * V * rho_bulk = "
                      f"{belt_speed_m_per_s:g} / {pitch_m:g} * {vol * 1e3:.4g} dm^3 * {bulk_density_kg_per_m3:g}); "
                      f"{per_bucket:.4g} kg offered per bucket; the boot will flood", RuntimeWarning, stacklevel=2)
    return {"capacity_kg_per_s": cap, "offered_per_bucket_kg": per_bucket, "load_ratio": m / cap,
            "feed_side": feed_side}
