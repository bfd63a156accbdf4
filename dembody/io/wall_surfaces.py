"""Analytic walls as triangle surfaces for ParaView: every wall of a case in its position at a time.

Planes are clipped to the domain box (the part a particle can touch), boxes give their faces
(five with an open top), rectangles two triangles, cylinders a ring of quads over their axial extent
(clipped to the domain where it is infinite), turned by their spin angle so the vertices move with
the surface. Translations are those of `WallMotion.displacement`; a spinning plane keeps its shape
(only its surface moves), so its polygon does not turn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dembody.engine.walls import Wall, WallBox, WallCylinder, WallPlane, WallRectangle

CYLINDER_SEGMENTS = 64  # facets around a cylinder


@dataclass
class WallSurfaces:
    """Triangles of all walls: `points` [P, 3] (m), `triangles` [T, 3] rows of `points`, per triangle
    `wall_id` [T] (index of the wall in the case's `walls` list) and `material` [T] (material index);
    `names` [W] the walls' names by wall_id."""

    points: np.ndarray
    triangles: np.ndarray
    wall_id: np.ndarray
    material: np.ndarray
    names: list[str]


def _basis(normal) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit normal n and two unit vectors e1, e2 with (e1, e2, n) right-handed."""
    n = np.asarray(normal, float)
    n = n / np.linalg.norm(n)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(n, helper)
    e1 /= np.linalg.norm(e1)
    return n, e1, np.cross(n, e1)


def plane_polygon_in_box(point, normal, lower, upper) -> np.ndarray:
    """Corners [k, 3] (m) of the polygon where the plane through `point` with `normal` cuts the box
    (lower, upper), in order around it; empty (0, 3) when the plane misses the box."""
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    n, e1, e2 = _basis(normal)
    p0 = np.asarray(point, float)
    corners = np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]]
                        for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    dist = (corners - p0) @ n
    found = []
    for a in range(8):
        for b in range(a + 1, 8):
            if bin(a ^ b).count("1") != 1:  # the 12 edges join corners differing in one coordinate
                continue
            da, db = dist[a], dist[b]
            if da == 0.0:
                found.append(corners[a])
            if (da < 0.0 < db) or (db < 0.0 < da):
                found.append(corners[a] + da / (da - db) * (corners[b] - corners[a]))
            if db == 0.0:
                found.append(corners[b])
    if len(found) < 3:
        return np.zeros((0, 3))
    pts = np.unique(np.round(np.array(found), 12), axis=0)
    if len(pts) < 3:
        return np.zeros((0, 3))
    c = pts.mean(axis=0)
    angle = np.arctan2((pts - c) @ e2, (pts - c) @ e1)
    return pts[np.argsort(angle, kind="stable")]


def _axial_range(point, axis, lower, upper, axial_min: float, axial_max: float) -> tuple[float, float]:
    """Extent [m] along the axis from `point`: the wall's, clipped to the domain box's projection."""
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    corners = np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]]
                        for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    s = (corners - np.asarray(point, float)) @ np.asarray(axis, float)
    return max(axial_min, float(s.min())), min(axial_max, float(s.max()))


def wall_surfaces(walls: list[Wall], material_index, domain, time: float) -> WallSurfaces:
    """Triangulated surfaces of `walls` at `time` [s]; `material_index(name)` gives a material's
    index, `domain` is (lower, upper) [m] (planes and infinite cylinders are clipped to it)."""
    lower, upper = domain
    points: list[np.ndarray] = []
    tris: list[np.ndarray] = []
    wall_ids: list[int] = []
    mats: list[int] = []

    def add(poly_points: np.ndarray, poly_tris: np.ndarray, wall_id: int, material: int) -> None:
        first = sum(len(p) for p in points)
        points.append(poly_points)
        tris.append(poly_tris + first)
        wall_ids.extend([wall_id] * len(poly_tris))
        mats.extend([material] * len(poly_tris))

    def fan(corners: np.ndarray) -> np.ndarray:
        return np.array([[0, k, k + 1] for k in range(1, len(corners) - 1)], np.int64).reshape(-1, 3)

    for wall_id, w in enumerate(walls):
        material = material_index(w.material)
        shift = w.motion.displacement(time)
        if isinstance(w, WallPlane):
            poly = plane_polygon_in_box(np.asarray(w.point, float) + shift, w.normal, lower, upper)
            if len(poly) >= 3:
                add(poly, fan(poly), wall_id, material)
        elif isinstance(w, WallRectangle):
            n = np.asarray(w.normal, float) / np.linalg.norm(w.normal)
            u = np.asarray(w.u_axis, float)
            u = u - np.dot(u, n) * n
            u /= np.linalg.norm(u)
            v = np.cross(n, u)
            c = np.asarray(w.center, float) + shift
            hu, hv = 0.5 * w.size_u, 0.5 * w.size_v
            corners = np.array([c - hu * u - hv * v, c + hu * u - hv * v, c + hu * u + hv * v, c - hu * u + hv * v])
            add(corners, fan(corners), wall_id, material)
        elif isinstance(w, WallBox):
            lo = np.asarray(w.min_corner, float) + shift
            hi = np.asarray(w.max_corner, float) + shift
            for axis in range(3):
                for side, value in (("min", lo[axis]), ("max", hi[axis])):
                    if w.open_top and axis == 2 and side == "max":
                        continue
                    a, b = [k for k in range(3) if k != axis]
                    corners = np.zeros((4, 3))
                    corners[:, axis] = value
                    corners[:, a] = [lo[a], hi[a], hi[a], lo[a]]
                    corners[:, b] = [lo[b], lo[b], hi[b], hi[b]]
                    add(corners, fan(corners), wall_id, material)
        elif isinstance(w, WallCylinder):
            p = np.asarray(w.point, float) + shift
            axis, e1, e2 = _basis(w.axis)
            s_lo, s_hi = _axial_range(p, axis, lower, upper, w.axial_min, w.axial_max)
            if not s_hi > s_lo:
                continue
            m = w.motion
            spin = m.angular_velocity * max(0.0, min(time, m.end) - m.start)  # rad turned by the frame time
            phi = spin + np.linspace(0.0, 2.0 * math.pi, CYLINDER_SEGMENTS, endpoint=False)
            ring = w.radius * (np.outer(np.cos(phi), e1) + np.outer(np.sin(phi), e2))
            pts = np.vstack([p + s_lo * axis + ring, p + s_hi * axis + ring])
            k = np.arange(CYLINDER_SEGMENTS)
            k1 = (k + 1) % CYLINDER_SEGMENTS
            quads = np.vstack([np.c_[k, k1, k1 + CYLINDER_SEGMENTS], np.c_[k, k1 + CYLINDER_SEGMENTS,
                                                                           k + CYLINDER_SEGMENTS]])
            add(pts, quads.astype(np.int64), wall_id, material)
        else:
            raise TypeError(f"unknown wall type {type(w).__name__}")
    return WallSurfaces(points=np.vstack(points) if points else np.zeros((0, 3)),
                        triangles=np.vstack(tris) if tris else np.zeros((0, 3), np.int64),
                        wall_id=np.array(wall_ids, np.int32), material=np.array(mats, np.int32),
                        names=[w.name for w in walls])
