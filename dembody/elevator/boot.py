"""Parametric boot housing around the tail drum that follows the belt line (issue 18, foundation).

Frame and belt line: `dembody.elevator.trajectory` (x horizontal, z up, y along the drum axis; the
tail drum centre at (0, 0); the belt runs down the return strand at x = +r_T, round the tail drum and
up the loaded strand at x = -r_T). The boot path coordinate s_boot [m] is the belt's arc length
measured from the lowest point of the belt line (s0 = (0, -r_T) for the circular boot, Fig. 5-24),
negative on the return (down-going) side, positive on the loaded (up-going) side.

What is built (all from the belt path, never from a circle, so a clothoid boot reuses it):
- the bucket's swept envelope: the convex outline of the bucket mesh in the x-z plane (the bucket is
  a prism along y) carried along the belt line with a pitching allowance of +-`deviation_allowance_deg`;
  its largest distance from the belt line is the envelope offset E [m];
- the housing wall: the outward offset of the belt line by E + clearance, continuous from the top
  of the return strand down round the drum (there it is the floor below the bucket path) and up
  the loaded strand; the clearance blends from `wall_clearance_m` on the strands to
  `floor_clearance_m` where the wall faces down (c = c_wall + (c_floor - c_wall) max(0, -n_z));
- side walls at y = +-(b / 2 + `side_clearance_m`): analytic planes (`side_walls`) and, for
  rendering or a mesh-only run, planar meshes;
- the feed chute on the return or the loaded strand: an inclined floor from the outlet C on the
  housing wall (at `chute_outlet_height_m` above the drum centre) outward and upward at
  `chute_angle_deg`, an opening of `chute_opening_m` above C in the wall, optionally a lip reaching
  `chute_lip_protrusion_m` into the housing;
- the belt's outer face over the boot (`belt_band`), so grains between buckets meet the belt; it moves
  at the belt speed along the tangent (`belt_surface_velocity`), which the coupled run must give it.

Default dimensions (`BootParams`): see the table in its docstring and docs/elevator_boot.md.
Everything is validated before any simulation: non-positive clearances, an unknown feed side, a
chute that comes closer to the bucket path than `min_chute_gap_m`, a chute out of the housing's
height; errors name the field, the value and the allowed range.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from dembody.elevator.trajectory import Trajectory, elevator_trajectory, lowest_point_s
from dembody.geometry.bucket import BucketGeometry
from dembody.geometry.mesh import TriangleMesh, merge, polygon_centroid

FEED_SIDES = ("return", "loaded")
GRAVITY = 9.81                      # m/s^2
MEASURE_START_M = -0.5              # s range of the scooping measures (Fig. 5-24) [m]
MEASURE_END_M = 1.5


def _range_error(name: str, value, allowed: str) -> ValueError:
    return ValueError(f"boot: {name} = {value!r} is not allowed (allowed: {allowed})")


def check_feed_side(feed_side) -> str:
    """The feed side ('return' or 'loaded'); anything else raises ValueError naming the field."""
    if feed_side not in FEED_SIDES:
        raise _range_error("feed_side", feed_side, "'return' (the down-going strand) or 'loaded' "
                           "(the up-going strand)")
    return feed_side


@dataclass(frozen=True)
class BootParams:
    """Dimensions of the boot housing, SI. The dissertation does not give the housing; each value
    is chosen from the bucket and drum sizes and common practice:

    | field | default | why |
    | --- | --- | --- |
    | drum_diameter_m | 0.400 | tail drum D = 400 mm (docs/reference_dissertation.md section 7) |
    | pitch_radius_m | 0.205 | r_T = drum radius + belt thickness (5 mm belt) |
    | axis_distance_m | 5.5 | head-tail distance; only for the default belt line |
    | bucket | 125 x 106 - C | the parametric bucket (docs/bucket.md) |
    | belt_width_m | 0.150 | bucket width + 25 mm: belts are usually 20-30 mm wider than the buckets |
    | side_clearance_m | 0.025 | per side between bucket and side wall: inner width 0.175 m = b + 50 mm, the usual casing allowance, > 4 grain diameters (6 mm) so no grain jams between bucket and wall |
    | wall_clearance_m | 0.030 | bucket envelope to the strand walls: 5 largest grains (6 mm); casings leave 25-50 mm at the bucket lips |
    | floor_clearance_m | 0.030 | bucket envelope to the floor below the drum: the same 5 grains; a deeper floor only adds a dead bed |
    | deviation_allowance_deg | 1.0 | pitching allowance of the envelope: 100 x the model's +-0.01 deg (k = 4e5 N m/rad), room for bulk loads |
    | feed_side | 'return' | the dissertation's reference case (Table 5-3, Fig. 5-27) |
    | chute_outlet_height_m | 0.25 | outlet C above the drum centre: one bucket height (0.1 m) plus 0.15 m above the tangent points, so the stream meets the strand, not the drum; on the loaded side s = 0.57 m, inside the measured range |
    | chute_angle_deg | 55 | floor inclination: common chutes 45-60 deg; 24 deg above the PVC angle of repose (31 deg) and 34 deg above the wall friction angle atan 0.377 = 20.7 deg, so cohesive PVC slides too |
    | chute_length_m | 0.30 | along the floor: room for the feed box and a run-in that gives the stream its speed |
    | chute_opening_m | 0.10 | wall opening above C: 2 x the stream depth at 9.15 kg/s (0.046 m at the bulk density, 1.7 m/s, 0.175 m wide; a dilated stream is deeper) |
    | chute_lip_protrusion_m | 0.0 | lip reaching into the housing along the floor; 0 = flush with the wall |
    | chute_wall_friction | 0.377 | PVC on steel (docs/reference_dissertation.md section 5), for the feed speed |
    | min_chute_gap_m | 0.012 | smallest allowed chute-to-bucket-path distance: 2 largest grains |
    | feed_box_gap_m | 0.006 | feed box to the wall line and above the chute floor: one largest grain |
    | feed_box_length_m | 0.06 | horizontal length of the feed box |
    | feed_box_height_m | 0.06 | height of the feed box |
    | feed_speed_m_per_s | None | None: the speed of a grain sliding from the chute inlet to the box, sqrt(2 g l (sin a - mu cos a)) |
    | measure_end_m | 1.5 | end of the measured s range (Fig. 5-24) |
    | removal_margin_m | 0.05 | removal height above the top of a bucket whose joint is at measure_end_m |
    | wall_top_margin_m | 0.10 | housing walls end this far above the removal height |
    | element_size_m | 0.05 | mesh edge length along the walls and the width (coarse: walls are flat) |
    | max_turn_deg | 3.0 | turning per mesh edge on curved walls (chord sag 0.12 mm at 0.35 m) |
    """

    drum_diameter_m: float = 0.400
    pitch_radius_m: float = 0.205
    axis_distance_m: float = 5.5
    bucket: BucketGeometry = field(default_factory=BucketGeometry)
    belt_width_m: float = 0.150
    side_clearance_m: float = 0.025
    wall_clearance_m: float = 0.030
    floor_clearance_m: float = 0.030
    deviation_allowance_deg: float = 1.0
    feed_side: str = "return"
    chute_outlet_height_m: float = 0.25
    chute_angle_deg: float = 55.0
    chute_length_m: float = 0.30
    chute_opening_m: float = 0.10
    chute_lip_protrusion_m: float = 0.0
    chute_wall_friction: float = 0.377
    min_chute_gap_m: float = 0.012
    feed_box_gap_m: float = 0.006
    feed_box_length_m: float = 0.06
    feed_box_height_m: float = 0.06
    feed_speed_m_per_s: float | None = None
    measure_end_m: float = MEASURE_END_M
    removal_margin_m: float = 0.05
    wall_top_margin_m: float = 0.10
    element_size_m: float = 0.05
    max_turn_deg: float = 3.0

    def __post_init__(self) -> None:
        def number(name, lo, hi, lo_open=True, hi_open=False):
            v = getattr(self, name)
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) \
                and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
            if not ok:
                lo_s = f"> {lo:g}" if lo_open else f">= {lo:g}"
                hi_s = f"< {hi:g}" if hi_open else f"<= {hi:g}"
                raise _range_error(name, v, f"finite, {lo_s} and {hi_s}")
        check_feed_side(self.feed_side)
        if not isinstance(self.bucket, BucketGeometry):
            raise _range_error("bucket", self.bucket, "a BucketGeometry")
        number("drum_diameter_m", 0.0, 10.0)
        number("pitch_radius_m", 0.5 * self.drum_diameter_m, 10.0, lo_open=False)
        number("axis_distance_m", 2.0 * self.pitch_radius_m, 1000.0)
        for name in ("side_clearance_m", "wall_clearance_m", "floor_clearance_m", "min_chute_gap_m",
                     "feed_box_gap_m", "feed_box_length_m", "feed_box_height_m", "removal_margin_m",
                     "wall_top_margin_m", "element_size_m", "chute_length_m", "chute_opening_m"):
            number(name, 0.0, 10.0)
        number("belt_width_m", 0.0, self.bucket.width_m + 2.0 * self.side_clearance_m)
        number("deviation_allowance_deg", 0.0, 30.0, lo_open=False)
        number("chute_lip_protrusion_m", 0.0, self.chute_length_m, lo_open=False, hi_open=True)
        number("chute_wall_friction", 0.0, 5.0, lo_open=False)
        friction_angle = math.degrees(math.atan(self.chute_wall_friction))
        number("chute_angle_deg", friction_angle, 90.0, hi_open=True)
        number("chute_outlet_height_m", 0.0, 100.0, lo_open=False)
        number("measure_end_m", 0.0, 100.0)
        number("max_turn_deg", 0.0, 30.0)
        if self.feed_speed_m_per_s is not None:
            number("feed_speed_m_per_s", 0.0, 100.0, lo_open=False)

    @property
    def inner_half_width_m(self) -> float:
        """Half the housing's inner width, b / 2 + side clearance [m]."""
        return 0.5 * self.bucket.width_m + self.side_clearance_m

    def to_dict(self) -> dict:
        """Fields (SI), the bucket as its own dict."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "bucket"}
        out["bucket"] = self.bucket.to_dict()
        return out


@dataclass(frozen=True)
class FeedRegion:
    """Where grains enter: an axis-aligned box [m] above the chute floor near its outlet (outside
    the housing wall, the grains slide under the wall's opening into the boot), the velocity [m/s]
    they are inserted with (down the chute) and the mass flow [kg/s]."""

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]
    velocity: tuple[float, float, float]
    mass_flow_kg_per_s: float
    feed_side: str

    @property
    def speed_m_per_s(self) -> float:
        """|velocity| [m/s]."""
        return float(np.linalg.norm(self.velocity))

    @property
    def volume_m3(self) -> float:
        """Box volume [m^3]."""
        return float(np.prod(np.subtract(self.upper, self.lower)))

    def to_dict(self) -> dict:
        return {"lower_m": list(self.lower), "upper_m": list(self.upper), "velocity_m_per_s": list(self.velocity),
                "speed_m_per_s": self.speed_m_per_s, "mass_flow_kg_per_s": self.mass_flow_kg_per_s,
                "feed_side": self.feed_side}


# ------------------------------------------------------------------------------ helpers
def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2D points, counter-clockwise, no repeated first point (monotone chain)."""
    p = np.unique(np.asarray(points, float).reshape(-1, 2), axis=0)
    if len(p) < 3:
        return p

    def half(pts):
        out: list = []
        for q in pts:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (q[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (q[0] - out[-2][0])) <= 0.0:
                out.pop()
            out.append(q)
        return out
    lower, upper = half(p), half(p[::-1])
    return np.array(lower[:-1] + upper[:-1])


def bucket_outline_body(geometry: BucketGeometry | None = None, mesh: TriangleMesh | None = None) -> np.ndarray:
    """The bucket's outline in the belt model's body plane, (x_body along the travel, z_body along the
    belt normal) [m], counter-clockwise: the convex hull of the body mesh projected on x-z (exact for
    the parametric bucket, a prism with a convex outer section; conservative for any other mesh)."""
    if mesh is None:
        from dembody.elevator.bucket_belt import bucket_body_mesh
        mesh = bucket_body_mesh(geometry or BucketGeometry())
    return convex_hull_2d(mesh.vertices[:, [0, 2]])


def points_to_polyline_distance(points: np.ndarray, polyline: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """Distance [m] of each 2D point [n, 2] to an open polyline [m, 2] (point-to-segment, exact)."""
    pts = np.asarray(points, float).reshape(-1, 2)
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    ab2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    out = np.empty(len(pts))
    for i in range(0, len(pts), chunk):
        p = pts[i:i + chunk, None, :]
        t = np.clip(np.einsum("nmj,mj->nm", p - a[None], ab) / ab2[None], 0.0, 1.0)
        q = a[None] + t[..., None] * ab[None]
        out[i:i + chunk] = np.sqrt(np.min(np.sum((p - q) ** 2, axis=-1), axis=1))
    return out


def outside_convex(points: np.ndarray, polygon: np.ndarray, margin: np.ndarray) -> np.ndarray:
    """Mask of points (x, z) farther than `margin` [m] (per point) outside the convex polygon [k, 2]."""
    poly = np.asarray(polygon, float)
    centre = poly.mean(axis=0)
    edge = np.roll(poly, -1, axis=0) - poly
    normal = np.c_[edge[:, 1], -edge[:, 0]]
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    normal *= np.sign(np.sum(normal * (poly - centre), axis=1))[:, None]    # outwards
    dist = (points[:, None, :] - poly[None, :, :]) @ np.eye(2)
    signed = np.max(np.sum(dist * normal[None], axis=2), axis=1)
    return signed > margin


def extrude_polyline(polyline: np.ndarray, y0: float, y1: float, element: float, name: str,
                     flip: bool) -> TriangleMesh:
    """Strip mesh: a polyline (x, z) [m] swept over y0 ... y1. Not flipped, triangle normals are
    t x y (t the polyline direction): the belt line's outward normal for a belt-direction polyline."""
    n_y = max(1, math.ceil((y1 - y0) / element - 1e-9))
    ys = np.linspace(y0, y1, n_y + 1)
    m = len(polyline)
    v = np.empty((m, n_y + 1, 3))
    v[:, :, 0], v[:, :, 1], v[:, :, 2] = polyline[:, None, 0], ys[None, :], polyline[:, None, 1]
    idx = np.arange(m * (n_y + 1)).reshape(m, n_y + 1)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    tri = np.r_[np.c_[a, b, c], np.c_[a, c, d]]
    if flip:
        tri = tri[:, [0, 2, 1]]
    return TriangleMesh(v.reshape(-1, 3), tri, name)


def _bisect_crossing(height_at, z: float, hi: float) -> float:
    """s between 0 and `hi` where `height_at(s)` [m] (below z at 0, at least z at hi) reaches z [m];
    64 bisection steps, i.e. to the resolution of the float."""
    lo = 0.0
    for _ in range(64):
        mid = 0.5 * (lo + hi)
        if height_at(mid) < z:
            lo = mid
        else:
            hi = mid
    return float(0.5 * (lo + hi))


def _fan(polygon: np.ndarray, y: float, normal_y: float, name: str) -> TriangleMesh:
    """Planar mesh of a star-shaped polygon (x, z) at height y, fan from its area centroid, all
    normals along sign(normal_y) * y. Refuses a polygon that is not star-shaped from the centroid."""
    area, centre = polygon_centroid(polygon)
    n = len(polygon)
    k = np.arange(n)
    nodes = np.r_[polygon, centre[None]]
    tri = np.c_[np.full(n, n), k, (k + 1) % n]
    e1, e2 = nodes[tri[:, 1]] - nodes[tri[:, 0]], nodes[tri[:, 2]] - nodes[tri[:, 1]]
    cross = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    keep = np.abs(cross) > 1e-14
    if np.any(cross[keep] * np.sign(area) <= 0.0):
        raise ValueError(f"boot: side wall {name!r} is not star-shaped from its centroid; the housing "
                         f"outline cannot be fanned (check the chute and clearances)")
    tri = tri[keep]
    # (x, z) sits in 3D as (x, y, z): a counter-clockwise polygon in (x, z) has normals along -y
    if (area > 0.0) == (normal_y > 0.0):
        tri = tri[:, [0, 2, 1]]
    v = np.c_[nodes[:, 0], np.full(len(nodes), y), nodes[:, 1]]
    return TriangleMesh(v, tri, name)


# ------------------------------------------------------------------------------ the boot
class Boot:
    """The built boot: envelope, housing walls, chute, meshes, feed region, removal height.

    Build with `build_boot(params, trajectory)`. Attributes (SI): params, trajectory, s0 (belt arc
    length of the lowest point), envelope_offset_m (E), inner_half_width_m, wall_top_m,
    removal_height_m, s_top (return, loaded: s_boot where the wall reaches the top), chute points
    outlet / lip / inlet (x, z), polylines lower_wall / upper_wall / chute_floor / belt_line (x, z).
    """

    def __init__(self, params: BootParams | None = None, trajectory: Trajectory | None = None):
        self.params = p = params if params is not None else BootParams()
        self.trajectory = tr = trajectory if trajectory is not None else elevator_trajectory(
            p.pitch_radius_m, p.axis_distance_m)
        self.s0 = lowest_point_s(tr)
        self.inner_half_width_m = p.inner_half_width_m
        self.outline_body = bucket_outline_body(p.bucket)
        self._allow = math.radians(p.deviation_allowance_deg)
        # removal height: top of a bucket whose joint is at measure_end_m, plus the margin
        top = self.bucket_points(np.array([p.measure_end_m]), deviation=0.0)[..., 1].max()
        self.removal_height_m = float(top + p.removal_margin_m)
        self.wall_top_m = self.removal_height_m + p.wall_top_margin_m
        # envelope offset E: the largest distance from the belt line of any swept bucket point
        s_lo = self._belt_crossing(self.wall_top_m, -1) - 0.2
        s_hi = self._belt_crossing(self.wall_top_m, +1) + 0.2
        s_env = self._samples(s_lo, s_hi, 0.004, 1.0)
        swept = self.bucket_points(s_env)                           # [poses, 3, k, 2]
        self.swept_points = swept.reshape(-1, 2)
        self.envelope_offset_m = self._envelope_offset(s_env, swept)
        self.s_top = (self._wall_crossing(self.wall_top_m, -1), self._wall_crossing(self.wall_top_m, +1))
        self._build_chute_and_walls()
        self._validate()

    # ------------------------------------------------------------------ path
    def belt_s(self, s_boot) -> np.ndarray:
        """Belt arc length [m] of boot path coordinates s_boot [m]."""
        return self.trajectory.wrap(self.s0 + np.asarray(s_boot, float))

    def boot_s(self, s_belt) -> np.ndarray:
        """Boot path coordinate [m] in [-L/2, L/2) of belt arc lengths [m] (0 at the lowest point)."""
        half = 0.5 * self.trajectory.length
        return np.mod(np.asarray(s_belt, float) - self.s0 + half, self.trajectory.length) - half

    def belt_point(self, s_boot) -> np.ndarray:
        """Belt line point (x, z) [m] at s_boot."""
        return self.trajectory.point(self.belt_s(s_boot))

    def _clearance(self, s_boot) -> np.ndarray:
        nz = self.trajectory.normal(self.belt_s(s_boot))[..., 1]
        p = self.params
        return p.wall_clearance_m + (p.floor_clearance_m - p.wall_clearance_m) * np.maximum(0.0, -nz)

    def wall_offset(self, s_boot) -> np.ndarray:
        """Distance [m] from the belt line to the housing wall along the outward normal at s_boot:
        E + clearance."""
        return self.envelope_offset_m + self._clearance(np.asarray(s_boot, float))

    def wall_point(self, s_boot) -> np.ndarray:
        """Housing wall point (x, z) [m] opposite s_boot: belt point + (E + clearance) n."""
        s = np.asarray(s_boot, float)
        n = self.trajectory.normal(self.belt_s(s))
        return self.belt_point(s) + self.wall_offset(s)[..., None] * n

    def _envelope_offset(self, s_env: np.ndarray, swept: np.ndarray, reach: float = 0.12,
                         spacing: float = 0.002) -> float:
        """max over poses of the distance of the pose's swept points to the belt line, searched over
        belt points within +-reach [m] of the pose at `spacing` [m] (a point at 0.11 m from a drum of
        0.145 ... 0.205 m radius has its nearest belt point within 0.04 m; the discrete search
        overestimates the distance by < spacing^2 / (8 E) = 5e-6 m)."""
        offsets = np.arange(-reach, reach + 0.5 * spacing, spacing)
        best = 0.0
        for i in range(0, len(s_env), 64):
            s_blk = s_env[i:i + 64]
            line = self.belt_point(s_blk[:, None] + offsets[None, :])          # [b, m, 2]
            pts = swept[i:i + 64].reshape(len(s_blk), -1, 2)                    # [b, p, 2]
            d2 = np.sum((pts[:, :, None, :] - line[:, None, :, :]) ** 2, axis=-1)
            best = max(best, float(np.sqrt(np.min(d2, axis=2).max())))
        return best

    def _belt_crossing(self, z: float, side: int) -> float:
        """s_boot on one side (-1 return, +1 loaded) where the belt line first reaches height z [m]."""
        hi = side * 0.5 * self.trajectory.length * 0.999
        if self.belt_point(hi)[1] < z:
            raise _range_error("height", z, f"above the belt line on the {'return' if side < 0 else 'loaded'} side")
        return _bisect_crossing(lambda s: self.belt_point(s)[1], z, hi)

    def _wall_crossing(self, z: float, side: int) -> float:
        """s_boot on one side (-1 return, +1 loaded) where the wall first reaches height z [m]."""
        hi = side * 0.5 * self.trajectory.length * 0.999
        if self.wall_point(hi)[1] < z:
            raise _range_error("height", z, f"below the top of the belt line on the "
                               f"{'return' if side < 0 else 'loaded'} side")
        if self.wall_point(0.0)[1] >= z:
            return 0.0
        return _bisect_crossing(lambda s: self.wall_point(s)[1], z, hi)

    def _samples(self, s_lo: float, s_hi: float, max_len: float, max_turn_deg: float) -> np.ndarray:
        """s_boot samples from s_lo to s_hi (increasing), tangent points included, edges at most
        max_len [m] long and turning at most max_turn_deg."""
        tr = self.trajectory
        marks = [s_lo, s_hi]
        for start in tr.starts[:-1]:
            for k in (-1, 0, 1):
                sb = float(self.boot_s(start)) + k * tr.length
                if s_lo < sb < s_hi:
                    marks.append(sb)
        marks = np.unique(marks)
        out = [np.array([s_lo])]
        turn = math.radians(max_turn_deg)
        for a, b in itertools.pairwise(marks):
            probe = np.linspace(a, b, 9)[1:-1] if b - a > 0 else np.array([a])
            kmax = float(np.max(np.abs(tr.curvature(self.belt_s(probe))))) if len(probe) else 0.0
            n = max(1, math.ceil(max((b - a) / max_len, (b - a) * kmax / turn) - 1e-9))
            out.append(np.linspace(a, b, n + 1)[1:])
        return np.concatenate(out)

    def bucket_points(self, s_boot, deviation: float | None = None) -> np.ndarray:
        """Outline points (x, z) [m] of buckets whose joints are at s_boot, shape s.shape + (3, k, 2)
        with deviations (-a, 0, +a) (a = the pitching allowance), or s.shape + (k, 2) for one
        `deviation` [rad]."""
        s = np.asarray(s_boot, float)
        sb = self.belt_s(s)
        pt, phi = self.trajectory.point(sb), self.trajectory.angle(sb)
        devs = np.array([-self._allow, 0.0, self._allow]) if deviation is None else np.array([deviation])
        beta = phi[..., None] + devs                                   # s.shape + (d,)
        xb, zb = self.outline_body[:, 0], self.outline_body[:, 1]
        cb, sbeta = np.cos(beta)[..., None], np.sin(beta)[..., None]
        x = pt[..., 0, None, None] + cb * xb + sbeta * zb
        z = pt[..., 1, None, None] - sbeta * xb + cb * zb
        out = np.stack([x, z], axis=-1)
        return out if deviation is None else out[..., 0, :, :]

    # ------------------------------------------------------------------ housing
    def _build_chute_and_walls(self) -> None:
        p = self.params
        side = -1 if p.feed_side == "return" else +1
        self.feed_sign = side
        s_c = self._wall_crossing(p.chute_outlet_height_m, side)
        s_q = self._wall_crossing(p.chute_outlet_height_m + p.chute_opening_m, side)
        self.s_chute = (s_c, s_q)
        outlet = self.wall_point(s_c)
        n_h = 1.0 if self.trajectory.normal(self.belt_s(s_c))[0] >= 0.0 else -1.0
        self.chute_outward_sign = n_h
        a = math.radians(p.chute_angle_deg)
        u = np.array([n_h * math.cos(a), math.sin(a)])               # outward and up along the floor
        self.chute_direction = u
        self.chute_outlet = outlet
        self.chute_lip = outlet - p.chute_lip_protrusion_m * u
        self.chute_inlet = outlet + p.chute_length_m * u
        e, turn = p.element_size_m, p.max_turn_deg
        n_floor = max(1, math.ceil(p.chute_length_m / e - 1e-9))
        floor = [self.chute_lip] if p.chute_lip_protrusion_m > 0.0 else []
        floor += list(outlet + np.linspace(0.0, p.chute_length_m, n_floor + 1)[:, None] * u)
        self.chute_floor = np.array(floor)
        s_ret, s_load = self.s_top
        if side < 0:        # feed on the return strand: opening between s_q (above) and s_c
            self.lower_wall = self.wall_point(self._samples(s_c, s_load, e, turn))
            self.upper_wall = self.wall_point(self._samples(s_ret, s_q, e, turn))
        else:
            self.lower_wall = self.wall_point(self._samples(s_ret, s_c, e, turn))
            self.upper_wall = self.wall_point(self._samples(s_q, s_load, e, turn))
        self.belt_line = self.belt_point(self._samples(s_ret, s_load, e, turn))

    def _validate(self) -> None:
        p = self.params
        if p.chute_outlet_height_m + p.chute_opening_m > self.wall_top_m - p.element_size_m:
            raise _range_error("chute_outlet_height_m", p.chute_outlet_height_m,
                               f"0 (the drum centre) ... {self.wall_top_m - p.element_size_m - p.chute_opening_m:.4g} m "
                               f"(the opening of {p.chute_opening_m:g} m must end below the wall top "
                               f"{self.wall_top_m:.4g} m less one element)")
        gap = float(points_to_polyline_distance(self.swept_points, self.chute_floor).min())
        self.chute_gap_m = gap
        if gap < p.min_chute_gap_m:
            if p.chute_lip_protrusion_m > 0.0:
                raise _range_error("chute_lip_protrusion_m", p.chute_lip_protrusion_m,
                                   f"0 ... {self._max_protrusion():.4g} m, so that the chute stays at least "
                                   f"min_chute_gap_m = {p.min_chute_gap_m:g} m from the bucket path; this chute "
                                   f"comes within {gap:.4g} m of it")
            raise _range_error("chute_outlet_height_m", p.chute_outlet_height_m,
                               f"a height where the chute stays at least min_chute_gap_m = "
                               f"{p.min_chute_gap_m:g} m from the bucket path; this chute comes within "
                               f"{gap:.4g} m of it")
        box = self.feed_box()
        if box[1][2] > self.wall_top_m:
            raise _range_error("feed_box_height_m", p.feed_box_height_m,
                               f"a feed box ending below the wall top {self.wall_top_m:.4g} m")
        reach = p.feed_box_gap_m + p.feed_box_length_m
        if reach > p.chute_length_m * math.cos(math.radians(p.chute_angle_deg)):
            raise _range_error("feed_box_length_m", p.feed_box_length_m,
                               f"<= {p.chute_length_m * math.cos(math.radians(p.chute_angle_deg)) - p.feed_box_gap_m:.4g} m "
                               f"(the box must lie over the chute floor)")
        if p.feed_box_gap_m >= p.side_clearance_m + 0.5 * p.bucket.width_m:
            raise _range_error("feed_box_gap_m", p.feed_box_gap_m, "< the inner half width")

    def _max_protrusion(self) -> float:
        """Largest lip protrusion [m] along the chute floor that keeps min_chute_gap_m (bisection)."""
        lo, hi = 0.0, self.params.chute_length_m
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            lip = np.array([self.chute_outlet - mid * self.chute_direction, self.chute_outlet])
            if points_to_polyline_distance(self.swept_points, lip).min() >= self.params.min_chute_gap_m:
                lo = mid
            else:
                hi = mid
        return lo

    def side_outline(self) -> np.ndarray:
        """Closed outline (x, z) [m] of the housing's side walls without the chute: the walls in
        belt direction with the opening C -> Q0 drawn straight, the top line closes it."""
        if self.feed_sign < 0:
            pts = np.r_[self.upper_wall, self.lower_wall]
        else:
            pts = np.r_[self.lower_wall, self.upper_wall]
        return pts

    def chute_side_outline(self) -> np.ndarray:
        """Closed outline (x, z) [m] of the chute's side walls: outlet, inlet, up to the feed box
        top or the opening height above the inlet, back over the wall line."""
        c, p1 = self.chute_outlet, self.chute_inlet
        top = max(p1[1] + self.params.chute_opening_m, self.feed_box()[1][2])
        return np.array([c, p1, [p1[0], top], [c[0], top]])

    def meshes(self, include_belt: bool = True, include_side_walls: bool = True) -> dict[str, TriangleMesh]:
        """The housing as triangle meshes [m], world frame, normals towards the grains: walls and
        floor towards the belt, the chute floor upwards, side walls inwards, the belt band outwards."""
        p, w, e = self.params, self.inner_half_width_m, self.params.element_size_m
        out = {"boot_lower_wall": extrude_polyline(self.lower_wall, -w, w, e, "boot_lower_wall", flip=True),
               "boot_upper_wall": extrude_polyline(self.upper_wall, -w, w, e, "boot_upper_wall", flip=True)}
        chute = extrude_polyline(self.chute_floor, -w, w, e, "boot_chute", flip=False)
        if _mean_normal(chute)[2] < 0.0:
            chute = extrude_polyline(self.chute_floor, -w, w, e, "boot_chute", flip=True)
        out["boot_chute"] = chute
        if include_side_walls:
            for sign, label in ((+1.0, "plus_y"), (-1.0, "minus_y")):
                out[f"boot_side_{label}"] = _fan(self.side_outline(), sign * w, -sign, f"boot_side_{label}")
                out[f"boot_chute_side_{label}"] = _fan(self.chute_side_outline(), sign * w, -sign,
                                                       f"boot_chute_side_{label}")
        if include_belt:
            out["boot_belt"] = extrude_polyline(self.belt_line, -0.5 * p.belt_width_m, 0.5 * p.belt_width_m, e,
                                        "boot_belt", flip=False)
        return out

    def housing_mesh(self, include_side_walls: bool = False) -> TriangleMesh:
        """Walls, floor and chute (and side walls if asked) as one welded mesh (the belt band is
        separate: it moves)."""
        parts = self.meshes(include_belt=False, include_side_walls=include_side_walls)
        return merge(list(parts.values()), "boot_housing")

    def side_walls(self, material: str = "steel") -> list:
        """The side walls as analytic planes y = +-w (normals inwards), `dembody.engine.walls.WallPlane`."""
        from dembody.engine.walls import WallPlane
        w = self.inner_half_width_m
        return [WallPlane((0.0, w, 0.0), (0.0, -1.0, 0.0), material, name="boot_side_plus_y"),
                WallPlane((0.0, -w, 0.0), (0.0, 1.0, 0.0), material, name="boot_side_minus_y")]

    def belt_band_walls(self, belt_speed_m_per_s: float, material: str = "steel", width_m: float | None = None) -> list:
        """The belt's outer face over the boot as analytic walls that stay in place while their surface
        moves at the belt speed: a rectangle on each strand (surface velocity along the strand) and an
        outer cylinder of radius r_T about the tail drum axis spinning at v / r_T. `width_m` (default:
        the housing's inner width, so no grain slips past the belt edges into the belt loop, where a
        real boot has the drum). Needs the circular boot (`is_circular`); another belt line (the
        clothoid) raises ValueError naming it: use `belt_band_mesh`."""
        from dembody.engine.walls import WallCylinder, WallMotion, WallRectangle
        v = float(belt_speed_m_per_s)
        if not (math.isfinite(v) and v > 0.0):
            raise _range_error("belt_speed_m_per_s", belt_speed_m_per_s, "> 0 m/s")
        r = self.params.pitch_radius_m
        if not self.is_circular():
            raise _range_error("trajectory", "a belt line that is not straight strands on a circular drum",
                               "the circular boot for the analytic belt band (another belt line: "
                               "`belt_band_mesh`, which follows it)")
        w = 2.0 * self.inner_half_width_m if width_m is None else float(width_m)
        top = self.wall_top_m
        sign = self.loaded_sign  # x of the loaded (up-going) strand
        walls = []
        for x, up, name in ((sign * r, +1.0, "belt_loaded_strand"), (-sign * r, -1.0, "belt_return_strand")):
            walls.append(WallRectangle((x, 0.0, 0.5 * top), (math.copysign(1.0, x), 0.0, 0.0), (0.0, 0.0, 1.0),
                                       top, w, material, motion=WallMotion(surface_velocity=(0.0, 0.0, up * v)),
                                       name=name))
        # the loaded strand at x = -r rises: the belt turns about +y (v = omega x r at the bottom is -x)
        spin = -sign * v / r
        walls.append(WallCylinder((0.0, 0.0, 0.0), (0.0, 1.0, 0.0), r, material, side="outer",
                                  axial_min=-0.5 * w, axial_max=0.5 * w, motion=WallMotion(angular_velocity=spin),
                                  name="belt_drum"))
        return walls

    def is_circular(self, tol_m: float = 1e-6) -> bool:
        """Whether the belt line over the boot is straight strands at x = +-r_T on a circle of r_T
        about the drum centre (the analytic belt band fits it)."""
        r = self.params.pitch_radius_m
        pts = self.belt_point(self._samples(self.s_top[0], self.s_top[1], 0.01, 2.0))
        below = pts[:, 1] < 0.0
        off_circle = np.abs(np.hypot(pts[below, 0], pts[below, 1]) - r).max(initial=0.0)
        off_strand = np.abs(np.abs(pts[~below, 0]) - r).max(initial=0.0)
        return bool(max(off_circle, off_strand) <= tol_m)

    def belt_band_mesh(self, belt_speed_m_per_s: float, width_m: float | None = None) -> TriangleMesh:
        """The belt's outer face over the boot as a mesh that follows any belt line (the clothoid
        boots), normals outwards, each triangle carrying the belt speed along its own facet as its
        surface velocity (`TriangleMesh.surface_velocity`): a band that stays in place while its
        surface moves, like `belt_band_walls` for the circle. `width_m` as there."""
        v = float(belt_speed_m_per_s)
        if not (math.isfinite(v) and v > 0.0):
            raise _range_error("belt_speed_m_per_s", belt_speed_m_per_s, "> 0 m/s")
        half = self.inner_half_width_m if width_m is None else 0.5 * float(width_m)
        line = self.belt_line
        mesh = extrude_polyline(line, -half, half, self.params.element_size_m, "belt_band", flip=False)
        n_y = len(mesh.triangles) // (2 * (len(line) - 1))
        chord = np.diff(line, axis=0)
        chord /= np.linalg.norm(chord, axis=1)[:, None]
        per_segment = np.c_[v * chord[:, 0], np.zeros(len(chord)), v * chord[:, 1]]
        seg = np.repeat(np.arange(len(chord)), n_y)
        return TriangleMesh(mesh.vertices, mesh.triangles, "belt_band", np.r_[per_segment[seg], per_segment[seg]])

    def belt_surface_velocity(self, points_xz: np.ndarray, belt_speed_m_per_s: float) -> np.ndarray:
        """Velocity (x, z) [m/s] of the belt's surface nearest to each point: v times the tangent."""
        s = self.project(points_xz)
        return belt_speed_m_per_s * self.trajectory.tangent(self.belt_s(s))

    def project(self, points_xz: np.ndarray) -> np.ndarray:
        """s_boot [m] of the belt line point nearest to each point (x, z), searched over the boot
        part of the belt at 1 mm (then refined to the sample spacing's accuracy)."""
        pts = np.asarray(points_xz, float).reshape(-1, 2)
        s = self._samples(self.s_top[0], self.s_top[1], 0.001, 0.2)
        line = self.belt_point(s)
        out = np.empty(len(pts))
        for i in range(0, len(pts), 2048):
            d2 = np.sum((pts[i:i + 2048, None, :] - line[None]) ** 2, axis=-1)
            out[i:i + 2048] = s[np.argmin(d2, axis=1)]
        return out

    # ------------------------------------------------------------------ feed and removal
    def feed_box(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) corners [m] of the feed box (see `feed_region`)."""
        p = self.params
        a = math.radians(p.chute_angle_deg)
        c = self.chute_outlet
        u0, u1 = p.feed_box_gap_m, p.feed_box_gap_m + p.feed_box_length_m
        xs = sorted((c[0] + self.chute_outward_sign * u0, c[0] + self.chute_outward_sign * u1))
        z0 = c[1] + u1 * math.tan(a) + p.feed_box_gap_m
        w = self.inner_half_width_m - p.feed_box_gap_m
        return np.array([xs[0], -w, z0]), np.array([xs[1], w, z0 + p.feed_box_height_m])

    def feed_speed(self) -> float:
        """Speed [m/s] grains are fed with: `feed_speed_m_per_s` or the speed of a grain sliding from
        rest at the chute inlet to the feed box middle, sqrt(2 g l (sin a - mu cos a))."""
        p = self.params
        if p.feed_speed_m_per_s is not None:
            return float(p.feed_speed_m_per_s)
        a = math.radians(p.chute_angle_deg)
        u_mid = p.feed_box_gap_m + 0.5 * p.feed_box_length_m
        run = max(p.chute_length_m - u_mid / math.cos(a), 0.0)
        return math.sqrt(2.0 * GRAVITY * run * (math.sin(a) - p.chute_wall_friction * math.cos(a)))

    def feed_region(self, mass_flow_kg_per_s: float, belt_speed_m_per_s: float | None = None,
                    pitch_m: float = 0.138, bulk_density_kg_per_m3: float = 675.0,
                    bucket_volume_m3: float | None = None) -> FeedRegion:
        """Where grains enter: the box above the chute outlet, the velocity down the chute and the
        mass flow [kg/s]. With `belt_speed_m_per_s` the feed is checked against what the buckets can
        carry (`dembody.elevator.scooping.check_feed`: speed <= 0 raises, overload warns)."""
        m = mass_flow_kg_per_s
        if isinstance(m, bool) or not isinstance(m, (int, float)) or not math.isfinite(m) or m < 0.0:
            raise _range_error("mass_flow_kg_per_s", m, "finite, >= 0")
        if belt_speed_m_per_s is not None:
            from dembody.elevator.scooping import check_feed
            from dembody.geometry.bucket import water_fill_volume
            volume = water_fill_volume(self.params.bucket) if bucket_volume_m3 is None else bucket_volume_m3
            check_feed(belt_speed_m_per_s, m, self.params.feed_side, pitch_m=pitch_m,
                       bucket_volume_m3=volume, bulk_density_kg_per_m3=bulk_density_kg_per_m3)
        lo, hi = self.feed_box()
        d = -self.chute_direction * self.feed_speed()
        return FeedRegion(tuple(map(float, lo)), tuple(map(float, hi)), (float(d[0]), 0.0, float(d[1])),
                          float(m), self.params.feed_side)

    @property
    def loaded_sign(self) -> float:
        """Sign of x on the loaded (up-going) strand (-1 for the default belt line)."""
        return float(np.sign(self.belt_point(np.array(self.s_top[1]))[0]))

    def removed(self, points_xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lifted, elsewhere) masks of grains to remove: `lifted` above the removal height on the
        loaded strand's side (count them per bucket), `elsewhere` above it on the other side or
        outside the housing's width (escaped)."""
        p = np.asarray(points_xyz, float).reshape(-1, 3)
        high = p[:, 2] > self.removal_height_m
        loaded = np.sign(p[:, 0]) == self.loaded_sign
        out_of_width = np.abs(p[:, 1]) > self.inner_half_width_m
        return high & loaded & ~out_of_width, (high & ~loaded) | out_of_width

    def bounds(self, margin: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds (lower, upper) [m] of the housing and feed box, widened by margin."""
        pts = np.r_[self.lower_wall, self.upper_wall, self.chute_floor, self.chute_side_outline()]
        w = self.inner_half_width_m
        lo = np.array([pts[:, 0].min() - margin, -w - margin, pts[:, 1].min() - margin])
        hi = np.array([pts[:, 0].max() + margin, w + margin, max(pts[:, 1].max(), self.wall_top_m) + margin])
        return lo, hi

    def to_dict(self) -> dict:
        """Parameters and derived dimensions (SI) for reports and the JSON result."""
        return {"params": self.params.to_dict(),
                "s0_belt_m": self.s0,
                "envelope_offset_m": self.envelope_offset_m,
                "inner_half_width_m": self.inner_half_width_m,
                "wall_top_m": self.wall_top_m,
                "removal_height_m": self.removal_height_m,
                "s_top_m": list(self.s_top),
                "chute_outlet_m": self.chute_outlet.tolist(),
                "chute_lip_m": self.chute_lip.tolist(),
                "chute_inlet_m": self.chute_inlet.tolist(),
                "chute_gap_to_bucket_path_m": self.chute_gap_m,
                "feed_box_m": [b.tolist() for b in self.feed_box()],
                "feed_speed_m_per_s": self.feed_speed()}


def plot_section(boot: Boot, path="boot_section.png", buckets_every_m: float = 0.138) -> str:
    """PNG of the boot's x-z section: belt line, walls, chute, feed box, buckets (every pitch, with
    the swept envelope's outer line), removal height and the measured range's ends; returns path."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 9))
    ax.plot(*boot.belt_line.T, "k-", lw=1, label="belt line")
    ax.plot(*boot.lower_wall.T, "b-", lw=2, label="housing wall / floor")
    ax.plot(*boot.upper_wall.T, "b-", lw=2)
    ax.plot(*boot.chute_floor.T, "g-", lw=2, label=f"chute ({boot.params.feed_side} strand)")
    lo, hi = boot.feed_box()
    ax.add_patch(plt.Rectangle((lo[0], lo[2]), hi[0] - lo[0], hi[2] - lo[2], color="orange", alpha=0.6,
                               label="feed box"))
    for s in np.arange(boot.s_top[0], boot.s_top[1], buckets_every_m):
        pts = boot.bucket_points(np.array([s]), deviation=0.0)[0]
        ax.fill(pts[:, 0], pts[:, 1], color="grey", alpha=0.5, lw=0)
    env = boot.belt_point(np.linspace(*boot.s_top, 400)) + boot.envelope_offset_m * \
        boot.trajectory.normal(boot.belt_s(np.linspace(*boot.s_top, 400)))
    ax.plot(*env.T, "r:", lw=1, label=f"envelope offset E = {boot.envelope_offset_m * 1e3:.1f} mm")
    ax.axhline(boot.removal_height_m, color="m", ls="--", lw=1, label="removal height")
    for s in MEASURE_START_M, MEASURE_END_M:
        ax.plot(*boot.belt_point(s), "kx")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m] (tail drum centre at 0)")
    ax.legend(fontsize=7, loc="center")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return str(path)


def _mean_normal(mesh: TriangleMesh) -> np.ndarray:
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    return np.cross(b - a, c - a).sum(axis=0)


def build_boot(params: BootParams | None = None, trajectory: Trajectory | None = None) -> Boot:
    """The boot housing for `params` (default `BootParams()`) around the belt line `trajectory`
    (default: the straight-drum elevator of the params); validates everything (ValueError naming
    the field, the value and the allowed range) before any simulation."""
    return Boot(params, trajectory)


def removal_height(boot: Boot | None = None) -> float:
    """Height [m] above the tail drum centre on the loaded strand above which lifted grains are
    removed and counted per bucket: the top of a bucket whose joint is at s = measure_end_m
    (1.5 m, the end of the measured range), plus removal_margin_m (0.05 m). 1.280 m for the
    default boot."""
    return (boot or build_boot()).removal_height_m
