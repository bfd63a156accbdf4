"""Vectorised re-posing of body triangles (the array door `Simulation.set_body_states`) and the
body states of prescribed motions.

One compiled loop over all triangles of the bodies that moved: world = R_b local + x_b. Serial on
purpose: 45,568 triangles (89 buckets) take about 0.9 ms on one thread here, and on this shared
2-core machine a parallel loop cost 20 ms per call when the other core was busy.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dembody.geometry.rotation import matrix_row_to_quaternion, quaternion_row_to_matrix


@numba.njit(cache=True)
def pose_triangles(tri_local, tri_body, moved, rotation, position, out):
    """out[t] = rotation[b] @ tri_local[t] + position[b] for every triangle t of a moved body b.

    tri_local, out [T, 3, 3] (m); tri_body [T] body index; moved [B] bool; rotation [B, 3, 3]
    body-to-world; position [B, 3] (m)."""
    for t in range(tri_local.shape[0]):
        b = tri_body[t]
        if not moved[b]:
            continue
        for k in range(3):
            x, y, z = tri_local[t, k, 0], tri_local[t, k, 1], tri_local[t, k, 2]
            for i in range(3):
                out[t, k, i] = rotation[b, i, 0] * x + rotation[b, i, 1] * y + rotation[b, i, 2] * z + position[b, i]


def warm_up() -> None:
    """Compile (or load) the kernel on a tiny input."""
    tri = np.zeros((1, 3, 3))
    pose_triangles(tri, np.zeros(1, np.int64), np.ones(1, np.bool_), np.eye(3)[None], np.zeros((1, 3)), tri.copy())


@numba.njit(cache=True)
def triangles_near_box(tri, lo, hi):
    """Mask [T] of the triangles whose bounding box overlaps the box lo ... hi (m)."""
    out = np.zeros(tri.shape[0], np.bool_)
    for t in range(tri.shape[0]):
        inside = True
        for a in range(3):
            t_lo = min(tri[t, 0, a], tri[t, 1, a], tri[t, 2, a])
            t_hi = max(tri[t, 0, a], tri[t, 1, a], tri[t, 2, a])
            if t_hi < lo[a] or t_lo > hi[a]:
                inside = False
                break
        out[t] = inside
    return out


@numba.njit(cache=True)
def centre_box_and_largest_radius(x, radius):
    """(lo [3], hi [3], largest radius) of the particle centres x [N, 3] (m) and radii [N] (m) in one
    pass: the triangle grid needs them every step a mesh moves, and numpy's three reductions along
    the long axis cost about 1 ms at 20,000 particles. N > 0."""
    lo = x[0].copy()
    hi = x[0].copy()
    r_max = radius[0]
    for i in range(1, x.shape[0]):
        for a in range(3):
            if x[i, a] < lo[a]:
                lo[a] = x[i, a]
            elif x[i, a] > hi[a]:
                hi[a] = x[i, a]
        if radius[i] > r_max:
            r_max = radius[i]
    return lo, hi, r_max


@numba.njit(cache=True)
def motion_states(r, d, omega, d_dot, x0, r0, position, quaternion, velocity, rotation):
    """States of n bodies moved by their motions' transforms y = R x + d (`Motion.transform`) from
    their initial poses (origin x0 [n, 3] m, orientation r0 [n, 3, 3]): position = R x0 + d [m],
    velocity = omega x (position - d) + d_dot [m/s], quaternion [n, 4] of R r0 (w >= 0, unit) and
    rotation [n, 3, 3] its matrix, as `Simulation.set_body_states` makes it. Returns False if any
    value is not finite."""
    finite = True
    m = np.empty((1, 3, 3))
    for b in range(r.shape[0]):
        for i in range(3):
            position[b, i] = r[b, i, 0] * x0[b, 0] + r[b, i, 1] * x0[b, 1] + r[b, i, 2] * x0[b, 2] + d[b, i]
        ox, oy, oz = position[b, 0] - d[b, 0], position[b, 1] - d[b, 1], position[b, 2] - d[b, 2]
        velocity[b, 0] = omega[b, 1] * oz - omega[b, 2] * oy + d_dot[b, 0]
        velocity[b, 1] = omega[b, 2] * ox - omega[b, 0] * oz + d_dot[b, 1]
        velocity[b, 2] = omega[b, 0] * oy - omega[b, 1] * ox + d_dot[b, 2]
        for i in range(3):
            for j in range(3):
                m[0, i, j] = r[b, i, 0] * r0[b, 0, j] + r[b, i, 1] * r0[b, 1, j] + r[b, i, 2] * r0[b, 2, j]
        matrix_row_to_quaternion(m, 0, quaternion[b:b + 1])
        quaternion_row_to_matrix(quaternion, b, rotation)
        for i in range(3):
            finite = finite and math.isfinite(position[b, i]) and math.isfinite(velocity[b, i])
            finite = finite and math.isfinite(omega[b, i])
        finite = finite and math.isfinite(quaternion[b, 0])
    return finite
