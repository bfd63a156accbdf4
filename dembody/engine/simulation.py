"""The DEM simulation: state, neighbour list, walls and the velocity-Verlet step loop.

A `Simulation` is plain data (particle state, walls, settings) plus the compiled kernels; it is built
from Python or from a case file (`dembody.io.case`). One step:
1. half kick with the old loads and drift (Eq. 95-105);
2. walls move to the new time;
3. neighbour rebuild if any particle moved more than half the skin (deletion and spatial sort then);
4. pair loads, then per-particle gathering with wall contacts and gravity;
5. second half kick.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass

import numba
import numpy as np

from dembody.bodies import RigidBody
from dembody.engine import body_poses, kernels, mesh_contact, neighbours
from dembody.engine.walls import Wall, WallArrays, build_wall_arrays, near_wall_masks
from dembody.geometry.rotation import quaternions_to_matrices
from dembody.materials import MaterialTable, effective_mass
from dembody.particles.distributions import SizeDistribution
from dembody.particles.insertion import RateInsertion, Region, diameters_for_target, pack_region
from dembody.particles.state import ParticleState, permute_rows
from dembody.physics import contact as laws
from dembody.physics.timestep import (TimeStepError, TimeStepWarning, assess_time_step, hertz_contact_time,
                                      hertz_impact_overlap, hooke_contact_time, rayleigh_time,
                                      sticking_mode_critical_step)


# Particles: below this a step runs on one thread (DEMBODY_SERIAL_BELOW=0 keeps all threads, for tests).
SERIAL_BELOW = int(os.environ.get("DEMBODY_SERIAL_BELOW", "2000"))
# Bin only the triangles near the particles when they are fewer than this share of all (0: never).
SUBSET_GRID_FRACTION = 0.5


@dataclass
class ContactSettings:
    """Contact model choice: `normal` 'hertz' | 'hooke'; `rolling` 'none' | 'cdt' | 'epsd' | 'epsd2';
    `limit_normal_force` clamps the damped normal force at zero (off by default: the restitution then
    equals e); `friction_convention` 'dembody' (the Coulomb limit caps spring plus damping at
    mu max(F_n, 0)) | 'liggghts' (LIGGGHTS 3.8: the spring alone against mu |F_n|, damping added while
    sticking, rolling limit with |F_n|, rolling at walls on the particle's own spin; for side-by-side
    runs, docs/performance.md); `epsd_damping_ratio`
    viscous part of EPSD; Hooke stiffnesses [N/m] (tangential default 2/7 of normal). Cohesion (SJKR) acts where a material pair has a cohesion energy density > 0."""

    normal: str = "hertz"
    rolling: str = "epsd2"
    limit_normal_force: bool = False
    friction_convention: str = "dembody"
    epsd_damping_ratio: float = 0.3
    hooke_normal_stiffness: float = 0.0
    hooke_tangential_stiffness: float | None = None

    def __post_init__(self) -> None:
        if self.normal not in laws.NORMAL_MODELS:
            raise ValueError(f"contact.normal = {self.normal!r} is unknown; allowed: {', '.join(laws.NORMAL_MODELS)}")
        if self.rolling not in laws.ROLLING_MODELS:
            raise ValueError(f"contact.rolling = {self.rolling!r} is unknown; allowed: {', '.join(laws.ROLLING_MODELS)}")
        if self.friction_convention not in laws.FRICTION_CONVENTIONS:
            raise ValueError(f"contact.friction_convention = {self.friction_convention!r} is unknown; allowed: "
                             f"{', '.join(laws.FRICTION_CONVENTIONS)}")
        if self.normal == "hooke" and not self.hooke_normal_stiffness > 0:
            raise ValueError(f"contact.hooke_normal_stiffness = {self.hooke_normal_stiffness} is invalid; "
                             "allowed: > 0 N/m when contact.normal is 'hooke'")
        if self.hooke_tangential_stiffness is None:
            self.hooke_tangential_stiffness = 2.0 / 7.0 * self.hooke_normal_stiffness


@dataclass
class Diagnostics:
    """Per-output summary of the state."""

    time: float
    step: int
    particles: int
    kinetic_energy: float          # J
    max_overlap_ratio: float       # max overlap / radius
    contacts: int                  # particle-particle + particle-wall contacts
    neighbour_rebuilds: int
    deleted_mass: float            # kg, cumulative, in deletion regions
    inserted_mass: float = 0.0     # kg, cumulative, by rate insertions


@dataclass
class DeletionRegion:
    """Particles whose centre enters `region` are removed and their mass counted."""

    region: Region
    name: str = "deletion"
    deleted_mass: float = 0.0
    deleted_count: int = 0


class Simulation:
    """A DEM simulation of spheres with analytic walls.

    materials: the material table; contact: model settings; dt [s]; gravity [m/s^2];
    domain (lower, upper) [m]: particles leaving it are removed (counted as lost);
    skin [m]: Verlet skin (default 0.4 x the largest radius, set at the first insertion).
    """

    def __init__(self, materials: MaterialTable, contact: ContactSettings | None = None, dt: float = 5e-5,
                 gravity=(0.0, 0.0, -9.81), domain=((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0)),
                 walls: list[Wall] | None = None, skin: float | None = None,
                 deletion_regions: list[DeletionRegion] | None = None,
                 max_impact_speed: float | None = None, allow_unsafe_time_step: bool = False,
                 bodies: list[RigidBody] | None = None, insertions: list[RateInsertion] | None = None) -> None:
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"time.step = {dt!r} is invalid; allowed: a finite value > 0 s")
        self.materials = materials
        self.contact = contact or ContactSettings()
        self.dt = float(dt)
        self.gravity = np.asarray(gravity, dtype=float).reshape(3)
        lo, hi = (np.asarray(c, dtype=float).reshape(3) for c in domain)
        if np.any(hi <= lo):
            raise ValueError(f"domain.max = {hi.tolist()} is invalid; allowed: every coordinate > domain.min {lo.tolist()}")
        self.domain = (lo, hi)
        self.walls_spec = list(walls or [])
        self.walls: WallArrays = build_wall_arrays(self.walls_spec, materials.index)
        self.skin = skin
        self.deletion_regions = list(deletion_regions or [])
        self.max_impact_speed = max_impact_speed
        self.allow_unsafe_time_step = allow_unsafe_time_step
        self.table = laws.pair_table(materials, self.contact.hooke_normal_stiffness,
                                     self.contact.hooke_tangential_stiffness)
        self.normal_model = laws.NORMAL_MODELS[self.contact.normal]
        self.rolling_model = laws.ROLLING_MODELS[self.contact.rolling]
        self.particles = ParticleState()
        self.time = 0.0
        self.step_count = 0
        self.rebuilds = 0
        self.lost_mass = 0.0
        self.lost_count = 0
        self._wall_hist = np.zeros((self.particles.capacity, self.walls.count, laws.HISTORY_SLOTS))
        self._wall_active = np.ones((self.particles.capacity, self.walls.count), np.uint8)
        self._lists_valid = False
        self._rebuild_due = False
        self._forces_valid = False
        self._keep_pair_forces = False
        self.insertions = list(insertions or [])
        for ins in self.insertions:
            materials.index(ins.material)
        self.bodies: list[RigidBody] = []
        self._mesh_slots = mesh_contact.MeshContactState(self.particles.capacity, enabled=bool(bodies))
        self._mesh_contacts = np.zeros(0, np.int32)
        self._mesh_max_overlap = np.zeros(0)
        # Called as hook(sim, t) after the drift to set body states for the new time t (machine models).
        self.body_state_hook = None
        self._in_hook = False
        # Particles carried by bodies: ids, body index, offset in the body frame [m].
        self._attached_ids = np.zeros(0, np.int64)
        self._attached_body = np.zeros(0, np.int64)
        self._attached_offset = np.zeros((0, 3))
        self._set_bodies(list(bodies or []))

    # ------------------------------------------------------------------ set-up
    def insert_spheres(self, positions, diameters, material: str, velocity=None) -> None:
        """Add spheres at `positions` [m] with `diameters` [m] of `material` (name)."""
        k = self.materials.index(material)
        density = self.materials.materials[k].density
        first = self.particles.count
        rows = self.particles.add_spheres(positions, 0.5 * np.asarray(diameters, float), density, k, velocity)
        self._grow_wall_history()
        # Rows may hold data of deleted particles: the new ones start without contacts.
        self._wall_hist[first:self.particles.count] = 0.0
        self._wall_active[first:self.particles.count] = 0
        for name, arr in self._mesh_slots.arrays().items():
            arr[first:self.particles.count] = -1 if name == "body" else 0.0
        self._rebuild_due = len(rows) > 0 or self._rebuild_due
        self._forces_valid = False

    def insert_packed(self, region: Region, distribution: SizeDistribution, material: str, seed: int = 1,
                      count: int | None = None, mass: float | None = None, fill_height: float | None = None,
                      velocity=(0.0, 0.0, 0.0), packing_fraction: float = 0.6) -> int:
        """Random non-overlapping packing of `material` spheres in `region` up to a count, a mass [kg]
        or a settled fill height [m]; returns the number inserted."""
        k = self.materials.index(material)
        rng = np.random.default_rng(seed)
        d = diameters_for_target(distribution, rng, self.materials.materials[k].density, count=count, mass=mass,
                                 fill_height=fill_height, region=region, packing_fraction=packing_fraction)
        positions = pack_region(region, d, seed, self.particles.position, self.particles.radius)
        v = np.broadcast_to(np.asarray(velocity, float), positions.shape)
        self.insert_spheres(positions, d, material, v)
        return len(d)

    def add_walls(self, walls: list[Wall]) -> None:
        """Add analytic walls during a run (contacts with the existing walls keep their history)."""
        self.walls_spec.extend(walls)
        old_count = self.walls.count
        self.walls = build_wall_arrays(self.walls_spec, self.materials.index)
        self.walls.update(self.time)
        cap = self._wall_hist.shape[0]
        hist = np.zeros((cap, self.walls.count, laws.HISTORY_SLOTS))
        hist[:, :old_count] = self._wall_hist
        active = np.ones((cap, self.walls.count), np.uint8)
        active[:, :old_count] = self._wall_active
        self._wall_hist, self._wall_active = hist, active
        if self._lists_valid:
            self._update_wall_near()
        self._forces_valid = False

    def _grow_wall_history(self) -> None:
        cap = self.particles.capacity
        self._mesh_slots.grow(cap)
        if self._wall_hist.shape[0] < cap:
            grown = np.zeros((cap, self.walls.count, laws.HISTORY_SLOTS))
            grown[: self._wall_hist.shape[0]] = self._wall_hist
            self._wall_hist = grown
            active = np.ones((cap, self.walls.count), np.uint8)
            active[: self._wall_active.shape[0]] = self._wall_active
            self._wall_active = active

    # ------------------------------------------------------------------ bodies and meshes
    def _set_bodies(self, bodies: list[RigidBody]) -> None:
        names = [b.name for b in bodies]
        if len(set(names)) != len(names):
            raise ValueError(f"bodies: names must be unique, got {names}")
        self.bodies = bodies
        if bodies and not self._mesh_slots.enabled:  # the slots exist only while there are bodies
            self._mesh_slots = mesh_contact.MeshContactState(self.particles.capacity, enabled=True)
        local, tri_body, tri_edges, tri_vertices, edge_vertices = [], [], [], [], []
        v_off = e_off = 0
        for b_index, body in enumerate(bodies):
            for m in body.meshes:
                local.append(m.vertices[m.triangles])
                tri_body.append(np.full(m.triangle_count, b_index, np.int64))
                tri_edges.append(m.triangle_edges + e_off)
                tri_vertices.append(m.triangles + v_off)
                edge_vertices.append(m.edges + v_off)
                v_off += len(m.vertices)
                e_off += len(m.edges)
        self._body_material = np.array([self.materials.index(b.material) for b in bodies], np.int32)
        if local:
            self._tri_local = np.ascontiguousarray(np.concatenate(local))
            self._tri_body = np.concatenate(tri_body)
            self._tri_edges = np.ascontiguousarray(np.concatenate(tri_edges))
            self._tri_vertices = np.ascontiguousarray(np.concatenate(tri_vertices))
            self._edge_vertices = np.ascontiguousarray(np.concatenate(edge_vertices))
        else:
            self._tri_local = np.zeros((0, 3, 3))
            self._tri_body = np.zeros(0, np.int64)
            self._tri_edges = np.zeros((0, 3), np.int64)
            self._tri_vertices = np.zeros((0, 3), np.int64)
            self._edge_vertices = np.zeros((0, 2), np.int64)
        self._tri_world = self._tri_local.copy()
        counts = np.bincount(self._tri_body, minlength=len(bodies)) if len(bodies) else np.zeros(0, np.int64)
        ends = np.cumsum(counts)
        self._body_rows = [slice(int(e - c), int(e)) for c, e in zip(counts, ends)]
        self._mesh_scratch = mesh_contact.mesh_scratch(len(self._tri_local))
        self._body_arrays = np.zeros((4, len(bodies), 3))  # position, velocity, omega, reference point
        self._body_force = np.zeros((len(bodies), 3))
        self._body_torque = np.zeros((len(bodies), 3))
        self._body_load_sum = np.zeros((len(bodies), 6))
        self._body_load_steps = 0
        self._posed = None
        self._tri_grid = None
        self._tri_grid_box = None    # particle-centre box a subset grid is valid for (None: full grid)
        self._array_pose = None      # (indices, positions, quaternions, velocities, omegas, rotations)
        self._body_reference_local = (np.array([b.reference_point for b in bodies]).reshape(-1, 3)
                                      if bodies else np.zeros((0, 3)))
        self._apply_motions()
        self._update_meshes()

    def _apply_motions(self) -> None:
        """Move every body with a prescribed motion to the current time (`RigidBody.apply_motion`, for
        all of them at once): the motions' transforms one by one, the states from them in one
        compiled call (`body_poses.motion_states`), stored as `set_body_states` stores them; the mesh
        update waits for the step's `_update_meshes` (one compiled re-posing call)."""
        rows = [k for k, b in enumerate(self.bodies) if b.motion is not None]
        if not rows:
            return
        n = len(rows)
        r, d, omega, d_dot = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
        x0, r0 = np.empty((n, 3)), np.empty((n, 3, 3))
        for j, k in enumerate(rows):
            body = self.bodies[k]
            r[j], d[j], omega[j], d_dot[j] = body.motion.transform(self.time)
            x0[j], r0[j] = body.initial_pose
        position, quaternion, velocity, rotation = np.empty((n, 3)), np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 3, 3))
        if not body_poses.motion_states(r, d, omega, d_dot, x0, r0, position, quaternion, velocity, rotation):
            raise ValueError(f"motions at t = {self.time} s give non-finite body states for the bodies "
                             f"{[self.bodies[k].name for k in rows]}; allowed: finite transforms")
        in_hook, self._in_hook = self._in_hook, True
        try:
            self._store_body_states(np.asarray(rows, np.int64), position, quaternion, velocity, omega, rotation)
        finally:
            self._in_hook = in_hook

    def set_body_states(self, positions, quaternions, velocities, angular_velocities, indices=None,
                        at_reference_point: bool = False) -> None:
        """Set pose and twist of many bodies at once (vectorised door for machine models).

        positions [n, 3] (m), quaternions [n, 4] (w, x, y, z; normalised here), velocities [n, 3]
        (m/s), angular_velocities [n, 3] (rad/s), world frame, for the bodies `indices` [n] (rows of
        `self.bodies`; default all, in order). at_reference_point: the positions and velocities are
        those of each body's reference point (as machine models report them, like
        `RigidBody.set_reference_state`); otherwise of the body origin. The bodies' attributes are
        set (as views of fresh arrays); the world triangles follow at the step's mesh update in one
        compiled call (at once when called outside a step)."""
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
            offset = np.einsum("nij,nj->ni", rot, self._body_reference_local[idx])
            x -= offset
            v -= np.cross(w, offset)
        self._store_body_states(idx, x, q, v, w, rot)

    def _store_body_states(self, idx, x, q, v, w, rot) -> None:
        """The checked states of `set_body_states` (rot: the matrices of the unit quaternions q) into
        the bodies, and the mesh update (at the step's `_update_meshes` while in a step)."""
        bodies = self.bodies
        for j, k in enumerate(idx.tolist()):
            b = bodies[k]
            b.position, b.quaternion, b.velocity, b.angular_velocity = x[j], q[j], v[j], w[j]
        self._array_pose = (idx, x, q, v, w, rot)
        if not self._in_hook:
            self._update_meshes()

    def _update_meshes_from_arrays(self, pending) -> None:
        """`_update_meshes` after `set_body_states`: the array rows directly, other bodies as usual."""
        idx, x, q, v, w, rot = pending
        nb = len(self.bodies)
        poses = np.empty((nb, 7))
        rot_all = np.empty((nb, 3, 3))
        arrays = self._body_arrays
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
        arrays[3] = poses[:, :3] + np.einsum("nij,nj->ni", rot_all, self._body_reference_local)
        moved = np.ones(nb, np.bool_) if self._posed is None else np.any(poses != self._posed, axis=1)
        if not moved.any() and self._tri_grid is not None:
            return
        if len(self._tri_local):
            body_poses.pose_triangles(self._tri_local, self._tri_body, moved, rot_all, poses[:, :3], self._tri_world)
        self._posed = poses
        self._tri_grid = None

    def _update_meshes(self) -> None:
        """World triangles and body arrays from the bodies' current poses; regrid when any moved."""
        if not self.bodies:
            return
        pending, self._array_pose = self._array_pose, None
        if pending is not None:
            self._update_meshes_from_arrays(pending)
            return
        poses = np.array([np.r_[b.position, b.quaternion] for b in self.bodies])
        moved = self._posed is None or not np.array_equal(poses, self._posed)
        for k, b in enumerate(self.bodies):
            self._body_arrays[0, k] = b.position
            self._body_arrays[1, k] = b.velocity
            self._body_arrays[2, k] = b.angular_velocity
            self._body_arrays[3, k] = b.reference_point_world()
        if not moved and self._tri_grid is not None:
            return
        for k, b in enumerate(self.bodies):
            rows = self._body_rows[k]  # a body's triangles are contiguous
            if rows.stop > rows.start and (self._posed is None or not np.array_equal(poses[k], self._posed[k])):
                self._tri_world[rows] = self._tri_local[rows] @ b.rotation.T + b.position
        self._posed = poses
        self._tri_grid = None  # rebuilt lazily with the current largest radius

    def _ensure_triangle_grid(self) -> None:
        """Triangle grid for the mesh kernel. When the particles occupy a small part of the meshes'
        extent (an elevator with bulk only in the boot), only the triangles that reach into the
        particles' bounding box (grown by the largest radius and a margin of two cells) are binned,
        and the grid is rebuilt once a particle centre leaves that box (grown by the margin)."""
        if not len(self._tri_local):
            return
        p = self.particles
        if self._tri_grid is not None and (self._tri_grid_box is None or p.count == 0):
            return
        if p.count:
            x_lo, x_hi, r_max = body_poses.centre_box_and_largest_radius(p.position, p.radius)
            box = self._tri_grid_box
            if self._tri_grid is not None and np.all(x_lo >= box[0]) and np.all(x_hi <= box[1]):
                return
        r_max = float(r_max) if p.count else 1e-3
        cell_size = max(2.0 * r_max, 1e-6)
        tri = self._tri_world
        subset, box = None, None
        if p.count:
            margin = 2.0 * cell_size
            lo, hi = x_lo - margin, x_hi + margin
            near = body_poses.triangles_near_box(tri, lo - r_max, hi + r_max)
            if near.sum() < SUBSET_GRID_FRACTION * len(tri):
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
        self._tri_grid = (origin, cell, dims, start, items)
        self._tri_grid_box = box

    def attach_particles(self, ids, body_name: str) -> None:
        """Carry the particles with persistent `ids` rigidly with body `body_name`: each step their
        position, velocity and angular velocity follow the body, and their contact loads (without
        gravity, which belongs to the machine) are added to the body's loads."""
        k = [b.name for b in self.bodies].index(self.body(body_name).name)
        body = self.bodies[k]
        ids = np.atleast_1d(np.asarray(ids, np.int64))
        rows = self._rows_of(ids)
        offsets = (self.particles.position[rows] - body.position) @ body.rotation
        self._attached_ids = np.r_[self._attached_ids, ids]
        self._attached_body = np.r_[self._attached_body, np.full(len(ids), k)]
        self._attached_offset = np.r_[self._attached_offset, offsets]
        self._move_attached()

    def _rows_of(self, ids: np.ndarray) -> np.ndarray:
        where = {int(v): r for r, v in enumerate(self.particles.ids)}
        missing = [int(i) for i in ids if int(i) not in where]
        if missing:
            raise KeyError(f"particles with ids {missing} are not in the simulation")
        return np.array([where[int(i)] for i in ids], np.int64)

    def _attached_rows(self) -> np.ndarray:
        # Rows change only when particles are re-sorted, inserted or deleted (a rebuild).
        key = (self.rebuilds, self.particles.count, len(self._attached_ids))
        if getattr(self, "_attached_rows_key", None) != key:
            self._attached_rows_cache = self._rows_of(self._attached_ids)
            self._attached_rows_key = key
        return self._attached_rows_cache

    def _move_attached(self) -> None:
        if not len(self._attached_ids):
            return
        p = self.particles
        rows = self._attached_rows()
        for r, k, off in zip(rows, self._attached_body, self._attached_offset):
            b = self.bodies[k]
            x = b.position + b.rotation @ off
            p.position[r] = x
            p.velocity[r] = b.point_velocity(x)
            p.angular_velocity[r] = b.angular_velocity

    def _attached_loads(self) -> None:
        if not len(self._attached_ids):
            return
        p = self.particles
        rows = self._attached_rows()
        for r, k in zip(rows, self._attached_body):
            b = self.bodies[k]
            f = p.force[r] - p.mass[r] * self.gravity
            b.force = b.force + f
            b.torque = b.torque + np.cross(p.position[r] - b.reference_point_world(), f) + p.torque[r]

    def body_load_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Contact loads of all bodies from the last evaluation: force [B, 3] (N) and torque [B, 3]
        (N m, about each body's reference point), rows as `self.bodies` (live arrays: copy to keep)."""
        return self._body_force, self._body_torque

    @property
    def friction_convention(self) -> int:
        """Kernel code of `contact.friction_convention` (read each step, so the setting may change between steps)."""
        return laws.FRICTION_CONVENTIONS[self.contact.friction_convention]

    def take_mean_body_loads(self) -> np.ndarray:
        """Mean force [N] and torque [N m] of each body [B, 6] over the steps since the last call."""
        mean = self._body_load_sum / max(self._body_load_steps, 1)
        self._body_load_sum[:] = 0.0
        self._body_load_steps = 0
        return mean

    def body(self, name: str) -> RigidBody:
        """The body called `name`."""
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(f"body {name!r} is not defined; bodies: {', '.join(b.name for b in self.bodies) or 'none'}")

    # ------------------------------------------------------------------ time step
    def _smallest_contacts(self):
        """(material k, its smallest radius [m], partner material, R* [m], m* [kg]) for the
        smallest particle of each material present against an equal sphere of each material and the
        walls: the stiffest, fastest contacts the time-step estimates look at."""
        p = self.particles
        for k in np.unique(p.material):
            mat = self.materials.materials[k]
            r_min = float(p.radius[p.material == k].min())
            m_min = mat.density * 4.0 / 3.0 * math.pi * r_min ** 3
            partners = [(int(k2), r_min, m_min) for k2 in np.unique(p.material)]
            partners += [(int(wm), math.inf, math.inf) for wm in np.unique(self.walls.material)]
            for k2, r2, m2 in partners:
                r_eff = r_min * r2 / (r_min + r2) if math.isfinite(r2) else r_min
                yield int(k), r_min, k2, r_eff, effective_mass(m_min, m2)

    def time_step_estimates(self) -> tuple[float, float]:
        """(Rayleigh time [s], shortest contact duration [s]) of the particles present, at the largest
        expected impact speed (`max_impact_speed`, default from gravity over the domain height)."""
        if self.particles.count == 0:
            return math.inf, math.inf
        speed = self.max_impact_speed or self.default_impact_speed()
        rayleigh = math.inf
        contact = math.inf
        for k, r_min, k2, r_eff, m_eff in self._smallest_contacts():
            mat = self.materials.materials[k]
            rayleigh = min(rayleigh, rayleigh_time(r_min, mat.density, mat.shear, mat.poisson_ratio))
            if self.normal_model == laws.NORMAL_HERTZ:
                contact = min(contact, hertz_contact_time(m_eff, r_eff, self.table[k, k2, laws.COL_YOUNG], speed))
            else:
                contact = min(contact, hooke_contact_time(m_eff, self.contact.hooke_normal_stiffness))
        return rayleigh, contact

    def sticking_critical_step(self) -> float:
        """Critical step [s] of the stiffest sticking tangential mode (`sticking_mode_critical_step`):
        the contacts of `_smallest_contacts` at the overlap of a Hertz impact at the largest expected
        impact speed (the stiffest a contact gets); pairs without friction cannot stick and are left
        out. inf without particles."""
        if self.particles.count == 0:
            return math.inf
        speed = self.max_impact_speed or self.default_impact_speed()
        critical = math.inf
        for k, _, k2, r_eff, m_eff in self._smallest_contacts():
            row = self.table[k, k2]
            if row[laws.COL_FRICTION] <= 0.0:
                continue
            if self.normal_model == laws.NORMAL_HERTZ:
                root = math.sqrt(r_eff * hertz_impact_overlap(m_eff, r_eff, row[laws.COL_YOUNG], speed))
                k_t = 8.0 * row[laws.COL_SHEAR] * root
                gamma_t = row[laws.COL_GAMMA_T] * math.sqrt(m_eff * root)
            else:
                k_t = row[laws.COL_KT_HOOKE]
                gamma_t = -2.0 * row[laws.COL_BETA] * math.sqrt(k_t * m_eff)
            critical = min(critical, sticking_mode_critical_step(m_eff, k_t, gamma_t))
        return critical

    def default_impact_speed(self) -> float:
        """Largest expected impact speed [m/s]: free fall over the domain height, the fastest initial
        particle and wall speeds, at least 1 m/s."""
        lo, hi = self.domain
        height = float(np.dot(hi - lo, np.abs(self.gravity)) / max(np.linalg.norm(self.gravity), 1e-30))
        fall = math.sqrt(2.0 * np.linalg.norm(self.gravity) * max(height, 0.0))
        v_part = float(np.sqrt(np.max(np.sum(self.particles.velocity ** 2, axis=1), initial=0.0)))
        v_wall = 0.0
        for spec_motion, row in zip(self.walls.motions, self.walls.geometry0):
            v_wall = max(v_wall, float(np.linalg.norm(spec_motion.velocity)))
            v_wall = max(v_wall, abs(spec_motion.angular_velocity) * row[11])
        return max(1.0, fall, v_part, v_wall)

    def check_time_step(self) -> str:
        """Warn when dt is above a safe fraction of the estimates; refuse (TimeStepError) when above the
        estimate itself, unless `allow_unsafe_time_step`. Returns the report text."""
        rayleigh, contact = self.time_step_estimates()
        if not math.isfinite(rayleigh):
            return "no particles: time step not assessed"
        level, text = assess_time_step(self.dt, rayleigh, contact, self.sticking_critical_step())
        if level == "refuse" and not self.allow_unsafe_time_step:
            raise TimeStepError(text + "; lower time.step or set time.allow_unsafe_step: true")
        if level != "ok":
            warnings.warn(text, TimeStepWarning, stacklevel=2)
        return text

    # ------------------------------------------------------------------ neighbour list
    def _default_skin(self) -> float:
        return 0.4 * float(self.particles.radius.max(initial=0.0))

    def rebuild(self) -> None:
        """Delete particles outside the domain or in deletion regions, sort the rest by cell, rebuild
        the Verlet list and carry the contact history over."""
        p = self.particles
        if self.skin is None and p.count:
            self.skin = self._default_skin()  # fixed by the first particles present
        n = p.count
        x = p.position
        lo, hi = self.domain
        inside, box_lo, box_hi = neighbours.inside_box(x, lo, hi)
        keep = inside.copy()
        if not inside.all():
            self.lost_mass += float(p.mass[~inside].sum())
            self.lost_count += int((~inside).sum())
        deleted = False
        for region in self.deletion_regions:
            hit = region.region.contains(x) & keep
            if hit.any():
                region.deleted_mass += float(p.mass[hit].sum())
                region.deleted_count += int(hit.sum())
                keep &= ~hit
                deleted = True
        n_kept = int(keep.sum())
        if deleted and n_kept:
            box_lo, box_hi = x[keep].min(axis=0), x[keep].max(axis=0)
        r_max = float(p.radius.max(initial=0.0))
        skin = self.skin or 0.0
        cutoff = max(2.0 * r_max + skin, 1e-9)
        origin, cell_size, dims = neighbours.grid_for_box(box_lo, box_hi, n_kept, cutoff / neighbours.CELL_REACH)
        cells = neighbours.cell_indices(x, origin, cell_size, dims)
        order, cell_start = neighbours.counting_sort(cells, keep, int(np.prod(dims)))

        n_listed = len(self._offsets) - 1 if self._lists_valid else 0
        if self._lists_valid:
            old_offsets = self._offsets
            old_partner_ids = p.ids[self._partners]
            old_hist = self._pair_hist
        else:
            old_offsets = np.zeros(n + 1, np.int64)
            old_partner_ids = np.zeros(0, np.int64)
            old_hist = np.zeros((0, laws.HISTORY_SLOTS))
        n_keep = len(order)
        permute_rows(self._wall_hist, order)
        permute_rows(self._wall_active, order)
        if self.bodies:
            self._mesh_slots.permute(order)
        p.permute(order, n_keep)
        self._offsets, self._partners = neighbours.build_pairs(p.position, p.radius, p.ids, cells[order],
                                                               cell_start, dims, skin)
        self._pair_hist = np.zeros((len(self._partners), laws.HISTORY_SLOTS))
        old_row_of = np.where(order < n_listed, order, -1)  # inserted particles have no old row
        neighbours.transfer_history(old_row_of, self._offsets, self._partners, p.ids, old_offsets,
                                    old_partner_ids, old_hist, self._pair_hist)
        self._index_pairs(n_keep)
        self._x_ref = p.position.copy()
        self._displacement2 = np.zeros(n_keep)
        self._owner_contacts = np.zeros(n_keep, np.int32)
        self._owner_max_overlap = np.zeros(n_keep)
        self._wall_contacts = np.zeros(n_keep, np.int32)
        self._wall_max_overlap = np.zeros(n_keep)
        self._mesh_contacts = np.zeros(n_keep, np.int32)
        self._mesh_max_overlap = np.zeros(n_keep)
        self._update_wall_near()
        self._lists_valid = True
        self._rebuild_due = False
        self._tri_grid = None if r_max * 2.0 > (self._tri_grid[1] if self._tri_grid else np.inf) else self._tri_grid
        self.rebuilds += 1

    def _index_pairs(self, n: int) -> None:
        """Pair blocks, reverse index and load rows of the current list of n particles."""
        self._pair_block_rows = 1 if self._keep_pair_forces else neighbours.pair_block_rows(n)
        self._rev_offsets, self._rev_slot = neighbours.reverse_index(self._offsets, self._partners, n,
                                                                     self._pair_block_rows)
        self._partner_loads = np.zeros((int(self._rev_offsets[-1]), 6))
        self._pair_forces_fresh = False  # partner_loads hold every pair's force once evaluated so
        self._pair_active = np.ones(len(self._partners), np.uint8)  # the first evaluation clears what is not in contact

    @property
    def keep_pair_forces(self) -> bool:
        """Whether every pair's force is kept for `pair_contact_forces` (slower: all partner loads
        then go through the reverse index). Takes effect from the next load evaluation."""
        return self._keep_pair_forces

    @keep_pair_forces.setter
    def keep_pair_forces(self, keep: bool) -> None:
        keep = bool(keep)
        if keep != self._keep_pair_forces:
            self._keep_pair_forces = keep
            if self._lists_valid:
                self.rebuild()  # as force_rebuild: the loads of the current step stay as they are

    def _update_wall_near(self) -> None:
        """Walls each particle may touch before the next rebuild, from the positions of the last
        build (every particle stays within skin/2 of them)."""
        w = self.walls
        self._wall_near = np.zeros(len(self._x_ref), np.int32)
        near_wall_masks(self._x_ref, self.particles.radius, w.kind, w.geometry, w.translating(),
                              float(self.skin or 0.0), self._wall_near)

    def _needs_rebuild(self) -> bool:
        if not self._lists_valid or self._rebuild_due:
            return True
        if self.particles.count and self._displacement2.max() > (0.5 * (self.skin or 0.0)) ** 2:
            return True
        for region in self.deletion_regions:
            if region.region.contains(self.particles.position).any():
                return True
        return False

    # ------------------------------------------------------------------ loads and step
    def compute_forces(self, finish: int = kernels.FINISH_NONE) -> None:
        """Loads on all particles at the current positions and velocities. `finish` (used by the
        step loop) also integrates once the loads are complete: kernels.FINISH_KICK gives the second
        half kick, kernels.FINISH_KICK_DRIFT also the next step's half kick and drift."""
        p = self.particles
        c = self.contact
        meshes = len(self._tri_local) > 0
        model = laws.contact_model_of(c)  # per evaluation: friction_convention may change between steps
        kernels.pair_forces(p.position, p.velocity, p.angular_velocity, p.radius, p.mass, p.inertia, p.material,
                            self.gravity, self._offsets, self._partners, self._pair_hist, self.table, self.dt,
                            model, self._pair_block_rows, self._rev_slot, self._partner_loads, self._pair_active,
                            self._owner_contacts, self._owner_max_overlap, p.force, p.torque)
        self._pair_forces_fresh = self._keep_pair_forces
        w = self.walls
        kernels.gather_forces(p.position, p.velocity, p.angular_velocity, p.radius, p.mass, p.inertia, p.material,
                              self._rev_offsets, self._partner_loads, w.kind, w.geometry, w.motion, w.material,
                              self._wall_hist, self._wall_active, self.table, self.dt,
                              model, p.force, p.torque, self._wall_contacts, self._wall_max_overlap,
                              kernels.FINISH_NONE if meshes else finish, self._x_ref, self._displacement2,
                              self._wall_near)
        if meshes:
            self._ensure_triangle_grid()
            origin, cell, dims, start, items = self._tri_grid
            ms = self._mesh_slots
            overflow = np.zeros(1, np.int64)
            mesh_contact.mesh_forces(
                p.position, p.velocity, p.angular_velocity, p.radius, p.mass, p.inertia, p.material,
                self._tri_world, self._tri_body, self._tri_edges, self._tri_vertices, self._edge_vertices,
                self._body_material, self._body_arrays[0], self._body_arrays[1], self._body_arrays[2],
                origin, cell, dims, start, items, ms.body, ms.normal, ms.history, ms.force, ms.point,
                self.table, self.dt, model, p.force, p.torque, self._mesh_contacts,
                self._mesh_max_overlap, overflow,
                *self._mesh_scratch)
            if overflow[0]:
                raise RuntimeError("a particle touches more mesh features than the engine holds "
                                   f"({mesh_contact.MESH_SLOTS} contacts, {mesh_contact.MAX_CANDIDATES} "
                                   "candidate triangles): coarsen the mesh near the particles")
            if finish != kernels.FINISH_NONE:
                kernels.finish_step(p.position, p.velocity, p.angular_velocity, p.force, p.torque, p.mass,
                                    p.inertia, self.dt, finish, self._x_ref, self._displacement2)
        if self.bodies:
            mesh_contact.body_loads(self._mesh_slots.body, self._mesh_slots.force, self._mesh_slots.point,
                                    p.count, self._body_arrays[3], self._body_force, self._body_torque,
                                    self._mesh_contacts)
            for k, b in enumerate(self.bodies):
                b.force = self._body_force[k].copy()
                b.torque = self._body_torque[k].copy()
            self._attached_loads()
            for k, b in enumerate(self.bodies):
                self._body_force[k] = b.force
                self._body_torque[k] = b.torque
            self._body_load_sum[:, :3] += self._body_force
            self._body_load_sum[:, 3:] += self._body_torque
            self._body_load_steps += 1
        self._forces_valid = True

    def prepare(self) -> None:
        """Build lists and loads for the current state (done by the first step if needed)."""
        if not self._lists_valid or self._rebuild_due:
            self.rebuild()
            self._forces_valid = False
        if not self._forces_valid:
            self.compute_forces()

    def step(self, steps: int = 1) -> None:
        """Advance `steps` time steps of dt (small systems run on one thread: waking a second one
        costs more than it saves; results do not depend on the thread count)."""
        threads = numba.get_num_threads()
        if threads > 1 and self.particles.count < SERIAL_BELOW:
            numba.set_num_threads(1)
            try:
                self._step(steps)
            finally:
                numba.set_num_threads(threads)
        else:
            self._step(steps)

    def _step(self, steps: int) -> None:
        self.prepare()
        p = self.particles
        drifted = False  # the previous step's load kernel did this step's half kick and drift
        for s in range(steps):
            if not drifted:
                kernels.kick_drift(p.position, p.velocity, p.angular_velocity, p.force, p.torque, p.mass,
                                   p.inertia, self.dt, self._x_ref, self._displacement2)
            self.step_count += 1
            self.time = self.step_count * self.dt
            self.walls.update(self.time)
            if self.bodies:
                self._apply_motions()
                if self.body_state_hook is not None:
                    self._in_hook = True
                    try:
                        self.body_state_hook(self, self.time)
                    finally:
                        self._in_hook = False
                self._update_meshes()
                self._move_attached()
            for ins in self.insertions:
                if ins.due(self.time):
                    self._insert_batch(ins)
            if self._needs_rebuild():
                self.rebuild()
                p = self.particles
            # The second half kick is fused into the load kernels; so is the next step's half kick and
            # drift unless this is the last step of the call (the state must then be at a step
            # boundary) or particles are carried by bodies (their loads and velocities are set after
            # the kick, from positions at this step).
            drifted = s < steps - 1 and not len(self._attached_ids)
            self.compute_forces(kernels.FINISH_KICK_DRIFT if drifted else kernels.FINISH_KICK)
            if len(self._attached_ids):
                self._move_attached()  # carried particles keep the body's velocity

    def _insert_batch(self, ins: RateInsertion) -> None:
        density = self.materials.materials[self.materials.index(ins.material)].density
        positions, d = ins.batch(self.time, density, self.particles.position, self.particles.radius)
        if len(d):
            self.insert_spheres(positions, d, ins.material, np.broadcast_to(np.asarray(ins.velocity, float),
                                                                         positions.shape))

    def force_rebuild(self) -> None:
        """Rebuild the neighbour list now (history is carried over; the loads of the current step
        stay as they are, they move with their particles)."""
        self.prepare()
        self.rebuild()

    # ------------------------------------------------------------------ results
    def diagnostics(self) -> Diagnostics:
        """Summary of the current state."""
        self.prepare()
        p = self.particles
        n = p.count
        max_ratio = 0.0
        contacts = 0
        if n:
            max_ratio = float(max(self._owner_max_overlap.max(), self._wall_max_overlap.max(),
                                  self._mesh_max_overlap.max(initial=0.0)))
            contacts = int(self._owner_contacts.sum() + self._wall_contacts.sum() + self._mesh_contacts.sum())
        return Diagnostics(time=self.time, step=self.step_count, particles=n, kinetic_energy=p.kinetic_energy(),
                           max_overlap_ratio=max_ratio, contacts=contacts, neighbour_rebuilds=self.rebuilds,
                           deleted_mass=sum(r.deleted_mass for r in self.deletion_regions),
                           inserted_mass=sum(i.inserted_mass for i in self.insertions))

    def pair_contact_forces(self) -> np.ndarray:
        """Force [N] on the owner of each particle pair in contact at the last load evaluation [K, 3].
        Needs `keep_pair_forces` set before that evaluation."""
        self.prepare()
        if not (self._keep_pair_forces and self._pair_forces_fresh):
            raise RuntimeError("pair_contact_forces needs the per-pair forces: set sim.keep_pair_forces = True "
                               "before the steps whose forces you want (default False, faster)")
        return self._partner_loads[self._rev_slot[self._pair_active.astype(bool)], :3]

    def pair_contact_count(self) -> int:
        """Number of particle-particle contacts at the last load evaluation."""
        self.prepare()
        return int(self._owner_contacts.sum()) if self.particles.count else 0

    def total_wall_contacts(self) -> int:
        """Number of particle-wall contacts (analytic walls and meshes) at the last load evaluation."""
        return int(self._wall_contacts.sum() + self._mesh_contacts.sum())

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict[str, np.ndarray]:
        """Everything that determines the future of the run (for exact restarts)."""
        self.prepare()
        n = self.particles.count
        d = self.particles.to_dict()
        d.update({
            "time": np.array(self.time), "step_count": np.array(self.step_count), "rebuilds": np.array(self.rebuilds),
            "skin": np.array(np.nan if self.skin is None else self.skin), "lost_mass": np.array(self.lost_mass), "lost_count": np.array(self.lost_count),
            "lists/offsets": self._offsets, "lists/partners": self._partners, "lists/pair_hist": self._pair_hist,
            "lists/x_ref": self._x_ref, "lists/displacement2": self._displacement2,
            "walls/history": self._wall_hist[:n],
            "deletion/mass": np.array([r.deleted_mass for r in self.deletion_regions]),
            "deletion/count": np.array([r.deleted_count for r in self.deletion_regions]),
            "diag/owner_contacts": self._owner_contacts, "diag/owner_max_overlap": self._owner_max_overlap,
            "diag/wall_contacts": self._wall_contacts, "diag/wall_max_overlap": self._wall_max_overlap,
            "diag/mesh_contacts": self._mesh_contacts, "diag/mesh_max_overlap": self._mesh_max_overlap,
        })
        for name, arr in self._mesh_slots.arrays().items():
            d[f"mesh_slots/{name}"] = arr[:n]
        d["insertions/state"] = np.array([[i.inserted_mass, i.inserted_count, i.batches] for i in self.insertions],
                                         dtype=float).reshape(-1, 3)
        for k, b in enumerate(self.bodies):
            d[f"bodies/{k}/state"] = np.r_[b.position, b.quaternion, b.velocity, b.angular_velocity]
            d[f"bodies/{k}/loads"] = np.r_[b.force, b.torque]
        d["bodies/load_sum"] = self._body_load_sum.copy()
        d["attached/ids"] = self._attached_ids
        d["attached/body"] = self._attached_body
        d["attached/offset"] = self._attached_offset
        d["bodies/load_steps"] = np.array(self._body_load_steps)
        return d

    def load_state_dict(self, d: dict[str, np.ndarray]) -> None:
        """Restore a `state_dict`; the next step continues exactly as the original run would."""
        self.particles = ParticleState.from_dict(d)
        n = self.particles.count
        self.time = float(d["time"])
        self.step_count = int(d["step_count"])
        self.rebuilds = int(d["rebuilds"])
        self.skin = None if np.isnan(d["skin"]) else float(d["skin"])
        self.lost_mass = float(d["lost_mass"])
        self.lost_count = int(d["lost_count"])
        self._wall_hist = np.zeros((self.particles.capacity, self.walls.count, laws.HISTORY_SLOTS))
        self._wall_hist[:n] = d["walls/history"]
        self._wall_active = np.ones((self.particles.capacity, self.walls.count), np.uint8)
        self._offsets = d["lists/offsets"].copy()
        self._partners = d["lists/partners"].astype(neighbours.INDEX, copy=True)
        self._pair_hist = d["lists/pair_hist"].copy()
        self._x_ref = d["lists/x_ref"].copy()
        self._displacement2 = d["lists/displacement2"].copy()
        for r, m, c in zip(self.deletion_regions, d["deletion/mass"], d["deletion/count"]):
            r.deleted_mass = float(m)
            r.deleted_count = int(c)
        self._index_pairs(n)
        self._owner_contacts = d["diag/owner_contacts"].astype(np.int32)
        self._owner_max_overlap = d["diag/owner_max_overlap"].copy()
        self._wall_contacts = d["diag/wall_contacts"].astype(np.int32)
        self._wall_max_overlap = d["diag/wall_max_overlap"].copy()
        self._mesh_contacts = d["diag/mesh_contacts"].astype(np.int32)
        self._mesh_max_overlap = d["diag/mesh_max_overlap"].copy()
        self._mesh_slots = mesh_contact.MeshContactState(self.particles.capacity, enabled=bool(self.bodies))
        if self._mesh_slots.enabled:
            for name, arr in self._mesh_slots.arrays().items():
                arr[:n] = d[f"mesh_slots/{name}"]
        for k, b in enumerate(self.bodies):
            st = d[f"bodies/{k}/state"]
            b.set_state(st[0:3], st[3:7], st[7:10], st[10:13])
            b.force, b.torque = d[f"bodies/{k}/loads"][:3].copy(), d[f"bodies/{k}/loads"][3:].copy()
        # Keys added later default to their empty values, so older checkpoints still load.
        self._body_load_sum = d.get("bodies/load_sum", np.zeros((len(self.bodies), 6))).copy()
        self._body_load_steps = int(d.get("bodies/load_steps", 0))
        self._attached_ids = d.get("attached/ids", np.zeros(0, np.int64)).copy()
        self._attached_body = d.get("attached/body", np.zeros(0, np.int64)).copy()
        self._attached_offset = d.get("attached/offset", np.zeros((0, 3))).copy()
        for ins, row in zip(self.insertions, d["insertions/state"]):
            ins.inserted_mass, ins.inserted_count, ins.batches = float(row[0]), int(row[1]), int(row[2])
        self._posed = None
        self._update_meshes()
        self._update_wall_near()
        self._lists_valid = True
        self._rebuild_due = False
        self.walls.update(self.time)
        # The loads of the last step are part of the particle state: no re-evaluation (it would
        # advance the tangential history a second time).
        self._forces_valid = True
