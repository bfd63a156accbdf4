"""Particle-triangle contacts of the meshes carried by rigid bodies.

Broad phase: a uniform grid of triangles in world coordinates (rebuilt when a body moves); each
particle looks up the cells its sphere overlaps, so the cost grows with the contacts rather than with
particles x triangles. Narrow phase: the closest point on each candidate triangle, classified as face,
edge or vertex. A sphere touching the shared edge or vertex of neighbouring triangles is counted once:
face contacts are kept; an edge or vertex contact is dropped when it belongs to a triangle already in
face contact, repeats a feature already kept, or points (within `SAME_SURFACE_ANGLE`) along a contact
already kept - so a sphere on a triangulated plane feels what it feels on one plane.

Contact history lives in a few slots per particle, matched from step to step by body and normal
direction, so it is kept while a contact slides from one triangle to its neighbour.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import njit, prange

from dembody.engine.balance import BALANCE_BLOCK, spread_stride
from dembody.engine.kernels import add_surface_contact
from dembody.physics.contact import HISTORY_SLOTS, surface_contact

# Starting capacities of a simulation; each grows (doubling) when a load evaluation needs more
# (`Simulation.compute_forces`). The compiled code reads the capacities from the array shapes.
MESH_SLOTS = 6            # mesh contacts one particle holds at once (MeshContactState.slots)
MAX_CANDIDATES = 512      # distinct triangles one particle tests in a step (mesh_scratch)
SAME_SURFACE_ANGLE = math.radians(20.0)
SLOT_MATCH_COS = math.cos(math.radians(45.0))
MAX_GRID_CELLS = 4_000_000

FACE = 0
EDGE = 1
VERTEX = 2


class MeshContactState:
    """Per-particle mesh-contact slots (permuted with the particles): `capacity` rows (particles)
    of `slots` slots each (contacts one particle holds at once; `grow_slots` adds more)."""

    def __init__(self, capacity: int, enabled: bool = True, slots: int = MESH_SLOTS) -> None:
        # Without bodies nothing uses the slots: they stay empty (no memory) and do not grow.
        self.enabled = bool(enabled)
        if int(slots) < 1:
            raise ValueError(f"MeshContactState: slots = {slots}; allowed: an integer >= 1")
        capacity = capacity if self.enabled else 0
        slots = int(slots)
        self.body = -np.ones((capacity, slots), np.int64)
        self.normal = np.zeros((capacity, slots, 3))
        self.history = np.zeros((capacity, slots, HISTORY_SLOTS))
        self.force = np.zeros((capacity, slots, 3))
        self.point = np.zeros((capacity, slots, 3))
        # Rolling-resistance torque [N m] on the particle: the body takes it back (angular momentum).
        self.rolling = np.zeros((capacity, slots, 3))

    @property
    def slots(self) -> int:
        """Contacts one particle can hold at once (the second dimension of the slot arrays)."""
        return self.body.shape[1]

    def grow_slots(self, slots: int) -> None:
        """At least `slots` slots per particle; the slots held keep their place (the new ones are
        empty, body -1), so contacts, histories and body loads are those of the smaller arrays."""
        if slots <= self.slots:
            return
        for name, arr in self.arrays().items():
            grown = np.full((arr.shape[0], slots) + arr.shape[2:], -1 if name == "body" else 0, arr.dtype)
            grown[:, : arr.shape[1]] = arr
            setattr(self, name, grown)

    def arrays(self) -> dict[str, np.ndarray]:
        """The slot arrays by name."""
        return {"body": self.body, "normal": self.normal, "history": self.history, "force": self.force,
                "point": self.point, "rolling": self.rolling}

    def grow(self, capacity: int) -> None:
        """Make room for `capacity` particles."""
        if not self.enabled:
            return
        for name, arr in self.arrays().items():
            if arr.shape[0] < capacity:
                grown = np.full((capacity,) + arr.shape[1:], -1 if name == "body" else 0, arr.dtype)
                grown[: arr.shape[0]] = arr
                setattr(self, name, grown)

    def permute(self, order: np.ndarray) -> None:
        """Reorder the first len(order) rows as `order`. Only the rows holding a contact (a slot with
        body >= 0) carry their normals, histories, forces and points along; the others keep
        whatever their new row held, which nothing reads (a slot counts only through its body)."""
        if not self.enabled:
            return
        _permute_slots(np.ascontiguousarray(order, np.int64), self.body, self.normal, self.history,
                       self.force, self.point, self.rolling)


@njit(cache=True, parallel=True)
def _permute_slots(order, body, normal, history, force, point, rolling):
    """MeshContactState.permute: rows k < len(order) take row order[k]; see there."""
    k_rows = order.shape[0]
    slots = body.shape[1]
    new_body = np.empty((k_rows, slots), body.dtype)
    active = np.zeros(k_rows, np.uint8)
    for k in prange(k_rows):
        o = order[k]
        for s in range(slots):
            new_body[k, s] = body[o, s]
            if body[o, s] >= 0:
                active[k] = 1
    rows = np.flatnonzero(active)
    m = rows.shape[0]
    n_tmp = np.empty((m,) + normal.shape[1:])
    h_tmp = np.empty((m,) + history.shape[1:])
    f_tmp = np.empty((m,) + force.shape[1:])
    p_tmp = np.empty((m,) + point.shape[1:])
    r_tmp = np.empty((m,) + rolling.shape[1:])
    for q in prange(m):
        o = order[rows[q]]
        n_tmp[q] = normal[o]
        h_tmp[q] = history[o]
        f_tmp[q] = force[o]
        p_tmp[q] = point[o]
        r_tmp[q] = rolling[o]
    for k in prange(k_rows):
        for s in range(slots):
            body[k, s] = new_body[k, s]
    for q in prange(m):
        k = rows[q]
        normal[k] = n_tmp[q]
        history[k] = h_tmp[q]
        force[k] = f_tmp[q]
        point[k] = p_tmp[q]
        rolling[k] = r_tmp[q]


@njit(cache=True, inline="always")
def _edge_projections(px, py, pz, tri, k, i, abx, aby, abz, acx, acy, acz):
    """(AB . (p - V_i), AC . (p - V_i)) [m^2]: p [m] against the edges AB, AC [m] of triangle tri[k]
    seen from its vertex i (the sums of Ericson's closest-point regions)."""
    qx, qy, qz = px - tri[k, i, 0], py - tri[k, i, 1], pz - tri[k, i, 2]
    return abx * qx + aby * qy + abz * qz, acx * qx + acy * qy + acz * qz


@njit(cache=True, inline="always")
def closest_point_on_triangle(px, py, pz, tri, k):
    """Closest point of triangle tri[k] [3, 3] to p and its feature: (cx, cy, cz, kind, local index),
    kind FACE / EDGE (0: v0-v1, 1: v1-v2, 2: v2-v0) / VERTEX (0, 1, 2). Barycentric regions as in
    Ericson, Real-Time Collision Detection, 5.1.5."""
    ax, ay, az = tri[k, 0, 0], tri[k, 0, 1], tri[k, 0, 2]
    abx, aby, abz = tri[k, 1, 0] - ax, tri[k, 1, 1] - ay, tri[k, 1, 2] - az
    acx, acy, acz = tri[k, 2, 0] - ax, tri[k, 2, 1] - ay, tri[k, 2, 2] - az
    d1, d2 = _edge_projections(px, py, pz, tri, k, 0, abx, aby, abz, acx, acy, acz)
    if d1 <= 0.0 and d2 <= 0.0:
        return ax, ay, az, VERTEX, 0
    d3, d4 = _edge_projections(px, py, pz, tri, k, 1, abx, aby, abz, acx, acy, acz)
    if d3 >= 0.0 and d4 <= d3:
        return tri[k, 1, 0], tri[k, 1, 1], tri[k, 1, 2], VERTEX, 1
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        return ax + v * abx, ay + v * aby, az + v * abz, EDGE, 0
    d5, d6 = _edge_projections(px, py, pz, tri, k, 2, abx, aby, abz, acx, acy, acz)
    if d6 >= 0.0 and d5 <= d6:
        return tri[k, 2, 0], tri[k, 2, 1], tri[k, 2, 2], VERTEX, 2
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        return ax + w * acx, ay + w * acy, az + w * acz, EDGE, 2
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        bx, by, bz = tri[k, 1, 0], tri[k, 1, 1], tri[k, 1, 2]
        return bx + w * (tri[k, 2, 0] - bx), by + w * (tri[k, 2, 1] - by), bz + w * (tri[k, 2, 2] - bz), EDGE, 1
    denom = 1.0 / (va + vb + vc)
    v = vb * denom
    w = vc * denom
    return ax + abx * v + acx * w, ay + aby * v + acy * w, az + abz * v + acz * w, FACE, 0


@njit(cache=True)
def triangle_bounds(tri):
    """(lo [3], hi [3]) of all vertices of tri [T, 3, 3] (m) in one pass (numpy's min and max over
    the vertex axes took 2.6 ms per step for the elevator's 45,000 moving triangles). T > 0."""
    lo = tri[0, 0].copy()
    hi = tri[0, 0].copy()
    for t in range(tri.shape[0]):
        for k in range(3):
            for a in range(3):
                v = tri[t, k, a]
                if v < lo[a]:
                    lo[a] = v
                if v > hi[a]:
                    hi[a] = v
    return lo, hi


def grid_for_triangles(tri: np.ndarray, cell_size: float) -> tuple[np.ndarray, float, np.ndarray]:
    """(origin, cell size, dims) of a grid over the triangles' bounds; cells grow beyond `cell_size`
    when the grid would exceed MAX_GRID_CELLS."""
    lo, hi = triangle_bounds(tri)
    size = cell_size
    while True:
        dims = np.maximum(1, np.floor((hi - lo) / size).astype(np.int64) + 1)
        if np.prod(dims) <= MAX_GRID_CELLS:
            return lo, size, dims
        size *= 1.26


@njit(cache=True)
def bin_triangles(tri, origin, cell_size, dims):
    """Cells of every triangle's bounding box: (cell_start [n_cells + 1], cell_triangles)."""
    n_cells = dims[0] * dims[1] * dims[2]
    counts = np.zeros(n_cells + 1, np.int64)
    lo_c = np.empty(3, np.int64)
    hi_c = np.empty(3, np.int64)
    for pass_ in range(2):
        if pass_ == 1:
            for c in range(n_cells):
                counts[c + 1] += counts[c]
            fill = counts[:-1].copy()
            items = np.empty(counts[n_cells], np.int64)
        for k in range(tri.shape[0]):
            for a in range(3):
                lo = min(tri[k, 0, a], tri[k, 1, a], tri[k, 2, a])
                hi = max(tri[k, 0, a], tri[k, 1, a], tri[k, 2, a])
                lo_c[a] = min(max(int((lo - origin[a]) / cell_size), 0), dims[a] - 1)
                hi_c[a] = min(max(int((hi - origin[a]) / cell_size), 0), dims[a] - 1)
            for cz in range(lo_c[2], hi_c[2] + 1):
                for cy in range(lo_c[1], hi_c[1] + 1):
                    for cx in range(lo_c[0], hi_c[0] + 1):
                        c = (cz * dims[1] + cy) * dims[0] + cx
                        if pass_ == 0:
                            counts[c + 1] += 1
                        else:
                            items[fill[c]] = k
                            fill[c] += 1
    return counts, items


def scratch_candidates(candidates: int, slots: int) -> int:
    """Row length of the candidate scratch: `candidates` triangles per particle, and at least room
    for the copy of `slots` old slots (body, normal, history each) that shares those rows."""
    return max(int(candidates), int(slots) * (4 + HISTORY_SLOTS))


def mesh_scratch(n_triangles: int, candidates: int = MAX_CANDIDATES) -> tuple[np.ndarray, ...]:
    """Per-thread work arrays of `mesh_forces` (integer, float, triangle visit stamps and their
    counters), sized for all possible threads; `candidates` distinct triangles one particle may test
    in a step (the rows' length, which the kernel reads as its candidate capacity)."""
    threads = numba.config.NUMBA_NUM_THREADS
    return (np.zeros((threads, 6, candidates), np.int64), np.zeros((threads, 6, candidates)),
            np.zeros((threads, max(n_triangles, 1)), np.int64), np.zeros(threads, np.int64))


@njit(cache=True, parallel=True, error_model="numpy")
def mesh_forces(x, v, w, radius, mass, inertia, material, tri, tri_body, tri_edges, tri_vertices, edge_vertices,
                tri_surface_velocity, body_material, body_position, body_velocity, body_omega, origin, cell_size, dims,
                cell_start,
                cell_triangles, slot_body, slot_normal, slot_hist, slot_force, slot_point, slot_rolling, table, dt, model,
                force, torque, mesh_contacts, mesh_max_overlap, overflow, overflow_rows, retry, scratch_int,
                scratch_float, stamp, stamp_counter):
    """Add the loads of all particle-triangle contacts to `force` [N] and `torque` [N m]; store each
    kept contact's force on the particle, contact point and rolling torque in its slot (for the body
    loads). `tri_surface_velocity` [T, 3] (m/s, world frame): the velocity of each triangle's surface
    material on top of the body's motion (a conveyor belt whose band stays in place); zeros otherwise.
    `model`: the contact-model bundle (`physics.contact.contact_model_bundle`).

    Capacities are the array shapes: slots per particle `slot_body.shape[1]`, candidate triangles per
    particle `scratch_int.shape[2]`. A particle that needs more is left untouched (its slots, force
    and torque as they were): it is marked in `overflow_rows` [n] (uint8) and overflow[0] (candidates)
    or overflow[1] (slots) set to 1, so that the caller can grow the arrays and call again with
    `retry` True, which evaluates only the marked rows (and clears their marks). The result is then
    bit for bit that of arrays large enough from the start.

    Per particle: the grid cells its sphere overlaps (`_particle_cells`), its old history slots
    (`_take_old_slots`), the candidate contacts of the triangles there (`_find_candidates`), the
    de-duplication of shared edges and vertices (`_deduplicate`), then the contact law on the kept
    ones with their history slots matched (`_apply_contacts`)."""
    n = x.shape[0]
    n_slots = slot_body.shape[1]
    cos_same = math.cos(SAME_SURFACE_ANGLE)
    # Particles near a mesh cluster in index (they are sorted by cell), so a plain prange would
    # hand all the mesh work to one thread: blocks are dealt out in a strided order instead.
    n_blocks = (n + BALANCE_BLOCK - 1) // BALANCE_BLOCK
    stride = spread_stride(n_blocks)
    for blk in prange(n_blocks):
        block = (blk * stride) % n_blocks
        for i in range(block * BALANCE_BLOCK, min(n, (block + 1) * BALANCE_BLOCK)):
            if retry:
                if overflow_rows[i] == 0:
                    continue
                overflow_rows[i] = 0
            ri = radius[i]
            near, lo0, hi0, lo1, hi1, lo2, hi2 = _particle_cells(x, i, ri, origin, cell_size, dims, cell_start)
            if near == 0:  # the common case far from any mesh: no work, no contacts
                for s in range(n_slots):
                    slot_body[i, s] = -1
                mesh_contacts[i] = 0
                mesh_max_overlap[i] = 0.0
                continue
            tid = numba.get_thread_id()
            stamp_counter[tid] += 1
            # This thread's candidate rows (`mesh_scratch`; their layout in `_find_candidates`).
            cand_int = scratch_int[tid]
            cand_float = scratch_float[tid]
            # (Inlined helpers take fewer than 30 arguments: CPython passes more as *args, which
            # Numba cannot inline.)
            n_cand = _find_candidates(x[i, 0], x[i, 1], x[i, 2], ri, tri, tri_edges, tri_vertices, dims,
                                      cell_start, cell_triangles, lo0, hi0, lo1, hi1, lo2, hi2, stamp[tid],
                                      stamp_counter[tid], cand_int, cand_float)
            if n_cand < 0:  # more triangles than the scratch holds: nothing of i changed yet
                overflow[0] = 1
                overflow_rows[i] = 1
                continue
            _deduplicate(n_cand, cand_int, cand_float, tri_body, tri_edges, tri_vertices, edge_vertices, cos_same)
            n_kept = 0
            for a in range(n_cand):
                n_kept += cand_int[5, a]
            if n_kept > n_slots:  # more contacts than slots: nothing of i changed yet
                overflow[1] = 1
                overflow_rows[i] = 1
                continue
            # The old slots are taken only now, once the particle is known to fit.
            _take_old_slots(i, cand_float[4], slot_body, slot_normal, slot_hist)
            fx, fy, fz, tx, ty, tz, n_slot, max_ratio = _apply_contacts(
                i, x, v, w, ri, mass, inertia, material, n_cand, cand_int, cand_float, tri_body, tri_surface_velocity,
                body_material, body_position, body_velocity, body_omega, table, dt, model, slot_body, slot_normal,
                slot_hist, slot_force, slot_point, slot_rolling)
            force[i, 0] += fx
            force[i, 1] += fy
            force[i, 2] += fz
            torque[i, 0] += tx
            torque[i, 1] += ty
            torque[i, 2] += tz
            mesh_contacts[i] = n_slot
            mesh_max_overlap[i] = max_ratio


@njit(cache=True, inline="always", error_model="numpy")
def _particle_cells(x, i, ri, origin, cell_size, dims, cell_start):
    """Broad phase of particle i (radius ri [m]): (number of triangle entries in the cells its
    sphere's box overlaps, cell ranges lo0, hi0, lo1, hi1, lo2, hi2); 0 entries when the box lies
    outside the grid (clamping it into the edge cells would make every particle above a floor scan
    the floor)."""
    px, py, pz = x[i, 0], x[i, 1], x[i, 2]
    outside = False
    for a in range(3):
        lo_a = (x[i, a] - ri - origin[a]) / cell_size
        hi_a = (x[i, a] + ri - origin[a]) / cell_size
        if hi_a < 0.0 or lo_a >= dims[a]:
            outside = True
    if outside:
        return 0, 0, -1, 0, -1, 0, -1
    lo0 = min(max(int((px - ri - origin[0]) / cell_size), 0), dims[0] - 1)
    hi0 = min(max(int((px + ri - origin[0]) / cell_size), 0), dims[0] - 1)
    lo1 = min(max(int((py - ri - origin[1]) / cell_size), 0), dims[1] - 1)
    hi1 = min(max(int((py + ri - origin[1]) / cell_size), 0), dims[1] - 1)
    lo2 = min(max(int((pz - ri - origin[2]) / cell_size), 0), dims[2] - 1)
    hi2 = min(max(int((pz + ri - origin[2]) / cell_size), 0), dims[2] - 1)
    near = 0
    for cz in range(lo2, hi2 + 1):
        for cy in range(lo1, hi1 + 1):
            for cx in range(lo0, hi0 + 1):
                c = (cz * dims[1] + cy) * dims[0] + cx
                near += cell_start[c + 1] - cell_start[c]
    return near, lo0, hi0, lo1, hi1, lo2, hi2


@njit(cache=True, inline="always", error_model="numpy")
def _contact_normal(dx, dy, dz, d, ri, tri, k):
    """Unit normal from triangle k's closest point towards the centre, (dx, dy, dz) apart at distance
    d [m]; triangle k's face normal when the centre lies on the triangle."""
    if d > 1e-12 * ri:
        return dx / d, dy / d, dz / d
    e1x = tri[k, 1, 0] - tri[k, 0, 0]
    e1y = tri[k, 1, 1] - tri[k, 0, 1]
    e1z = tri[k, 1, 2] - tri[k, 0, 2]
    e2x = tri[k, 2, 0] - tri[k, 0, 0]
    e2y = tri[k, 2, 1] - tri[k, 0, 1]
    e2z = tri[k, 2, 2] - tri[k, 0, 2]
    nx, ny, nz = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
    nn = math.sqrt(nx * nx + ny * ny + nz * nz)
    return nx / nn, ny / nn, nz / nn


@njit(cache=True, inline="always")
def _feature_id(kind, local, k, tri_edges, tri_vertices):
    """Mesh-wide id of the touched feature: the triangle k (FACE), its edge or its vertex `local`."""
    if kind == FACE:
        return k
    if kind == EDGE:
        return tri_edges[k, local]
    return tri_vertices[k, local]


@njit(cache=True, inline="always", error_model="numpy")
def _find_candidates(px, py, pz, ri, tri, tri_edges, tri_vertices, dims, cell_start, cell_triangles,
                     lo0, hi0, lo1, hi1, lo2, hi2, stamp_row, visit, cand_int, cand_float):
    """Narrow phase of a sphere at p [m] with radius ri [m] against the triangles of its cells, each
    tested once (`stamp_row` marked with `visit`): writes the candidates in contact into the rows of
    cand_int (triangle, kind, feature id, `order`: their indices deepest first, ties in scan order;
    keep cleared) and cand_float (overlap [m], unit normal); returns their number, or -1 when there
    are more triangles than the rows hold (their length, `mesh_scratch`)."""
    c_tri, c_kind, c_feature, order, keep = cand_int[1], cand_int[2], cand_int[3], cand_int[4], cand_int[5]
    c_overlap, c_nx, c_ny, c_nz = cand_float[0], cand_float[1], cand_float[2], cand_float[3]
    capacity = cand_int.shape[1]
    n_seen = 0
    n_cand = 0
    full = False
    for cz in range(lo2, hi2 + 1):
        for cy in range(lo1, hi1 + 1):
            for cx in range(lo0, hi0 + 1):
                c = (cz * dims[1] + cy) * dims[0] + cx
                for q in range(cell_start[c], cell_start[c + 1]):
                    k = cell_triangles[q]
                    if stamp_row[k] == visit:  # already tested from another cell
                        continue
                    stamp_row[k] = visit
                    if n_seen >= capacity:
                        full = True
                        continue
                    n_seen += 1
                    qx, qy, qz, kind, local = closest_point_on_triangle(px, py, pz, tri, k)
                    dx, dy, dz = px - qx, py - qy, pz - qz
                    d2 = dx * dx + dy * dy + dz * dz
                    if d2 >= ri * ri:
                        continue
                    d = math.sqrt(d2)
                    nx, ny, nz = _contact_normal(dx, dy, dz, d, ri, tri, k)
                    c_tri[n_cand] = k
                    c_kind[n_cand] = kind
                    c_feature[n_cand] = _feature_id(kind, local, k, tri_edges, tri_vertices)
                    c_overlap[n_cand] = ri - d
                    c_nx[n_cand] = nx
                    c_ny[n_cand] = ny
                    c_nz[n_cand] = nz
                    # Insertion into `order`, deepest first (ties keep the scan order).
                    pos = n_cand
                    while pos > 0 and c_overlap[order[pos - 1]] < ri - d:
                        order[pos] = order[pos - 1]
                        pos -= 1
                    order[pos] = n_cand
                    keep[n_cand] = 0
                    n_cand += 1
    return -1 if full else n_cand


@njit(cache=True, inline="always")
def _repeats_kept(a, bb, kind_pass, c_tri, c_kind, c_feature, c_nx, c_ny, c_nz, tri_body, tri_edges,
                  tri_vertices, edge_vertices, cos_same):
    """True when candidate a (of kind `kind_pass`) repeats the kept candidate bb: the same feature of
    the same body, or (edges and vertices only) on the same body within SAME_SURFACE_ANGLE of bb's
    normal, or a feature of bb's triangle (bb a face) or an end of bb's edge (a a vertex)."""
    if c_kind[bb] == c_kind[a] and c_feature[bb] == c_feature[a] and c_body_eq(tri_body, c_tri, a, bb):
        return True
    if kind_pass == FACE:
        return False
    if tri_body[c_tri[bb]] != tri_body[c_tri[a]]:
        return False
    dot = c_nx[a] * c_nx[bb] + c_ny[a] * c_ny[bb] + c_nz[a] * c_nz[bb]
    if dot > cos_same:
        return True
    kb = c_tri[bb]
    repeats = False
    if c_kind[bb] == FACE:
        if kind_pass == EDGE:
            for e in range(3):
                if tri_edges[kb, e] == c_feature[a]:
                    repeats = True
        else:
            for e in range(3):
                if tri_vertices[kb, e] == c_feature[a]:
                    repeats = True
    elif c_kind[bb] == EDGE and kind_pass == VERTEX:
        eid = c_feature[bb]
        if edge_vertices[eid, 0] == c_feature[a] or edge_vertices[eid, 1] == c_feature[a]:
            repeats = True
    return repeats


@njit(cache=True, inline="always")
def _deduplicate(n_cand, cand_int, cand_float, tri_body, tri_edges, tri_vertices, edge_vertices, cos_same):
    """Set keep[a] (see `_find_candidates`) for the candidates to keep: faces (deepest first), then
    edges, then vertices, each dropped when it repeats one kept before (`_repeats_kept`)."""
    c_tri, c_kind, c_feature, order, keep = cand_int[1], cand_int[2], cand_int[3], cand_int[4], cand_int[5]
    c_nx, c_ny, c_nz = cand_float[1], cand_float[2], cand_float[3]
    for kind_pass in range(3):
        for oo in range(n_cand):
            a = order[oo]
            if c_kind[a] != kind_pass:
                continue
            ok = True
            for bb in range(n_cand):
                if keep[bb] and _repeats_kept(a, bb, kind_pass, c_tri, c_kind, c_feature, c_nx, c_ny, c_nz,
                                              tri_body, tri_edges, tri_vertices, edge_vertices, cos_same):
                    ok = False
                    break
            keep[a] = 1 if ok else 0


@njit(cache=True, inline="always")
def _take_old_slots(i, old, slot_body, slot_normal, slot_hist):
    """Copy particle i's slots into `old` (per slot: body, normal (3), history, flattened; room for
    them: `scratch_candidates`) and empty them: this step's contacts refill them in their own order."""
    for s in range(slot_body.shape[1]):
        base = s * (4 + HISTORY_SLOTS)
        old[base] = slot_body[i, s]
        for a in range(3):
            old[base + 1 + a] = slot_normal[i, s, a]
        for h in range(HISTORY_SLOTS):
            old[base + 4 + h] = slot_hist[i, s, h]
        slot_body[i, s] = -1


@njit(cache=True, inline="always", error_model="numpy")
def _match_slot(old, b, nx, ny, nz, used, n_slots):
    """The old slot (of the flattened `old`, see `_take_old_slots`, n_slots of them) of body b whose
    normal is closest to n, within 45 deg (SLOT_MATCH_COS), not marked in `used`; -1 when none."""
    best = -1
    best_dot = SLOT_MATCH_COS
    for s in range(n_slots):
        base = s * (4 + HISTORY_SLOTS)
        if int(old[base]) == b and not used[s]:
            dot = old[base + 1] * nx + old[base + 2] * ny + old[base + 3] * nz
            if dot > best_dot:
                best_dot = dot
                best = s
    return best


@njit(cache=True, inline="always", error_model="numpy")
def _apply_contacts(i, x, v, w, ri, mass, inertia, material, n_cand, cand_int, cand_float, tri_body,
                    tri_surface_velocity, body_material, body_position, body_velocity, body_omega, table, dt, model,
                    slot_body, slot_normal, slot_hist, slot_force, slot_point, slot_rolling):
    """Contact law for the kept candidates of particle i, deepest first, each with the history of its
    matched old slot (`_match_slot`, none: fresh); fills the slots in that order (the caller has
    checked that they fit). Returns the summed force [N] and torque [N m], the number of contacts and
    the largest overlap ratio: (fx, fy, fz, tx, ty, tz, contacts, max_ratio)."""
    c_tri, order, keep, used = cand_int[1], cand_int[4], cand_int[5], cand_int[0]
    c_overlap, c_nx, c_ny, c_nz, old = cand_float[0], cand_float[1], cand_float[2], cand_float[3], cand_float[4]
    hist_row = cand_float[5:6, :HISTORY_SLOTS]
    n_slots = slot_body.shape[1]
    for s in range(n_slots):  # `used`: old slots already matched
        used[s] = 0
    n_slot = 0
    fx_sum = 0.0
    fy_sum = 0.0
    fz_sum = 0.0
    tx_sum = 0.0
    ty_sum = 0.0
    tz_sum = 0.0
    max_ratio = 0.0
    for oo in range(n_cand):
        a = order[oo]
        if not keep[a]:
            continue
        k = c_tri[a]
        b = tri_body[k]
        nx, ny, nz = c_nx[a], c_ny[a], c_nz[a]
        best = _match_slot(old, b, nx, ny, nz, used, n_slots)
        for h in range(HISTORY_SLOTS):
            hist_row[0, h] = old[best * (4 + HISTORY_SLOTS) + 4 + h] if best >= 0 else 0.0
        if best >= 0:
            used[best] = 1
        overlap = c_overlap[a]
        c = surface_contact(
            x, v, w, i, ri, mass[i], inertia[i], nx, ny, nz, overlap,
            body_position[b, 0], body_position[b, 1], body_position[b, 2],
            (body_velocity[b, 0] + tri_surface_velocity[k, 0], body_velocity[b, 1] + tri_surface_velocity[k, 1],
             body_velocity[b, 2] + tri_surface_velocity[k, 2]),
            (body_omega[b, 0], body_omega[b, 1], body_omega[b, 2]),
            table, material[i], body_material[b], hist_row, 0, dt, model)
        slot_body[i, n_slot] = b
        slot_normal[i, n_slot, 0] = nx
        slot_normal[i, n_slot, 1] = ny
        slot_normal[i, n_slot, 2] = nz
        for h in range(HISTORY_SLOTS):
            slot_hist[i, n_slot, h] = hist_row[0, h]
        slot_force[i, n_slot, 0] = c[0]
        slot_force[i, n_slot, 1] = c[1]
        slot_force[i, n_slot, 2] = c[2]
        slot_point[i, n_slot, 0] = c[6]
        slot_point[i, n_slot, 1] = c[7]
        slot_point[i, n_slot, 2] = c[8]
        slot_rolling[i, n_slot, 0] = c[9]
        slot_rolling[i, n_slot, 1] = c[10]
        slot_rolling[i, n_slot, 2] = c[11]
        fx_sum, fy_sum, fz_sum, tx_sum, ty_sum, tz_sum, n_slot, max_ratio = add_surface_contact(
            fx_sum, fy_sum, fz_sum, tx_sum, ty_sum, tz_sum, n_slot, max_ratio, c, overlap, ri)
    return fx_sum, fy_sum, fz_sum, tx_sum, ty_sum, tz_sum, n_slot, max_ratio


@njit(cache=True, inline="always")
def c_body_eq(tri_body, c_tri, a, b):
    """True when candidates a and b lie on the same body."""
    return tri_body[c_tri[a]] == tri_body[c_tri[b]]


@njit(cache=True)
def body_loads(slot_body, slot_force, slot_point, slot_rolling, n, reference_points, body_force, body_torque,
               contacts):
    """Force [N] on each body (minus the particles' contact forces) and torque [N m] about its
    reference point (the moment of those forces at the contact points, minus the particles'
    rolling-resistance torques, so the bed's and the body's angular momentum balance exactly),
    summed over particles in a fixed order; particles without mesh contacts
    (`contacts[i]` == 0, as counted by `mesh_forces`) are skipped."""
    body_force[:] = 0.0
    body_torque[:] = 0.0
    for i in range(n):
        if contacts[i] == 0:
            continue
        for s in range(slot_body.shape[1]):
            b = slot_body[i, s]
            if b < 0:
                continue
            fx, fy, fz = -slot_force[i, s, 0], -slot_force[i, s, 1], -slot_force[i, s, 2]
            rx = slot_point[i, s, 0] - reference_points[b, 0]
            ry = slot_point[i, s, 1] - reference_points[b, 1]
            rz = slot_point[i, s, 2] - reference_points[b, 2]
            body_force[b, 0] += fx
            body_force[b, 1] += fy
            body_force[b, 2] += fz
            body_torque[b, 0] += ry * fz - rz * fy - slot_rolling[i, s, 0]
            body_torque[b, 1] += rz * fx - rx * fz - slot_rolling[i, s, 1]
            body_torque[b, 2] += rx * fy - ry * fx - slot_rolling[i, s, 2]
