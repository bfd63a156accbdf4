"""Discharge at the head (issue 24): where the bulk goes as the buckets turn over the head drum.

The coupled bucket belt (`MachineBucketBelt`, all 89 buckets, the joint stiffness of the case) carries
buckets filled to a fill grade (grains packed in them on the loaded strand below the head, settling
while they rise) over the head drum into a parametric head housing (`HeadParams`, `Head`): a hood
over the drum, a discharge chute on the return side whose lip stands beside the return strand, the
two legs below. Every grain ends in exactly one destination:

- 'chute': it passes below the lip's height beyond the lip (into the chute);
- 'return strand' / 'loaded strand': it reaches the bottom of the legs outside any bucket, on the
  return (x > 0) or the loaded (x < 0) side: spilled back down the elevator;
- 'carried over': it reaches the bottom of the return leg inside a bucket (still in it after the head);
- 'in bucket' / 'in flight': where it is when the run ends (a run long enough has none in flight);
- 'escaped': it left the domain elsewhere.

Measures: the destination masses and fractions; per bucket the discharge start and end angle on
the drum (the joint's angle about the drum centre from the top, positive in the direction of travel,
when 5 % and 95 % of the bucket's grains have left it); the throw envelope (the band the released
grains fly through in the x-z plane); the pole height h_p = g / omega^2 with the class of Eq. 8-9.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from dembody.elevator.boot import BootParams, build_boot

GRAVITY = 9.81
DESTINATIONS = ("chute", "return strand", "loaded strand", "carried over", "in bucket", "in flight", "escaped")
RELEASE_SHARES = (0.05, 0.95)     # discharge start / end: these shares of a bucket's grains have left it


@dataclass(frozen=True)
class HeadParams:
    """Dimensions of the head housing, SI. The dissertation does not give the housing; each value
    is chosen from the drum and bucket sizes and common practice (docs/elevator_discharge.md):

    | field | default | why |
    | --- | --- | --- |
    | wall_clearance_m | 0.03 | bucket envelope to the loaded leg's wall and the lip: as in the boot |
    | lip_drop_m | 0.25 | the lip below the drum centre: a centrifugal throw crosses the return strand above it, and what the hood turns down falls beyond it |
    | chute_angle_deg | 45 | chute floor inclination below the horizontal (45-60 deg usual; PVC, 31 deg repose, slides) |
    | front_offset_m | 0.7 | the hood's front plate starts this far beyond the lip: a 4.2 m/s throw from the top of the drum reaches it about 0.1 m above the drum centre |
    | chute_depth_m | 0.3 | the chute floor and the front plate end this far below the lip (what passes the lip's height beyond it is counted in the chute) |
    | front_angle_deg | 60 | the front plate leans outwards at its foot, this steep to the horizontal: a horizontal throw meets it at 30 deg, rebounds mostly downwards, and falls into the chute, not back over the lip (a vertical front wall threw most of it back) |
    | hood_clearance_m | 0.10 | hood above the bucket envelope at the top (at least) |
    | leg_depth_m | 0.80 | the legs end this far below the drum centre: grains that get there fell back |
    | element_size_m | 0.05 | mesh edge length (the walls are flat or gently curved) |
    """

    wall_clearance_m: float = 0.03
    lip_drop_m: float = 0.25
    chute_angle_deg: float = 45.0
    front_offset_m: float = 0.7
    front_angle_deg: float = 60.0
    chute_depth_m: float = 0.3
    hood_clearance_m: float = 0.10
    leg_depth_m: float = 0.80
    element_size_m: float = 0.05

    def __post_init__(self) -> None:
        for name, lo, hi in (("wall_clearance_m", -1.0, 1.0), ("lip_drop_m", -0.5, 1.0), ("chute_angle_deg", 10.0, 80.0),
                             ("front_offset_m", 0.05, 5.0), ("front_angle_deg", 30.0, 90.0), ("chute_depth_m", 0.05, 3.0),
                             ("hood_clearance_m", 0.0, 2.0), ("leg_depth_m", 0.3, 5.0),
                             ("element_size_m", 1e-3, 1.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo < v <= hi):
                raise ValueError(f"head.{name} = {v!r} is not allowed (allowed: {lo:g} < value <= {hi:g})")


class Head:
    """The built head housing around the head drum of `trajectory` (circular, centre (0, H)):
    polylines (x, z) [m] `loaded_wall`, `hood`, `outer_wall`, `chute_floor`, `return_wall`; the lip
    (x_lip, z_lip); the bucket envelope radius about the drum centre; the legs' bottom height."""

    def __init__(self, params: HeadParams | None, machine) -> None:
        self.params = p = params if params is not None else HeadParams()
        bp = machine.params
        self.r_t = bp.pitch_radius_m
        self.centre = np.array([0.0, float(machine.trajectory.axis_distance)])
        boot = build_boot(BootParams(), machine.trajectory)
        self.envelope_radius_m = self.r_t + boot.envelope_offset_m
        self.inner_half_width_m = boot.inner_half_width_m
        self.boot = boot       # the circular boot's helpers: bucket outlines, path coordinate
        h = self.centre[1]
        r_e = self.envelope_radius_m
        self.x_loaded_wall = -(r_e + p.wall_clearance_m)
        self.x_lip = r_e + p.wall_clearance_m
        self.z_lip = h - p.lip_drop_m
        if not p.wall_clearance_m > 0.0:
            # checked here, not as a range, to say what it means: the buckets would hit the lip
            raise ValueError(f"head.wall_clearance_m = {p.wall_clearance_m:g} puts the chute lip at x = {self.x_lip:.4g} m "
                             f"inside the bucket path (the buckets' envelope reaches x = {r_e:.4g} m); allowed: > 0")
        a, f = math.radians(p.chute_angle_deg), math.radians(p.front_angle_deg)
        self.bottom_z = h - p.leg_depth_m
        # hood: a half circle from the loaded wall to the front plate's top, clear of the envelope
        x_front = self.x_lip + p.front_offset_m
        x_c = 0.5 * (self.x_loaded_wall + x_front)
        radius = 0.5 * (x_front - self.x_loaded_wall)
        lift = max(0.0, r_e + p.hood_clearance_m - math.sqrt(max(radius ** 2 - x_c ** 2, 0.0)))
        angles = np.linspace(math.pi, 0.0, 37)
        self.hood = np.c_[x_c + radius * np.cos(angles), h + lift + radius * np.sin(angles)]
        # front plate down and outwards at f, the chute floor from the lip down and outwards at a, to their meeting
        # (both end chute_depth_m below the lip: what passes the lip's height beyond it is in the chute)
        top = np.array([x_front, h + lift])
        z_end = self.z_lip - p.chute_depth_m
        front_end = top + (top[1] - z_end) * np.array([1.0 / math.tan(f), -1.0])
        lip = np.array([self.x_lip, self.z_lip])
        self.chute_end = lip + p.chute_depth_m * np.array([1.0 / math.tan(a), -1.0])
        self.x_outer = float(front_end[0])
        self.loaded_wall = np.array([[self.x_loaded_wall, self.bottom_z], [self.x_loaded_wall, h + lift]])
        self.outer_wall = np.array([top, front_end])
        self.chute_floor = np.array([lip, self.chute_end])
        self.return_wall = np.array([[self.x_lip, self.z_lip], [self.x_lip, self.bottom_z]])
        self.top_z = float(self.hood[:, 1].max())

    def polylines(self) -> dict[str, np.ndarray]:
        """The housing's lines (x, z) [m] by name."""
        return {"loaded_wall": self.loaded_wall, "hood": self.hood, "outer_wall": self.outer_wall,
                "chute_floor": self.chute_floor, "return_wall": self.return_wall}

    def bucket_outlines(self, machine, buckets) -> np.ndarray:
        """Outlines (x, z) [m] of the buckets `buckets` at their poses now: [k, p, 2]."""
        s_b = self.boot.boot_s(machine.belt_position())
        return np.array([self.boot.bucket_points(np.array(s_b[k]), deviation=float(machine.theta[k]))
                         for k in buckets]).reshape(len(buckets), -1, 2)

    def drum_angle(self, points_xz: np.ndarray) -> np.ndarray:
        """Angle [rad] of points about the drum centre from the top, positive towards the return
        side (the direction of travel over the head): -pi/2 entering the head arc, +pi/2 leaving."""
        d = np.asarray(points_xz, float) - self.centre
        return np.arctan2(d[..., 0], d[..., 1])

    def destination_of(self, points_xz: np.ndarray, in_bucket: np.ndarray, region: str) -> list[str]:
        """Destinations of grains removed at `region` ('chute' or 'legs') at points (x, z) [m], `in_bucket`
        [n] bool: inside a bucket's outline then."""
        if region == "chute":
            return ["chute"] * len(points_xz)
        out = []
        for (x, _z), inside in zip(np.asarray(points_xz, float), in_bucket):
            out.append("carried over" if inside else "return strand" if x > 0.0 else "loaded strand")
        return out

    def to_dict(self) -> dict:
        return {"params": asdict(self.params), "drum_centre_m": self.centre.tolist(),
                "envelope_radius_m": self.envelope_radius_m, "lip_m": [self.x_lip, self.z_lip],
                "chute_end_m": self.chute_end.tolist(), "legs_bottom_z_m": self.bottom_z, "hood_top_z_m": self.top_z,
                "inner_width_m": 2 * self.inner_half_width_m}


def pole_height_class(speed_m_per_s: float, r_t: float, r_i: float, r_a: float, g: float = GRAVITY) -> dict:
    """Pole height h_p = g / omega^2 with omega = v / r_T [rad/s] and the discharge class of Eq. 8-9:
    gravity (h_p > r_a), mixed (r_a >= h_p >= r_i), centrifugal (h_p < r_i); Fr^2 = v^2 / (g r_T)."""
    from dembody.elevator.equations import (
        discharge_from_pole_height,
        drum_angular_velocity,
        froude_squared,
        pole_height,
    )

    omega = drum_angular_velocity(speed_m_per_s, r_t)
    h_p = pole_height(omega, g)
    return {"omega_rad_per_s": omega, "pole_height_m": h_p, "froude_squared": froude_squared(speed_m_per_s, r_t, g),
            "r_i_m": r_i, "r_a_m": r_a, "class": discharge_from_pole_height(h_p, r_a, r_i)}


def free_flight(position, velocity, t, gravity=(0.0, -GRAVITY)) -> np.ndarray:
    """Free-flight parabola (x, z) [m] at times t [s] after leaving `position` [m] with `velocity`
    [m/s] (x, z): x0 + v0 t + g t^2 / 2."""
    t = np.asarray(t, float)[..., None]
    return np.asarray(position, float) + np.asarray(velocity, float) * t + 0.5 * np.asarray(gravity, float) * t * t


def release_angles(angles_rad, shares=RELEASE_SHARES) -> tuple[float | None, float | None]:
    """Discharge start and end angle [rad] of one bucket from the drum angles of its grains' releases
    (one per released grain, in any order): the angles by which `shares` of them had left; (None,
    None) without releases."""
    a = np.sort(np.asarray(angles_rad, float))
    if not len(a):
        return None, None
    return tuple(float(np.quantile(a, q)) for q in shares)


def count_destinations(destinations: list[str], masses) -> dict:
    """Mass [kg], count and mass fraction of each of DESTINATIONS; unknown names raise."""
    m = np.asarray(masses, float)
    total = float(m.sum())
    out = {}
    for d in DESTINATIONS:
        sel = np.array([x == d for x in destinations], bool)
        out[d] = {"mass_kg": float(m[sel].sum()) if len(m) else 0.0, "count": int(sel.sum()),
                  "fraction": float(m[sel].sum() / total) if total > 0 else 0.0}
    unknown = sorted(set(destinations) - set(DESTINATIONS))
    if unknown:
        raise ValueError(f"destinations {unknown} are not known; allowed: {', '.join(DESTINATIONS)}")
    return out


def _free_steps(track: np.ndarray, gravity, tolerance_m_per_s: float) -> np.ndarray:
    """Per sample step j (sample j -> j + 1) of a track [n, >= 5] (t, x, z, vx, vz): whether the
    velocity changed by g dt only (within the tolerance [m/s]), i.e. nothing but gravity acted."""
    tr = np.asarray(track, float)
    dv = np.diff(tr[:, 3:5], axis=0) - np.asarray(gravity, float) * np.diff(tr[:, 0])[:, None]
    return np.linalg.norm(dv, axis=1) <= tolerance_m_per_s


def flight_check(track: np.ndarray, start: int, path_m: float = 0.3, gravity=(0.0, -GRAVITY),
                 tolerance_m_per_s: float = 1e-6) -> dict:
    """A sampled track [n, 5] (t [s], x, z [m], vx, vz [m/s]) against the free-flight parabola from its
    sample `start` (the release): the largest distance [m] between the track and the parabola over
    the first `path_m` [m] of path (or the whole track if it is shorter: `path_m` in the result says
    how far it reached), and `pushed_steps`: the sample steps in it that changed the velocity by more
    than g dt (within `tolerance_m_per_s`: a contact)."""
    tr = np.asarray(track, float)[start:]
    if len(tr) < 2:
        return {"samples": len(tr), "path_m": 0.0, "max_deviation_m": None, "pushed_steps": 0}
    step = np.linalg.norm(np.diff(tr[:, 1:3], axis=0), axis=1)
    path = np.r_[0.0, np.cumsum(step)]
    n = int(np.searchsorted(path, path_m, side="right"))
    n = max(2, min(n + 1, len(tr)))
    seg = tr[:n]
    flight = free_flight(seg[0, 1:3], seg[0, 3:5], seg[:, 0] - seg[0, 0], gravity)
    return {"samples": n, "path_m": float(path[n - 1]),
            "max_deviation_m": float(np.linalg.norm(seg[:, 1:3] - flight, axis=1).max()),
            "pushed_steps": int((~_free_steps(seg, gravity, tolerance_m_per_s)).sum())}


def last_contact(track: np.ndarray, release: int, gravity=(0.0, -GRAVITY), tolerance_m_per_s: float = 1e-6) -> int:
    """The first sample of the contact-free stretch of a sampled track [n, 5] (t, x, z, vx, vz) that
    holds sample `release`: going back from it while each step changed the velocity by g dt only
    (within `tolerance_m_per_s`); the last contact lies in the step before the returned sample."""
    free = _free_steps(track, gravity, tolerance_m_per_s)
    i = release
    while i > 0 and free[i - 1]:
        i -= 1
    return i


def bead_on_turning_wall(s0: float, v0: float, offset: float, omega: float, psi0: float, wall_angle: float,
                         t, g: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """Closed form of a frictionless bead on a straight wall fixed to a bucket that turns with the
    head drum at omega [rad/s] (clockwise in x-z, the joint's angle from the top psi = psi0 + omega t
    [rad]): s'' = omega^2 (offset + s) + g sin(psi - wall_angle), the centrifugal and gravity loads
    along the wall (the Coriolis load is normal to it). s [m] along the wall's direction u =
    cos(wall_angle) e_t + sin(wall_angle) e_r (e_t the direction of travel, e_r outwards from the drum
    centre at the joint), offset [m] = (a point of the line) . u; s0 [m], v0 [m/s] at t = 0.
    Returns (s, ds/dt) at the times t [s]:
    s = -offset + A cosh(omega t) + B sinh(omega t) - g / (2 omega^2) sin(omega t + delta),
    delta = psi0 - wall_angle, A and B from s0, v0. Valid while the wall presses on the bead."""
    t = np.asarray(t, float)
    delta = psi0 - wall_angle
    c = g / (2.0 * omega ** 2)
    a = s0 + offset + c * math.sin(delta)
    b = (v0 + c * omega * math.cos(delta)) / omega
    wt = omega * t
    s = -offset + a * np.cosh(wt) + b * np.sinh(wt) - c * np.sin(wt + delta)
    v = omega * (a * np.sinh(wt) + b * np.cosh(wt)) - c * omega * np.cos(wt + delta)
    return s, v


def turning_frame(track: np.ndarray, centre, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """A single sphere's samples [n, >= 6] (t, x, z, vx, vz, the joint's drum angle psi [rad]) in the
    frame of its bucket turning with the head drum at omega [rad/s]: positions (rho_t, rho_r) [m] from
    the drum centre along e_t (travel) and e_r (outwards) at the joint, and the velocity relative to
    the bucket [m/s] in the same basis (the world velocity less omega x rho)."""
    tr = np.asarray(track, float)
    psi = tr[:, 5]
    e_t = np.c_[np.cos(psi), -np.sin(psi)]
    e_r = np.c_[np.sin(psi), np.cos(psi)]
    d = tr[:, 1:3] - np.asarray(centre, float)
    rho = np.c_[np.sum(d * e_t, axis=1), np.sum(d * e_r, axis=1)]
    v = tr[:, 3:5]
    rel = np.c_[np.sum(v * e_t, axis=1) - omega * rho[:, 1], np.sum(v * e_r, axis=1) + omega * rho[:, 0]]
    return rho, rel
