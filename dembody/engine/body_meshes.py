"""`BodyMeshes`: the bodies' side of the engine. Poses in, posed and binned triangles, carried
particles, loads out.

Poses come from prescribed motions or a machine model (`store_states`, many bodies at once, or the
bodies' attributes); `update` re-poses the world triangles of the bodies that moved (one compiled
call for array poses) and drops the triangle grid, which `ensure_grid` rebuilds for the particles
present. Particles carried by a body follow it (`move_attached`) and give it their contact loads
(`add_attached_loads`). The loads of the last evaluation are `force` and `torque` [B, 3] (N, N m about
each body's reference point), rows as the bodies.
"""

from __future__ import annotations

import numpy as np

from dembody.bodies import RigidBody
from dembody.engine import body_poses, mesh_contact
from dembody.engine.model import BodyTriangles
from dembody.engine.state import SimulationState
from dembody.geometry.rotation import quaternions_to_matrices
from dembody.particles.state import ParticleState

# Bin only the triangles near the particles when they are fewer than this share of all (0: never).
SUBSET_GRID_FRACTION = 0.5


class BodyMeshes:
    """The bodies, their world triangles and grid, and their loads (see the module docstring).

    Public arrays: `tri_world` [T, 3, 3] (m) world triangles; `tri_body` [T] body of each triangle;
    `body_arrays` [4, B, 3]: origin position (m), velocity (m/s), angular velocity (rad/s), reference
    point (m); `grid` (origin, cell, dims, start, items) of the triangle grid or None until built;
    `grid_box` the particle-centre box a subset grid is valid for (None: all triangles binned);
    `force`, `torque` [B, 3]."""

    def __init__(self, bodies: list[RigidBody], triangles: BodyTriangles) -> None:
        self.bodies = bodies
        self.triangles = triangles
        self.tri_body = triangles.body
        self.tri_world = triangles.local.copy()
        self.body_rows = triangles.body_rows
        self.scratch = mesh_contact.mesh_scratch(len(triangles.local))
        nb = len(bodies)
        self.body_arrays = np.zeros((4, nb, 3))
        self.force = np.zeros((nb, 3))
        self.torque = np.zeros((nb, 3))
        self.grid = None
        self.grid_box = None
        self._posed = None           # [B, 7] poses the world triangles were computed from
        self._pending = None         # (indices, positions, quaternions, velocities, omegas, rotations)
        self._attached_rows_key = None
        self._attached_rows_cache = np.zeros(0, np.int64)
        # Far-body culling (opt-in, `cull_far_bodies`): bodies whose bounding sphere cannot reach the
        # particles are neither posed nor binned; their world triangles are stale until `pose_all`.
        self.cull_far_bodies = False
        self._stale = np.zeros(nb, np.bool_)
        self._rot_all = np.zeros((nb, 3, 3))
        self._reach = np.zeros(nb)
        for k, rows in enumerate(self.body_rows):
            if rows.stop > rows.start:
                self._reach[k] = float(np.sqrt(np.max(np.sum(triangles.local[rows] ** 2, axis=2))))

    @property
    def candidates(self) -> int:
        """Distinct triangles one particle may test in a step (the row length of `scratch`)."""
        return self.scratch[0].shape[2]

    def grow_candidates(self, candidates: int) -> None:
        """Scratch rows of at least `candidates` triangles (fresh rows: the scratch holds nothing
        between load evaluations; the visit stamps restart with it)."""
        if candidates > self.candidates:
            self.scratch = mesh_contact.mesh_scratch(len(self.triangles.local), int(candidates))

    @property
    def has_triangles(self) -> bool:
        """Whether any body carries a mesh."""
        return len(self.tri_world) > 0

    # ------------------------------------------------------------------ poses
    def store_states(self, idx, x, q, v, w, rot) -> None:
        """Checked states (rot: the matrices of the unit quaternions q) into the bodies `idx`; the
        world triangles follow at the next `update`."""
        bodies = self.bodies
        for j, k in enumerate(idx.tolist()):
            b = bodies[k]
            b.position, b.quaternion, b.velocity, b.angular_velocity = x[j], q[j], v[j], w[j]
        self._pending = (idx, x, q, v, w, rot)

    def set_states(self, positions, quaternions, velocities, angular_velocities, indices=None,
                   at_reference_point: bool = False) -> None:
        """`Simulation.set_body_states` (see there): the arrays checked, the quaternions normalised,
        the reference-point states moved to the body origins, stored for the next `update`."""
        nb = len(self.bodies)
        idx = np.arange(nb) if indices is None else np.asarray(indices, dtype=np.int64).reshape(-1)
        n = len(idx)
        if n and (idx.min() < 0 or idx.max() >= nb or len(np.unique(idx)) != n):
            raise ValueError(f"set_body_states: indices = {idx.tolist()} are invalid; allowed: distinct rows "
                             f"0 ... {nb - 1} of the simulation's bodies")
        arrays = []
        for name, value, width in (("positions", positions, 3), ("quaternions", quaternions, 4),
                                   ("velocities", velocities, 3), ("angular_velocities", angular_velocities, 3)):
            a = np.array(value, dtype=float, copy=True)
            if a.shape != (n, width):
                raise ValueError(f"set_body_states: {name} has shape {a.shape}; allowed: ({n}, {width}) "
                                 f"for {n} bodies")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"set_body_states: {name} holds non-finite values; allowed: finite values")
            arrays.append(a)
        x, q, v, w = arrays
        norm = np.linalg.norm(q, axis=1)
        if np.any(norm <= 0.0):
            raise ValueError(f"set_body_states: quaternion of body {int(idx[np.argmax(norm <= 0)])} is zero; "
                             "allowed: non-zero (w, x, y, z)")
        q /= norm[:, None]
        rot = quaternions_to_matrices(q)
        if at_reference_point:
            offset = np.einsum("nij,nj->ni", rot, self.triangles.reference_local[idx])
            x -= offset
            v -= np.cross(w, offset)
        self.store_states(idx, x, q, v, w, rot)

    def apply_motions(self, t: float) -> None:
        """Move every body with a prescribed motion to time t [s] (`RigidBody.apply_motion`, for all of
        them at once): the motions' transforms one by one, the states from them in one compiled call
        (`body_poses.motion_states`), stored as `store_states` stores them for the next `update`."""
        rows = [k for k, b in enumerate(self.bodies) if b.motion is not None]
        if not rows:
            return
        n = len(rows)
        r, d, omega, d_dot = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
        x0, r0 = np.empty((n, 3)), np.empty((n, 3, 3))
        for j, k in enumerate(rows):
            body = self.bodies[k]
            r[j], d[j], omega[j], d_dot[j] = body.motion.transform(t)
            x0[j], r0[j] = body.initial_pose
        position, quaternion, velocity, rotation = np.empty((n, 3)), np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 3, 3))
        if not body_poses.motion_states(r, d, omega, d_dot, x0, r0, position, quaternion, velocity, rotation):
            raise ValueError(f"motions at t = {t} s give non-finite body states for the bodies "
                             f"{[self.bodies[k].name for k in rows]}; allowed: finite transforms")
        self.store_states(np.asarray(rows, np.int64), position, quaternion, velocity, omega, rotation)

    def forget_poses(self) -> None:
        """Recompute every body's triangles, and the rows of carried particles, at the next use (after
        a restore); poses stored and not yet applied are dropped."""
        self._posed = None
        self._pending = None
        self._attached_rows_key = None
        self._stale[:] = False

    def pose_all(self) -> None:
        """Bring the world triangles of bodies skipped by `cull_far_bodies` up to date (for output)."""
        if self._stale.any():
            posed = self._posed
            body_poses.pose_triangles(self.triangles.local, self.tri_body, self._stale, self._rot_all,
                                      posed[:, :3], self.tri_world)
            self._stale[:] = False

    def update(self) -> None:
        """World triangles and body arrays from the bodies' current poses; regrid when any moved."""
        if not self.bodies:
            return
        pending, self._pending = self._pending, None
        if pending is not None:
            self._update_from_arrays(pending)
            return
        poses = np.array([np.r_[b.position, b.quaternion] for b in self.bodies])
        moved = self._posed is None or not np.array_equal(poses, self._posed)
        for k, b in enumerate(self.bodies):
            self.body_arrays[0, k] = b.position
            self.body_arrays[1, k] = b.velocity
            self.body_arrays[2, k] = b.angular_velocity
            self.body_arrays[3, k] = b.reference_point_world()
        if not moved and self.grid is not None:
            return
        local = self.triangles.local
        for k, b in enumerate(self.bodies):
            rows = self.body_rows[k]  # a body's triangles are contiguous
            if rows.stop > rows.start and (self._posed is None or not np.array_equal(poses[k], self._posed[k])):
                self.tri_world[rows] = local[rows] @ b.rotation.T + b.position
        self._posed = poses
        self.grid = None  # rebuilt lazily with the current largest radius

    def _update_from_arrays(self, pending) -> None:
        """`update` after `store_states`: the array rows directly, other bodies as usual."""
        idx, x, q, v, w, rot = pending
        nb = len(self.bodies)
        poses = np.empty((nb, 7))
        rot_all = np.empty((nb, 3, 3))
        arrays = self.body_arrays
        if len(idx) < nb:
            others = np.setdiff1d(np.arange(nb), idx)
            for k in others.tolist():
                b = self.bodies[k]
                poses[k, :3], poses[k, 3:] = b.position, b.quaternion
                arrays[1, k], arrays[2, k] = b.velocity, b.angular_velocity
                rot_all[k] = b.rotation
        poses[idx, :3], poses[idx, 3:] = x, q
        arrays[1, idx], arrays[2, idx] = v, w
        rot_all[idx] = rot
        arrays[0] = poses[:, :3]
        arrays[3] = poses[:, :3] + np.einsum("nij,nj->ni", rot_all, self.triangles.reference_local)
        moved = np.ones(nb, np.bool_) if self._posed is None else np.any(poses != self._posed, axis=1)
        if not moved.any() and self.grid is not None:
            return
        self._rot_all = rot_all
        if self.cull_far_bodies:
            self._stale |= moved      # posed by ensure_grid when near the particles, else by pose_all
        elif self.has_triangles:
            body_poses.pose_triangles(self.triangles.local, self.tri_body, moved, rot_all, poses[:, :3],
                                      self.tri_world)
        self._posed = poses
        self.grid = None

    # ------------------------------------------------------------------ triangle grid
    def drop_grid_coarser_than(self, diameter: float) -> None:
        """Drop the grid when its cells are smaller than `diameter` [m] (a larger particle arrived)."""
        if self.grid is not None and diameter > self.grid[1]:
            self.grid = None

    def ensure_grid(self, p: ParticleState) -> None:
        """Triangle grid for the mesh kernel. When the particles occupy a small part of the meshes'
        extent (an elevator with bulk only in the boot), only the triangles that reach into the
        particles' bounding box (grown by the largest radius and a margin of two cells) are binned,
        and the grid is rebuilt once a particle centre leaves that box (grown by the margin)."""
        if not self.has_triangles:
            return
        if self.grid is not None and (self.grid_box is None or p.count == 0):
            return
        if p.count == 0:
            # No particle, no mesh contact: one empty cell, and a box no particle is inside, so the
            # first particle to arrive rebuilds it (binning every triangle took 37 ms per step).
            self.grid = (np.zeros(3), 1.0, np.ones(3, np.int64), np.zeros(2, np.int64), np.zeros(0, np.int64))
            self.grid_box = (np.full(3, np.inf), np.full(3, -np.inf))
            return
        x_lo, x_hi, r_max = body_poses.centre_box_and_largest_radius(p.position, p.radius)
        box = self.grid_box
        if self.grid is not None and np.all(x_lo >= box[0]) and np.all(x_hi <= box[1]):
            return
        r_max = float(r_max)
        cell_size = max(2.0 * r_max, 1e-6)
        tri = self.tri_world
        subset, box = None, None
        margin = 2.0 * cell_size
        lo, hi = x_lo - margin, x_hi + margin
        if self._stale.any():
            self._pose_near(lo - r_max, hi + r_max)
        near = body_poses.triangles_near_box(tri, lo - r_max, hi + r_max)
        if self._stale.any():
            near &= ~self._stale[self.tri_body]     # far bodies: their triangles are not where they are
            subset, box = np.flatnonzero(near), (lo, hi)
        elif near.sum() < SUBSET_GRID_FRACTION * len(tri):
            subset, box = np.flatnonzero(near), (lo, hi)
        if subset is None:
            origin, cell, dims = mesh_contact.grid_for_triangles(tri, cell_size)
            start, items = mesh_contact.bin_triangles(tri, origin, cell, dims)
        elif len(subset):
            part = tri[subset]
            origin, cell, dims = mesh_contact.grid_for_triangles(part, cell_size)
            start, local = mesh_contact.bin_triangles(part, origin, cell, dims)
            items = subset[local]
        else:  # no triangle within reach of any particle: one empty cell
            origin, cell, dims = box[0], cell_size, np.ones(3, np.int64)
            start, items = np.zeros(2, np.int64), np.zeros(0, np.int64)
        self.grid = (origin, cell, dims, start, items)
        self.grid_box = box

    def _pose_near(self, lo: np.ndarray, hi: np.ndarray) -> None:
        """Pose the stale bodies whose bounding sphere (origin, largest vertex distance) reaches the
        box lo ... hi [m]; the others stay stale (they cannot touch a particle in the box)."""
        centre = self._posed[:, :3]
        gap = np.maximum(lo - centre, 0.0) + np.maximum(centre - hi, 0.0)
        reach = np.sqrt(np.sum(gap * gap, axis=1)) <= self._reach
        pose = self._stale & reach
        if pose.any():
            body_poses.pose_triangles(self.triangles.local, self.tri_body, pose, self._rot_all, centre,
                                      self.tri_world)
            self._stale &= ~pose

    # ------------------------------------------------------------------ carried particles
    def attach(self, state: SimulationState, ids, k: int) -> None:
        """Carry the particles with persistent `ids` rigidly with body row `k` (offsets from now)."""
        body = self.bodies[k]
        ids = np.atleast_1d(np.asarray(ids, np.int64))
        rows = rows_of(state.particles, ids)
        offsets = (state.particles.position[rows] - body.position) @ body.rotation
        state.attached_ids = np.r_[state.attached_ids, ids]
        state.attached_body = np.r_[state.attached_body, np.full(len(ids), k)]
        state.attached_offset = np.r_[state.attached_offset, offsets]
        self.move_attached(state)

    def _attached_rows(self, state: SimulationState) -> np.ndarray:
        # Rows change only when particles are re-sorted, inserted or deleted (a rebuild).
        key = (state.rebuilds, state.particles.count, len(state.attached_ids))
        if self._attached_rows_key != key:
            self._attached_rows_cache = rows_of(state.particles, state.attached_ids)
            self._attached_rows_key = key
        return self._attached_rows_cache

    def move_attached(self, state: SimulationState) -> None:
        """Carried particles to their bodies' pose and twist."""
        if not len(state.attached_ids):
            return
        p = state.particles
        rows = self._attached_rows(state)
        for r, k, off in zip(rows, state.attached_body, state.attached_offset):
            b = self.bodies[k]
            x = b.position + b.rotation @ off
            p.position[r] = x
            p.velocity[r] = b.point_velocity(x)
            p.angular_velocity[r] = b.angular_velocity

    # ------------------------------------------------------------------ loads out
    def finish_loads(self, state: SimulationState, gravity: np.ndarray) -> None:
        """After the mesh loads are in `force`/`torque`: into the bodies, plus the contact loads of
        carried particles (their weight [N] belongs to the machine), and into the load sums."""
        for k, b in enumerate(self.bodies):
            b.force = self.force[k].copy()
            b.torque = self.torque[k].copy()
        if len(state.attached_ids):
            p = state.particles
            rows = self._attached_rows(state)
            for r, k in zip(rows, state.attached_body):
                b = self.bodies[k]
                f = p.force[r] - p.mass[r] * gravity
                b.force = b.force + f
                b.torque = b.torque + np.cross(p.position[r] - b.reference_point_world(), f) + p.torque[r]
        for k, b in enumerate(self.bodies):
            self.force[k] = b.force
            self.torque[k] = b.torque
        state.body_load_sum[:, :3] += self.force
        state.body_load_sum[:, 3:] += self.torque
        state.body_load_steps += 1


def rows_of(p: ParticleState, ids: np.ndarray) -> np.ndarray:
    """Current rows of the particles with persistent `ids` (KeyError naming the missing ones)."""
    where = {int(v): r for r, v in enumerate(p.ids)}
    missing = [int(i) for i in ids if int(i) not in where]
    if missing:
        raise KeyError(f"particles with ids {missing} are not in the simulation")
    return np.array([where[int(i)] for i in ids], np.int64)
