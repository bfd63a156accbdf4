"""Parametric sheet-metal scooping bucket (centrifugal bucket), its watertight mesh and its numbers.

Shape (a prism of one cross-section plus two flat side plates, all of one sheet thickness t):
the cross-section in the (x, z) plane has a vertical back wall (on the belt), a flat bottom and a
front wall leaning outward by `front_angle_deg` against the back wall, the two bottom corners
rounded with the inner radius `bottom_radius_m` (outer radius R + t). The rim is the plane
z = h: the back wall, the front wall (cut horizontally) and the side plates all end there, so
the bucket upright holds water up to z = h. Catalogue dimensions are outer ones: width b along
the drum axis (side plates included), projection e1 from the back plate's outer face to the
outer front lip, height h from the bottom's outer face to the rim.

Bucket frame (`bucket_mesh`, mass properties): right-handed, metres.
- x: projection direction, away from the belt; x = 0 is the back plate's outer face (the face on
  the belt).
- y: along the width (the drum axis); y = 0 is the middle of the width.
- z: up along the back wall, the opening faces +z (the bucket as it hangs on the up-going
  strand); z = 0 is the mounting point (the joint on the belt) at `mount_height_m` above the
  bucket's bottom (default: the height of the sheet's centre of mass, so that the centre of
  mass lies on the back-plate normal through the joint, as the bucket-belt model assumes).
So the origin is the mounting point on the back plate's outer face, the bottom's outer face is
at z = -mount_height, the rim at z = h - mount_height.

Default: the 125 x 106 - C centrifugal bucket of the test elevator, b = 0.125 m, e1 = 0.106 m,
with the unknown dimensions chosen so that the water-fill volume is about 0.9 dm^3 (what the
dissertation's fill grades imply, docs/reference_dissertation.md section 7); see docs/bucket.md for each choice.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from dembody.geometry.mass_properties import MassProperties, mesh_mass_properties
from dembody.geometry.mesh import TriangleMesh, polygon_centroid, weld

STEEL_DENSITY = 7850.0          # kg/m^3
MAX_FRONT_ANGLE_DEG = 75.0      # front walls leaning more than this are not buckets
FINE_ARC_SEGMENTS = 4000        # per fillet, for the water-fill polygon


def _range_error(name: str, value, allowed: str) -> ValueError:
    return ValueError(f"bucket geometry: {name} = {value!r} is not allowed (allowed: {allowed})")


@dataclass(frozen=True)
class BucketGeometry:
    """Dimensions of a sheet-metal scooping bucket, SI (see the module docstring for the shape).

    width_m          b, outer width along the drum axis [m]
    projection_m     e1, outer projection from the belt (back plate's outer face) [m]
    height_m         h, outer height from the bottom's outer face to the rim [m]
    front_angle_deg  angle between the front wall and the back wall [deg], 0 = parallel (box),
                     0 <= angle < 75 and small enough that the front wall meets the bottom
    bottom_radius_m  inner radius R of both bottom corners [m], 0 = sharp inner corner
    wall_thickness_m sheet thickness t [m]
    element_size_m   target triangle edge length along straight walls and the width [m]
    arc_segments     segments per bottom-corner arc of the mesh (>= 1)
    mount_height_m   height of the mounting point (frame origin) above the bottom's outer face
                     [m], 0 ... h; None = the height of the centre of mass
    """

    width_m: float = 0.125
    projection_m: float = 0.106
    height_m: float = 0.100
    front_angle_deg: float = 30.0
    bottom_radius_m: float = 0.020
    wall_thickness_m: float = 0.001
    element_size_m: float = 0.01
    arc_segments: int = 8
    mount_height_m: float | None = None

    def __post_init__(self) -> None:
        def finite_pos(name: str, value, upper: float) -> None:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or value <= 0.0 or value > upper:
                raise _range_error(name, value, f"finite, > 0, <= {upper:g} m")
        finite_pos("width_m", self.width_m, 5.0)
        finite_pos("projection_m", self.projection_m, 2.0)
        finite_pos("height_m", self.height_m, 2.0)
        t = self.wall_thickness_m
        t_max = 0.5 * min(self.width_m, self.projection_m, self.height_m)
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t) or t <= 0.0 \
                or t >= t_max:
            raise _range_error("wall_thickness_m", t,
                               f"finite, > 0 and < {t_max:.6g} m (half of the smallest of width "
                               f"{self.width_m:g}, projection {self.projection_m:g}, height {self.height_m:g} m)")
        a = self.front_angle_deg
        if isinstance(a, bool) or not isinstance(a, (int, float)) or not math.isfinite(a) \
                or a < 0.0 or a >= MAX_FRONT_ANGLE_DEG:
            raise _range_error("front_angle_deg", a, f"0 <= angle < {MAX_FRONT_ANGLE_DEG:g} deg")
        # The inner front line must meet the inner bottom line right of the inner back wall.
        bottom_len = self.inner_bottom_length()
        if bottom_len < 0.0:
            a_max = math.degrees(math.atan((self.projection_m - t - t / math.cos(math.radians(a)))
                                           / (self.height_m - t)))
            raise _range_error("front_angle_deg", a,
                               f"0 <= angle < {min(a_max, MAX_FRONT_ANGLE_DEG):.4g} deg for projection "
                               f"{self.projection_m:g} m and height {self.height_m:g} m (a steeper front wall "
                               "would cross the back wall above the bottom)")
        r = self.bottom_radius_m
        if isinstance(r, bool) or not isinstance(r, (int, float)) or not math.isfinite(r) or r < 0.0:
            raise _range_error("bottom_radius_m", r, "finite, >= 0")
        r_max = self.max_bottom_radius()
        if r > r_max:
            raise _range_error("bottom_radius_m", r,
                               f"0 ... {r_max:.6g} m (the largest radius whose two bottom fillets fit the "
                               "inner bottom and walls for these width/projection/height/angle/thickness)")
        e = self.element_size_m
        if isinstance(e, bool) or not isinstance(e, (int, float)) or not math.isfinite(e) or e <= 0.0 \
                or e > 1.0:
            raise _range_error("element_size_m", e, "finite, > 0, <= 1 m")
        if isinstance(self.arc_segments, bool) or not isinstance(self.arc_segments, (int, np.integer)) \
                or not 1 <= self.arc_segments <= 1024:
            raise _range_error("arc_segments", self.arc_segments, "integer 1 ... 1024")
        m = self.mount_height_m
        if m is not None and (isinstance(m, bool) or not isinstance(m, (int, float)) or not math.isfinite(m)
                              or m < 0.0 or m > self.height_m):
            raise _range_error("mount_height_m", m, f"None or 0 ... height_m = {self.height_m:g} m")

    # ---------------------------------------------------------------- derived dimensions
    @property
    def _tan(self) -> float:
        return math.tan(math.radians(self.front_angle_deg))

    def _inner_front_x(self, z: float) -> float:
        """x of the inner face of the front wall at height z (profile frame, z from the bottom)."""
        a = math.radians(self.front_angle_deg)
        return self.projection_m - self.wall_thickness_m / math.cos(a) - (self.height_m - z) * math.tan(a)

    def inner_bottom_length(self) -> float:
        """Length of the inner bottom line between the inner back wall and the inner front line [m]."""
        return self._inner_front_x(self.wall_thickness_m) - self.wall_thickness_m

    def max_bottom_radius(self) -> float:
        """Largest inner bottom radius [m] for which both fillets fit (tangent points on the walls)."""
        t, h = self.wall_thickness_m, self.height_m
        k_front = math.tan(math.radians(45.0 + 0.5 * self.front_angle_deg))  # fillet at 90 + angle
        cos_a = math.cos(math.radians(self.front_angle_deg))
        limits = [self.inner_bottom_length() / (1.0 + 1.0 / k_front),   # both fillets on the bottom
                  h - t,                                                   # back wall
                  (h - t) / cos_a * k_front]                               # front wall
        return max(0.0, min(limits))

    @property
    def inner_width(self) -> float:
        """b - 2 t: width of the cavity [m]."""
        return self.width_m - 2.0 * self.wall_thickness_m

    def resolved_mount_height(self) -> float:
        """Height of the frame origin above the bottom's outer face [m]."""
        if self.mount_height_m is not None:
            return float(self.mount_height_m)
        return float(_profile_mass_properties(self, STEEL_DENSITY).centre_of_mass[2])

    def with_(self, **changes) -> "BucketGeometry":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict:
        """Fields and derived numbers (SI) for reports."""
        return {"width_m": self.width_m, "projection_m": self.projection_m, "height_m": self.height_m,
                "front_angle_deg": self.front_angle_deg, "bottom_radius_m": self.bottom_radius_m,
                "wall_thickness_m": self.wall_thickness_m, "element_size_m": self.element_size_m,
                "arc_segments": self.arc_segments, "mount_height_m": self.mount_height_m}


# ---------------------------------------------------------------- cross-section as segments
def _inner_skin(g: BucketGeometry):
    """The inner skin from the back rim (t, h) to the front rim, as segments in (x, z), profile frame.

    Returns a list of ("line", p0, p1) and ("arc", centre, theta0, theta1) with the inner radius R;
    the outer skin is the same with lines shifted by t along their outward normals and radius R + t.
    """
    t, h, r = g.wall_thickness_m, g.height_m, g.bottom_radius_m
    a = math.radians(g.front_angle_deg)
    # Corner 1 (back/bottom) at (t, t): fillet centre (t + r, t + r), tangent points (t, t+r), (t+r, t).
    c1 = np.array([t + r, t + r])
    # Corner 2 (bottom/front): the front line x = xf(z); the fillet centre lies r above the bottom
    # and r inside the front line: centre x = xf(t + r) - r / cos(a).
    c2 = np.array([g._inner_front_x(t + r) - r / math.cos(a), t + r])
    n_front = np.array([math.cos(a), -math.sin(a)])     # outward normal of the front wall
    p_front_tangent = c2 + r * n_front
    back_top = np.array([t, h])
    front_top = np.array([g._inner_front_x(h), h])
    segs = [("line", back_top, np.array([t, t + r])),
            ("arc", c1, math.pi, 1.5 * math.pi),
            ("line", np.array([t + r, t]), np.array([c2[0], t])),
            ("arc", c2, 1.5 * math.pi, 2.0 * math.pi - a),
            ("line", p_front_tangent, front_top)]
    return segs


def _line_normal(p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Outward (away from the cavity) unit normal of an inner-skin line traversed back -> front."""
    d = (p1 - p0) / np.linalg.norm(p1 - p0)
    return np.array([-d[1], d[0]]) * -1.0   # right-hand normal of the traversal


def _skin_points(g: BucketGeometry, outer: bool, arc_segments: int, element: float) -> np.ndarray:
    """Nodes of the inner or outer skin, back rim -> front rim, (x, z) profile frame."""
    t, r, h = g.wall_thickness_m, g.bottom_radius_m, g.height_m
    rr = r + t if outer else r
    pts: list[np.ndarray] = []
    for seg in _inner_skin(g):
        if seg[0] == "line":
            p0, p1 = seg[1], seg[2]
            length = float(np.linalg.norm(p1 - p0))
            if length <= 1e-12 * max(h, 1.0):
                continue
            n = max(1, int(math.ceil(length / element - 1e-9)))
            s = np.linspace(0.0, 1.0, n + 1)
            line = p0[None, :] + s[:, None] * (p1 - p0)[None, :]
            if outer:
                line = line + t * _line_normal(p0, p1)[None, :]
            pts.extend(line)
        else:
            _, c, th0, th1 = seg
            if rr <= 0.0:
                pts.append(c.copy())
                continue
            th = np.linspace(th0, th1, arc_segments + 1)
            pts.extend(c[None, :] + rr * np.c_[np.cos(th), np.sin(th)])
    # Drop consecutive duplicates (segment joints).
    out = [pts[0]]
    for p in pts[1:]:
        if np.linalg.norm(p - out[-1]) > 1e-12:
            out.append(p)
    arr = np.array(out)
    if outer:
        # The outer rim nodes lie on the rim plane z = h: back (0, h), front (e1, h).
        arr[0] = [0.0, h]
        arr[-1] = [g.projection_m, h]
    return arr


def _exact_skin_area_term(g: BucketGeometry, outer: bool) -> float:
    """Exact  1/2 * integral (x dz - z dx)  along the inner or outer skin, back rim -> front rim."""
    t, r, h = g.wall_thickness_m, g.bottom_radius_m, g.height_m
    rr = r + t if outer else r
    total = 0.0
    segs = _inner_skin(g)
    for k, seg in enumerate(segs):
        if seg[0] == "line":
            p0, p1 = seg[1].copy(), seg[2].copy()
            if outer:
                n = _line_normal(seg[1], seg[2])
                p0, p1 = p0 + t * n, p1 + t * n
                if k == 0:
                    p0 = np.array([0.0, h])
                if k == len(segs) - 1:
                    p1 = np.array([g.projection_m, h])
            total += 0.5 * (p0[0] * p1[1] - p0[1] * p1[0])
        else:
            _, c, th0, th1 = seg
            total += 0.5 * (rr * rr * (th1 - th0) + rr * (c[0] * (math.sin(th1) - math.sin(th0))
                                                        - c[1] * (math.cos(th1) - math.cos(th0))))
    return total


def _closing_term(p_from: np.ndarray, p_to: np.ndarray) -> float:
    return 0.5 * (p_from[0] * p_to[1] - p_from[1] * p_to[0])


def inner_section_polygon(g: BucketGeometry, arc_segments: int = 32) -> np.ndarray:
    """The cavity's cross-section (x, z) [m] in the bucket frame (z from the mounting point), from the
    back rim along the inner skin to the front rim; closing it along the rim gives the region that
    holds bulk. `arc_segments` per bottom fillet."""
    pts = _skin_points(g, outer=False, arc_segments=arc_segments, element=1e9).copy()
    pts[:, 1] -= g.resolved_mount_height()
    return pts


def inner_section_area(g: BucketGeometry) -> float:
    """Exact area of the cavity's cross-section below the rim z = h [m^2] (arcs as arcs)."""
    skin = _exact_skin_area_term(g, outer=False)
    front_top = np.array([g._inner_front_x(g.height_m), g.height_m])
    return skin + _closing_term(front_top, np.array([g.wall_thickness_m, g.height_m]))


def outer_section_area(g: BucketGeometry) -> float:
    """Exact area of the bucket's outer cross-section (cavity included) below the rim [m^2]."""
    skin = _exact_skin_area_term(g, outer=True)
    return skin + _closing_term(np.array([g.projection_m, g.height_m]), np.array([0.0, g.height_m]))


def sheet_volume(g: BucketGeometry) -> float:
    """Exact volume of the sheet [m^3]: outer prism minus cavity, A_out b - A_in (b - 2 t)."""
    return outer_section_area(g) * g.width_m - inner_section_area(g) * g.inner_width


def sheet_area(g: BucketGeometry) -> float:
    """Mid-surface area of the sheet [m^2]: sheet volume / thickness (exact for this offset shape)."""
    return sheet_volume(g) / g.wall_thickness_m


def _polygon_area(p: np.ndarray) -> float:
    x, z = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(z, -1)) - np.dot(z, np.roll(x, -1)))


def _clip_below(p: np.ndarray, level: float) -> np.ndarray:
    """Sutherland-Hodgman clip of a closed polygon (x, z) to the half-plane z <= level."""
    out = []
    n = len(p)
    for i in range(n):
        a, b = p[i], p[(i + 1) % n]
        ina, inb = a[1] <= level, b[1] <= level
        if ina:
            out.append(a)
        if ina != inb:
            s = (level - a[1]) / (b[1] - a[1])
            out.append(a + s * (b - a))
    return np.array(out) if out else np.zeros((0, 2))


def rim_level(g: BucketGeometry) -> float:
    """Lowest point of the rim above the bottom's outer face [m] (the rim is the plane z = h)."""
    return g.height_m


def water_fill_volume(g: BucketGeometry, level: float | None = None) -> float:
    """Water the bucket holds upright (opening up) [m^3], filled to `level` [m above the bottom's
    outer face]; default and upper limit: the lowest point of the rim (water spills above it).

    Computed by clipping the inner cross-section (arcs with FINE_ARC_SEGMENTS segments, relative
    error < 1e-7) at the level, times the inner width b - 2 t.
    """
    rim = rim_level(g)
    if level is None:
        level = rim
    if not (math.isfinite(level) and 0.0 <= level <= rim):
        raise _range_error("level", level, f"0 ... {rim:g} m (the rim; water above it spills)")
    inner = _skin_points(g, outer=False, arc_segments=FINE_ARC_SEGMENTS, element=1e9)
    clipped = _clip_below(inner, level)
    if len(clipped) < 3:
        return 0.0
    return _polygon_area(clipped) * g.inner_width


# ---------------------------------------------------------------- mesh
def _triangulate(poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fan triangulation of a convex counter-clockwise polygon (x, z) from its area centroid.

    Returns (nodes [n+1, 2] = polygon nodes then the centroid, triangles [n, 3] counter-clockwise).
    Collinear nodes are fine (no T-joints: every polygon edge is one triangle edge). Both section
    polygons of the bucket are convex for every allowed geometry; a non-convex one is refused.
    """
    area, centre = polygon_centroid(poly)
    n = len(poly)
    k = np.arange(n)
    tri = np.c_[k, (k + 1) % n, np.full(n, n)]
    nodes = np.r_[poly, centre[None, :]]
    a, b, c = nodes[tri[:, 0]], nodes[tri[:, 1]], nodes[tri[:, 2]]
    twice = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    if not np.all(twice > 1e-12 * area):
        raise RuntimeError("bucket mesh: section polygon is not convex around its centroid")
    return nodes, tri


def _strip(curve: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Quads of the extrusion of an (x, z) polyline over the y nodes, as triangle corners [T, 3, 3].

    Orientation: normal = dy * (-dz, 0, dx), the left normal of the traversal in (x, z) for
    increasing y.
    """
    tris = []
    for i in range(len(curve) - 1):
        (x0, z0), (x1, z1) = curve[i], curve[i + 1]
        for j in range(len(ys) - 1):
            y0, y1 = ys[j], ys[j + 1]
            p00, p10 = (x0, y0, z0), (x1, y0, z1)
            p11, p01 = (x1, y1, z1), (x0, y1, z0)
            tris.append((p00, p10, p11))
            tris.append((p00, p11, p01))
    return np.array(tris, dtype=np.float64).reshape(-1, 3, 3)


def _face(poly: np.ndarray, y: float, normal_plus_y: bool) -> np.ndarray:
    """Triangulated flat polygon (x, z) at height y; counter-clockwise (x, z) gives normal -y."""
    nodes, tri = _triangulate(poly)
    if normal_plus_y:
        tri = tri[:, ::-1]
    p3 = np.c_[nodes[:, 0], np.full(len(nodes), y), nodes[:, 1]]
    return p3[tri]


def _rim_nodes(x0: float, x1: float, h: float, element: float) -> np.ndarray:
    n = max(1, int(math.ceil((x1 - x0) / element - 1e-9)))
    return np.c_[np.linspace(x0, x1, n + 1), np.full(n + 1, h)]


def _profile_corners(g: BucketGeometry) -> np.ndarray:
    """All triangle corners [T, 3, 3] of the closed sheet in the profile frame (z from the bottom)."""
    t, h, b = g.wall_thickness_m, g.height_m, g.width_m
    e = g.element_size_m
    inner = _skin_points(g, outer=False, arc_segments=g.arc_segments, element=e)
    outer = _skin_points(g, outer=True, arc_segments=g.arc_segments, element=e)
    x_front_in = inner[-1, 0]
    opening = _rim_nodes(t, x_front_in, h, e)            # inner back rim -> inner front rim
    back_cap = np.array([[0.0, h], [t, h]])
    front_cap = np.array([[x_front_in, h], [g.projection_m, h]])
    n_mid = max(1, int(math.ceil((b - 2 * t) / e - 1e-9)))
    ys_inner = np.linspace(-0.5 * b + t, 0.5 * b - t, n_mid + 1)
    ys_full = np.r_[-0.5 * b, ys_inner, 0.5 * b]
    # Profile polygons, counter-clockwise in (x, z): the cavity and the full outer section.
    cavity = np.r_[inner, opening[::-1][1:-1]]
    section = np.r_[outer, front_cap[::-1][1:], opening[::-1][1:], back_cap[::-1][1:-1]]
    parts = [
        _strip(inner, ys_inner),                          # inner skin: left normal points into the cavity
        _strip(outer[::-1], ys_full),                     # outer skin traversed front -> back: outward
        _strip(back_cap, ys_full),                        # rim of the back wall (+z)
        _strip(front_cap, ys_full),                       # rim of the front wall (+z)
        _strip(opening, ys_full[:2]),                     # rims of the two side plates (+z)
        _strip(opening, ys_full[-2:]),
        _face(section, -0.5 * b, normal_plus_y=False),    # outer faces of the side plates
        _face(section, 0.5 * b, normal_plus_y=True),
        _face(cavity, -0.5 * b + t, normal_plus_y=True),  # inner faces of the side plates (into the cavity)
        _face(cavity, 0.5 * b - t, normal_plus_y=False),
    ]
    return np.concatenate(parts)


def bucket_mesh(g: BucketGeometry | None = None, name: str = "bucket") -> TriangleMesh:
    """Watertight, outward-oriented closed mesh of the bucket's sheet in the bucket frame [m].

    Every edge is shared by exactly two triangles, the enclosed volume is the sheet volume and the
    surface is a sphere topologically (Euler characteristic 2). Frame: see the module docstring.
    """
    g = g or BucketGeometry()
    corners = _profile_corners(g)
    corners = corners.copy()
    corners[:, :, 2] -= g.resolved_mount_height()
    vertices, triangles = weld(corners, 1e-9 * g.wall_thickness_m)
    return TriangleMesh(vertices, triangles, name)


def _profile_mass_properties(g: BucketGeometry, density: float) -> MassProperties:
    corners = _profile_corners(g)
    vertices, triangles = weld(corners, 1e-9 * g.wall_thickness_m)
    return mesh_mass_properties(TriangleMesh(vertices, triangles, "bucket"), density)


def bucket_mass_properties(g: BucketGeometry | None = None, density: float = STEEL_DENSITY) -> MassProperties:
    """Mass, centre of mass and inertia (about the centre of mass) of the sheet in the bucket frame,
    from the mesh by the divergence theorem; `density` [kg/m^3] (default steel 7850)."""
    g = g or BucketGeometry()
    return mesh_mass_properties(bucket_mesh(g), density)


@functools.lru_cache(maxsize=64)
def cached_mass_properties(g: BucketGeometry, density: float = STEEL_DENSITY) -> MassProperties:
    """`bucket_mass_properties`, cached per (geometry, density) (geometries are frozen); do not
    modify the returned arrays."""
    return bucket_mass_properties(g, density)


def sheet_mass(g: BucketGeometry | None = None, density: float = STEEL_DENSITY) -> float:
    """Mass of the bucket's sheet [kg] at `density` [kg/m^3] (from the mesh)."""
    return bucket_mass_properties(g, density).mass


def bucket_summary(g: BucketGeometry | None = None, density: float = STEEL_DENSITY) -> dict:
    """Dimensions, water-fill volume, sheet volume, mass, centre of mass and inertia (SI) as a dict."""
    g = g or BucketGeometry()
    mesh = bucket_mesh(g)
    mp = mesh_mass_properties(mesh, density)
    lo, hi = mesh.bounds()
    return {
        "geometry": g.to_dict(),
        "frame": "origin: mounting point on the back plate's outer face, mid-width; x: projection "
                 "(away from the belt), y: width (drum axis), z: up along the back wall, opening +z",
        "mount_height_m": g.resolved_mount_height(),
        "water_fill_volume_m3": water_fill_volume(g),
        "water_fill_volume_dm3": water_fill_volume(g) * 1e3,
        "inner_section_area_m2": inner_section_area(g),
        "sheet_volume_m3": sheet_volume(g),
        "sheet_volume_mesh_m3": mp.volume,
        "density_kg_per_m3": density,
        "mass_kg": mp.mass,
        "centre_of_mass_m": mp.centre_of_mass.tolist(),
        "com_distance_from_mount_m": float(np.linalg.norm(mp.centre_of_mass)),
        "inertia_com_kg_m2": mp.inertia_com.tolist(),
        "bounds_m": [lo.tolist(), hi.tolist()],
        "triangles": mesh.triangle_count,
        "vertices": len(mesh.vertices),
    }


def summary_text(summary: dict) -> str:
    """Plain-text form of `bucket_summary` (mm, dm^3, g)."""
    g = summary["geometry"]
    com = summary["centre_of_mass_m"]
    lines = [
        f"bucket {g['width_m'] * 1e3:.1f} x {g['projection_m'] * 1e3:.1f} mm (b x e1), height "
        f"{g['height_m'] * 1e3:.1f} mm, front angle {g['front_angle_deg']:g} deg, bottom radius "
        f"{g['bottom_radius_m'] * 1e3:.1f} mm (inner), sheet {g['wall_thickness_m'] * 1e3:.2f} mm",
        f"water-fill volume (upright, to the rim): {summary['water_fill_volume_dm3']:.4f} dm^3",
        f"sheet volume {summary['sheet_volume_m3'] * 1e6:.3f} cm^3 (mesh {summary['sheet_volume_mesh_m3'] * 1e6:.3f}), "
        f"mass {summary['mass_kg'] * 1e3:.1f} g at {summary['density_kg_per_m3']:g} kg/m^3",
        f"centre of mass (bucket frame) ({com[0] * 1e3:.2f}, {com[1] * 1e3:.2f}, {com[2] * 1e3:.2f}) mm; "
        f"mount {summary['mount_height_m'] * 1e3:.2f} mm above the bottom",
        "inertia about the centre of mass [kg m^2]: Ixx {:.4e}, Iyy {:.4e}, Izz {:.4e}, Ixz {:.4e}".format(
            summary["inertia_com_kg_m2"][0][0], summary["inertia_com_kg_m2"][1][1],
            summary["inertia_com_kg_m2"][2][2], summary["inertia_com_kg_m2"][0][2]),
        f"mesh: {summary['triangles']} triangles, {summary['vertices']} vertices",
        f"frame: {summary['frame']}",
    ]
    if "stl" in summary:
        lines.append(f"STL written to {summary['stl']}")
    return "\n".join(lines)


def plot_bucket(g: BucketGeometry | None = None, path="bucket.png") -> str:
    """PNG: the cross-section (inner and outer skin, rim, centre of mass, mount) and a 3D view."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    g = g or BucketGeometry()
    z0 = g.resolved_mount_height()
    inner = _skin_points(g, outer=False, arc_segments=64, element=1e9)
    outer = _skin_points(g, outer=True, arc_segments=64, element=1e9)
    mp = bucket_mass_properties(g)
    mesh = bucket_mesh(g)
    fig = plt.figure(figsize=(11, 5))
    ax = fig.add_subplot(1, 2, 1)
    ax.plot(inner[:, 0] * 1e3, (inner[:, 1] - z0) * 1e3, "b-", label="inner skin")
    ax.plot(outer[:, 0] * 1e3, (outer[:, 1] - z0) * 1e3, "k-", label="outer skin")
    ax.plot([0, g.projection_m * 1e3], [(g.height_m - z0) * 1e3] * 2, "c--", label="rim = water level")
    ax.plot(mp.centre_of_mass[0] * 1e3, mp.centre_of_mass[2] * 1e3, "r+", ms=12, label="centre of mass")
    ax.plot(0, 0, "ko", label="mount (frame origin)")
    ax.set_xlabel("x (projection) [mm]")
    ax.set_ylabel("z (up along the back wall) [mm]")
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(f"section: b x e1 x h = {g.width_m * 1e3:g} x {g.projection_m * 1e3:g} x {g.height_m * 1e3:g} mm, "
                 f"{g.front_angle_deg:g} deg, R {g.bottom_radius_m * 1e3:g} mm", fontsize=9)
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    tris = mesh.vertices[mesh.triangles] * 1e3
    ax3.add_collection3d(Poly3DCollection(tris, facecolor="lightsteelblue", edgecolor="k", linewidths=0.1,
                                          alpha=0.9))
    lo, hi = mesh.bounds()
    c, span = 0.5 * (lo + hi) * 1e3, float(np.max(hi - lo)) * 1e3
    for setter, ci in zip((ax3.set_xlim, ax3.set_ylim, ax3.set_zlim), c):
        setter(ci - span / 2, ci + span / 2)
    ax3.set_xlabel("x [mm]")
    ax3.set_ylabel("y [mm]")
    ax3.set_zlabel("z [mm]")
    ax3.view_init(elev=40, azim=-50)
    ax3.set_title(f"mesh: {mesh.triangle_count} triangles; water fill {water_fill_volume(g) * 1e3:.3f} dm^3, "
                  f"{mp.mass * 1e3:.0f} g", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return str(path)
