"""Analytic walls: infinite planes, finite rectangles, axis-aligned boxes, inner and outer cylinders.

Each wall has a material and an optional prescribed motion: a constant translation velocity inside a
time window, and for cylinders a spin about their own axis, for planes a spin about their normal through
their point (a turntable; the surface moves, the shape does not), and for planes and rectangles a
surface velocity in their plane (a conveyor belt: the surface moves, the shape does not).
The kernels see walls as flat arrays (`WallArrays`); `wall_contact_geometry` gives the closest point
of one wall to a sphere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange

WALL_PLANE = 0        # infinite, acts on the side its normal points to
WALL_RECTANGLE = 1    # finite plate, both sides, edges and corners included
WALL_CYLINDER_IN = 2  # particles inside the cylinder
WALL_CYLINDER_OUT = 3 # particles outside the cylinder

# Columns of the geometry rows.
G_POINT = 0   # 0:3 point on the wall / centre / axis point [m]
G_NORMAL = 3  # 3:6 unit normal (plane, rectangle) or unit axis (cylinder)
G_U = 6       # 6:9 unit in-plane axis u of a rectangle
G_HALF_U = 9  # half length along u [m]
G_HALF_V = 10 # half length along v = n x u [m]
G_RADIUS = 11 # cylinder radius [m]
G_AXIAL_MIN = 12  # cylinder extent along its axis from the axis point [m]
G_AXIAL_MAX = 13
GEOM_COLUMNS = 14


def _unit(v, what: str) -> np.ndarray:
    v = np.asarray(v, dtype=float).reshape(3)
    norm = float(np.linalg.norm(v))
    if not np.all(np.isfinite(v)) or norm == 0.0:
        raise ValueError(f"{what} = {v.tolist()} is invalid; allowed: a finite non-zero 3-vector")
    return v / norm


@dataclass
class WallMotion:
    """Constant translation `velocity` [m/s] between `start` and `end` [s]; `angular_velocity`
    [rad/s] about the wall's own axis (cylinders) or normal through its point (planes);
    `surface_velocity` [m/s]: the velocity of the surface of a plane or rectangle in its own plane
    while the wall stays where it is (a conveyor belt), in the same time window."""

    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angular_velocity: float = 0.0
    start: float = 0.0
    end: float = math.inf
    surface_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def displacement(self, t: float) -> np.ndarray:
        """Displacement [m] from the initial position at time t [s]."""
        moving = max(0.0, min(t, self.end) - self.start)
        return np.asarray(self.velocity, float) * moving

    def current_velocity(self, t: float) -> np.ndarray:
        """Velocity [m/s] of the wall's surface points at time t [s] from the translation and the
        surface velocity (the spin comes on top)."""
        if not self.start <= t < self.end:
            return np.zeros(3)
        return np.asarray(self.velocity, float) + np.asarray(self.surface_velocity, float)

    def is_moving(self) -> bool:
        """Whether the motion changes anything (position, spin or surface velocity)."""
        return bool(np.any(np.asarray(self.velocity, float) != 0.0) or self.angular_velocity != 0.0
                    or np.any(np.asarray(self.surface_velocity, float) != 0.0))


@dataclass
class WallPlane:
    """Infinite plane through `point` [m]; particles live on the side `normal` points to."""

    point: tuple[float, float, float]
    normal: tuple[float, float, float]
    material: str
    motion: WallMotion = field(default_factory=WallMotion)
    name: str = "plane"


@dataclass
class WallRectangle:
    """Finite rectangular plate: `center` [m], `normal`, in-plane axis `u_axis`, lengths `size_u`,
    `size_v` [m] along u and v = normal x u. Acts on both sides and at its edges."""

    center: tuple[float, float, float]
    normal: tuple[float, float, float]
    u_axis: tuple[float, float, float]
    size_u: float
    size_v: float
    material: str
    motion: WallMotion = field(default_factory=WallMotion)
    name: str = "rectangle"


@dataclass
class WallBox:
    """Axis-aligned box container [m] (particles inside); six inward-facing planes."""

    min_corner: tuple[float, float, float]
    max_corner: tuple[float, float, float]
    material: str
    open_top: bool = False
    motion: WallMotion = field(default_factory=WallMotion)
    name: str = "box"


@dataclass
class WallCylinder:
    """Cylinder about the axis through `point` [m] along `axis`, `radius` [m]; `side` "inner"
    (particles inside) or "outer" (particles outside); extent along the axis from `axial_min` to
    `axial_max` [m] measured from `point` (infinite by default)."""

    point: tuple[float, float, float]
    axis: tuple[float, float, float]
    radius: float
    material: str
    side: str = "inner"
    axial_min: float = -math.inf
    axial_max: float = math.inf
    motion: WallMotion = field(default_factory=WallMotion)
    name: str = "cylinder"


Wall = WallPlane | WallRectangle | WallBox | WallCylinder


@dataclass
class WallArrays:
    """Walls as the kernels see them; one row per primitive (a box gives six)."""

    kind: np.ndarray       # [W] int32
    geometry0: np.ndarray  # [W, GEOM_COLUMNS] at t = 0
    geometry: np.ndarray   # [W, GEOM_COLUMNS] now
    motion: np.ndarray     # [W, 6] translation velocity [m/s], angular velocity vector [rad/s] now
    material: np.ndarray   # [W] int32
    motions: list[WallMotion]
    names: list[str]

    @property
    def count(self) -> int:
        """Number of wall primitives."""
        return len(self.kind)

    def moving(self) -> list[int]:
        """Rows of the walls with a motion (translation or spin); the others never change."""
        return [k for k, m in enumerate(self.motions) if m.is_moving()]

    def translating(self) -> np.ndarray:
        """Per row, 1 where the wall's position changes with time (a translation), else 0 [W] uint8."""
        return np.array([np.any(np.asarray(m.velocity, float) != 0.0) for m in self.motions], np.uint8)

    def update(self, t: float) -> None:
        """Move the walls to time t [s] (walls without a motion keep their rows as built)."""
        moving = self.__dict__.get("_moving_rows")
        if moving is None:  # motions are fixed when the arrays are built
            moving = self._moving_rows = self.moving()
        for k in moving:
            m = self.motions[k]
            self.geometry[k, G_POINT:G_POINT + 3] = self.geometry0[k, G_POINT:G_POINT + 3] + m.displacement(t)
            self.motion[k, 0:3] = m.current_velocity(t)
            spin = m.angular_velocity if m.start <= t < m.end else 0.0
            self.motion[k, 3:6] = spin * self.geometry0[k, G_NORMAL:G_NORMAL + 3]


def _check_surface_velocity(w: Wall) -> None:
    """A surface velocity only on planes and rectangles, and in their plane (1e-9 relative)."""
    sv = np.asarray(w.motion.surface_velocity, float).reshape(3)
    if not np.all(np.isfinite(sv)):
        raise ValueError(f"wall '{w.name}': motion.surface_velocity = {sv.tolist()} is invalid; allowed: finite")
    if not np.any(sv != 0.0):
        return
    if not isinstance(w, (WallPlane, WallRectangle)):
        raise ValueError(f"wall '{w.name}': motion.surface_velocity = {sv.tolist()} is invalid for a "
                         f"{type(w).__name__}; allowed: (0, 0, 0) (only planes and rectangles have one; a "
                         "cylinder's surface moves with angular_velocity)")
    n = _unit(w.normal, f"wall '{w.name}': normal")
    if abs(float(sv @ n)) > 1e-9 * float(np.linalg.norm(sv)):
        raise ValueError(f"wall '{w.name}': motion.surface_velocity = {sv.tolist()} has a component "
                         f"{float(sv @ n):.6g} m/s along the normal; allowed: a velocity in the wall's plane")


def build_wall_arrays(walls: list[Wall], material_index) -> WallArrays:
    """Flatten wall descriptions; `material_index(name)` maps a material name to its index."""
    kinds, rows, mats, motions, names = [], [], [], [], []

    def add(kind: int, row: np.ndarray, wall: Wall, name: str) -> None:
        kinds.append(kind)
        rows.append(row)
        mats.append(material_index(wall.material))
        motions.append(wall.motion)
        names.append(name)

    for w in walls:
        if not isinstance(w, (WallCylinder, WallPlane)) and w.motion.angular_velocity != 0.0:
            raise ValueError(f"wall '{w.name}': motion.angular_velocity = {w.motion.angular_velocity} is "
                             "invalid; allowed: 0 (only cylinders and planes spin)")
        _check_surface_velocity(w)
        row = np.zeros(GEOM_COLUMNS)
        if isinstance(w, WallPlane):
            row[G_POINT:G_POINT + 3] = w.point
            row[G_NORMAL:G_NORMAL + 3] = _unit(w.normal, f"wall '{w.name}': normal")
            add(WALL_PLANE, row, w, w.name)
        elif isinstance(w, WallRectangle):
            n = _unit(w.normal, f"wall '{w.name}': normal")
            u = _unit(w.u_axis, f"wall '{w.name}': u_axis")
            u = u - np.dot(u, n) * n
            if np.linalg.norm(u) < 1e-9:
                raise ValueError(f"wall '{w.name}': u_axis = {list(w.u_axis)} is parallel to the normal; "
                                 "allowed: a direction in the plate")
            for label, size in (("size_u", w.size_u), ("size_v", w.size_v)):
                if not size > 0:
                    raise ValueError(f"wall '{w.name}': {label} = {size} is invalid; allowed: > 0 m")
            row[G_POINT:G_POINT + 3] = w.center
            row[G_NORMAL:G_NORMAL + 3] = n
            row[G_U:G_U + 3] = u / np.linalg.norm(u)
            row[G_HALF_U] = 0.5 * w.size_u
            row[G_HALF_V] = 0.5 * w.size_v
            add(WALL_RECTANGLE, row, w, w.name)
        elif isinstance(w, WallBox):
            lo = np.asarray(w.min_corner, float)
            hi = np.asarray(w.max_corner, float)
            if np.any(hi <= lo):
                raise ValueError(f"wall '{w.name}': max_corner = {list(w.max_corner)} is invalid; allowed: "
                                 f"every coordinate > min_corner {list(w.min_corner)}")
            for axis in range(3):
                for sign, corner, label in ((1.0, lo, "min"), (-1.0, hi, "max")):
                    if w.open_top and axis == 2 and sign < 0:
                        continue
                    r = np.zeros(GEOM_COLUMNS)
                    r[G_POINT:G_POINT + 3] = corner
                    r[G_NORMAL + axis] = sign
                    add(WALL_PLANE, r, w, f"{w.name}.{'xyz'[axis]}{label}")
        elif isinstance(w, WallCylinder):
            if w.side not in ("inner", "outer"):
                raise ValueError(f"wall '{w.name}': side = {w.side!r} is invalid; allowed: inner, outer")
            if not w.radius > 0:
                raise ValueError(f"wall '{w.name}': radius = {w.radius} is invalid; allowed: > 0 m")
            if not w.axial_max > w.axial_min:
                raise ValueError(f"wall '{w.name}': axial_max = {w.axial_max} is invalid; allowed: > axial_min")
            row[G_POINT:G_POINT + 3] = w.point
            row[G_NORMAL:G_NORMAL + 3] = _unit(w.axis, f"wall '{w.name}': axis")
            row[G_RADIUS] = w.radius
            row[G_AXIAL_MIN] = w.axial_min
            row[G_AXIAL_MAX] = w.axial_max
            add(WALL_CYLINDER_IN if w.side == "inner" else WALL_CYLINDER_OUT, row, w, w.name)
        else:
            raise TypeError(f"unknown wall type {type(w).__name__}")
    geometry0 = np.array(rows, dtype=float).reshape(-1, GEOM_COLUMNS)
    arrays = WallArrays(kind=np.array(kinds, dtype=np.int32), geometry0=geometry0, geometry=geometry0.copy(),
                        motion=np.zeros((len(kinds), 6)), material=np.array(mats, dtype=np.int32),
                        motions=motions, names=names)
    arrays.update(0.0)
    return arrays


MAX_FILTERED_WALLS = 31  # walls beyond this many are tested every step (the near-wall mask is an int32)


@njit(cache=True, parallel=True)
def near_wall_masks(x, radius, kind, geometry, translating, skin, out):
    """Per particle a bit mask of the walls it may touch before the next neighbour rebuild (a
    particle moves less than skin/2 meanwhile): bit k is set for a fixed plane k within
    radius + skin of x (on either side), and for every other wall (rectangles, cylinders and
    translating walls are tested every step)."""
    n_walls = kind.shape[0]
    for i in prange(x.shape[0]):
        mask = np.int32(0)
        reach = radius[i] + skin
        for k in range(min(n_walls, MAX_FILTERED_WALLS)):
            if kind[k] == WALL_PLANE and not translating[k]:
                d = ((x[i, 0] - geometry[k, 0]) * geometry[k, G_NORMAL]
                     + (x[i, 1] - geometry[k, 1]) * geometry[k, G_NORMAL + 1]
                     + (x[i, 2] - geometry[k, 2]) * geometry[k, G_NORMAL + 2])
                if abs(d) > reach:
                    continue
            mask |= np.int32(1) << np.int32(k)
        out[i] = mask


@njit(cache=True, inline="always", error_model="numpy")
def wall_contact_geometry(kind, geometry, k, x0, x1, x2, radius):
    """Closest point of wall row k of `geometry` to a sphere at x of `radius` [m].

    Returns (overlap [m], nx, ny, nz) with n the unit normal from the wall towards the sphere;
    overlap <= 0 means no contact.
    """
    if kind == WALL_PLANE:
        nx, ny, nz = geometry[k, G_NORMAL], geometry[k, G_NORMAL + 1], geometry[k, G_NORMAL + 2]
        d = (x0 - geometry[k, 0]) * nx + (x1 - geometry[k, 1]) * ny + (x2 - geometry[k, 2]) * nz
        if d < -radius:  # passed through: no longer this wall's
            return -1.0, nx, ny, nz
        return radius - d, nx, ny, nz
    if kind == WALL_RECTANGLE:
        nx, ny, nz = geometry[k, G_NORMAL], geometry[k, G_NORMAL + 1], geometry[k, G_NORMAL + 2]
        ux, uy, uz = geometry[k, G_U], geometry[k, G_U + 1], geometry[k, G_U + 2]
        vx = ny * uz - nz * uy
        vy = nz * ux - nx * uz
        vz = nx * uy - ny * ux
        qx, qy, qz = x0 - geometry[k, 0], x1 - geometry[k, 1], x2 - geometry[k, 2]
        su = qx * ux + qy * uy + qz * uz
        sv = qx * vx + qy * vy + qz * vz
        sn = qx * nx + qy * ny + qz * nz
        su = min(max(su, -geometry[k, G_HALF_U]), geometry[k, G_HALF_U])
        sv = min(max(sv, -geometry[k, G_HALF_V]), geometry[k, G_HALF_V])
        dx = x0 - (geometry[k, 0] + su * ux + sv * vx)
        dy = x1 - (geometry[k, 1] + su * uy + sv * vy)
        dz = x2 - (geometry[k, 2] + su * uz + sv * vz)
        d = math.sqrt(dx * dx + dy * dy + dz * dz)
        if d >= radius:
            return radius - d, nx, ny, nz
        if d > 1e-12 * radius:
            return radius - d, dx / d, dy / d, dz / d
        s = 1.0 if sn >= 0.0 else -1.0
        return radius, s * nx, s * ny, s * nz
    # Cylinders.
    ax, ay, az = geometry[k, G_NORMAL], geometry[k, G_NORMAL + 1], geometry[k, G_NORMAL + 2]
    qx, qy, qz = x0 - geometry[k, 0], x1 - geometry[k, 1], x2 - geometry[k, 2]
    s = qx * ax + qy * ay + qz * az
    if s < geometry[k, G_AXIAL_MIN] or s > geometry[k, G_AXIAL_MAX]:
        return -1.0, ax, ay, az
    rx, ry, rz = qx - s * ax, qy - s * ay, qz - s * az
    rho = math.sqrt(rx * rx + ry * ry + rz * rz)
    if rho <= 1e-12 * radius:
        return -1.0, ax, ay, az
    if kind == WALL_CYLINDER_IN:
        d = geometry[k, G_RADIUS] - rho
        if d < -radius:
            return -1.0, ax, ay, az
        return radius - d, -rx / rho, -ry / rho, -rz / rho
    d = rho - geometry[k, G_RADIUS]
    if d < -radius:
        return -1.0, ax, ay, az
    return radius - d, rx / rho, ry / rho, rz / rho
