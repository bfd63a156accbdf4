"""The DEM simulation: the step loop, the neighbour-rebuild policy and the loads.

A `Simulation` holds three parts: the frozen `model` (`SimulationModel`: tables, contact-model codes,
gravity, domain, dt, walls, body triangles; dembody/engine/model.py), the `state` (`SimulationState`:
everything a checkpoint holds; dembody/engine/state.py) and the `meshes` (`BodyMeshes`: the bodies'
poses, world triangles and grid, carried particles and loads; dembody/engine/body_meshes.py). It is
built from Python or from a case file (`dembody.io.case`). One step (`step`):
1. `step_begin`: half kick with the old loads and drift (Eq. 95-105), time advance, walls move to the
   new time, bodies take their prescribed motions;
2. (a machine model may set body states here: `set_body_states`, see dembody/coupling.py);
3. `step_finish`: meshes follow the bodies, rate insertions, neighbour rebuild if any particle moved
   more than half the skin (deletion and spatial sort then), pair loads, per-particle gathering with
   wall contacts and gravity, mesh contacts and body loads, second half kick.
"""

from __future__ import annotations

import contextlib
import os

import numba
import numpy as np
from scipy.spatial.transform import Rotation

from dembody.bodies import RigidBody
from dembody.engine import kernels, mesh_contact, neighbours, stability, time_step_check
from dembody.engine.body_meshes import BodyMeshes, rows_of
from dembody.engine.model import BodyTriangles, ContactSettings, SimulationModel
from dembody.engine.state import DeletionRegion, Diagnostics, PartAttribute, SimulationState
from dembody.engine.walls import Wall, WallArrays, build_wall_arrays, near_wall_masks
from dembody.materials import MaterialTable
from dembody.particles.distributions import SizeDistribution
from dembody.particles.insertion import RateInsertion, Region, diameters_for_target, pack_region
from dembody.particles.multisphere import MassProperties, Template, mass_properties
from dembody.physics.rigid_body import rotation_matrices

__all__ = ["ContactSettings", "DeletionRegion", "Diagnostics", "Simulation", "SERIAL_BELOW"]

# Particles: below this a step runs on one thread (DEMBODY_SERIAL_BELOW=0 keeps all threads, for tests).
SERIAL_BELOW = int(os.environ.get("DEMBODY_SERIAL_BELOW", "2000"))


class Simulation:
    """A DEM simulation of spheres with analytic walls and bodies carrying meshes.

    materials: the material table; contact: model settings; dt [s]; gravity [m/s^2];
    domain (lower, upper) [m]: particles leaving it are removed (counted as lost);
    skin [m]: Verlet skin (default 0.4 x the largest radius, set at the first insertion).
    Parts: `model` (frozen), `state` (checkpointed), `meshes` (bodies); the attributes below read them.
    """

    materials, contact, table, dt, gravity, domain = (PartAttribute("model") for _ in range(6))
    normal_model, rolling_model, friction_convention = (PartAttribute("model") for _ in range(3))
    particles, time, step_count, rebuilds, skin, lost_mass, lost_count = (PartAttribute("state") for _ in range(7))

    def __init__(self, materials: MaterialTable, contact: ContactSettings | None = None, dt: float = 5e-5,
                 gravity=(0.0, 0.0, -9.81), domain=((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0)),
                 walls: list[Wall] | None = None, skin: float | None = None,
                 deletion_regions: list[DeletionRegion] | None = None,
                 max_impact_speed: float | None = None, allow_unsafe_time_step: bool = False,
                 bodies: list[RigidBody] | None = None, insertions: list[RateInsertion] | None = None) -> None:
        self.model = SimulationModel.build(materials, contact or ContactSettings(), dt, gravity, domain,
                                           list(walls or []), [])
        self.walls: WallArrays = build_wall_arrays(list(self.model.walls), materials.index)
        self.deletion_regions = list(deletion_regions or [])
        self.max_impact_speed = max_impact_speed
        self.allow_unsafe_time_step = allow_unsafe_time_step
        self.insertions = list(insertions or [])
        for ins in self.insertions:
            materials.index(ins.material)
        self.bodies: list[RigidBody] = list(bodies or [])
        self.state = self._new_state()
        self.state.skin = skin
        self._lists_valid = False     # the Verlet list matches the particles
        self._rebuild_due = False     # particles were added since the last build
        self._forces_valid = False    # the particles' loads belong to the current state
        self._keep_pair_forces = False
        self._pair_forces_fresh = False
        self._mid_step = False        # between step_begin and step_finish
        self._drifted = False         # the last step_finish did the next step's half kick and drift
        self.nonfinite_deleted = 0    # particles with a NaN/inf position removed as lost (engine/stability.py)
        self.set_bodies(self.bodies)

    def set_contact(self, contact: ContactSettings) -> None:
        """Use `contact` from the next step on: a new model with its pair table and codes (for
        comparison runs that restore one state under two conventions). The codes stay fixed while
        stepping: refused between `step_begin` and `step_finish`."""
        if self._mid_step:
            raise RuntimeError("set_contact: a step is begun; allowed: between steps")
        self.model = self.model.replace(contact=contact)

    @property
    def walls_spec(self) -> list[Wall]:
        """The analytic walls as specified (a copy; add walls with `add_walls`)."""
        return list(self.model.walls)

    def _new_state(self) -> SimulationState:
        return SimulationState.empty(self.walls.count, len(self.bodies), len(self.deletion_regions),
                                     len(self.insertions))

    # ------------------------------------------------------------------ set-up
    def insert_spheres(self, positions, diameters, material: str, velocity=None) -> None:
        """Add spheres at `positions` [m] with `diameters` [m] of `material` (name)."""
        k = self.materials.index(material)
        density = self.materials.materials[k].density
        rows = self.state.add_spheres(positions, 0.5 * np.asarray(diameters, float), density, k, velocity)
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

    def insert_clumps(self, template: Template, positions, material: str, quaternions=None, velocity=None,
                      angular_velocity=None) -> np.ndarray:
        """Add multisphere grains of `template` (dembody.particles.multisphere) of `material` (name):
        centres of mass at `positions` [n, 3] (m); `quaternions` [n, 4] (w, x, y, z) turn the
        template's frame into the world (default: none); `velocity` [m/s] and `angular_velocity`
        [rad/s] ([3] or [n, 3], world). Mass properties of the union at the material's density
        (`multisphere.mass_properties`). Returns the grains' persistent ids (dembody/engine/clumps.py)."""
        x = np.asarray(positions, float).reshape(-1, 3)
        n = len(x)
        k = self.materials.index(material)
        density = self.materials.materials[k].density
        props = self._clump_properties(template, density)
        frame = Rotation.from_matrix(props.principal_axes)   # principal frame -> template frame
        turn = Rotation.identity(n) if quaternions is None else Rotation.from_quat(
            np.asarray(quaternions, float).reshape(n, 4)[:, [1, 2, 3, 0]])
        principal = (turn * frame).as_quat()[:, [3, 0, 1, 2]]
        v = np.broadcast_to(np.asarray(0.0 if velocity is None else velocity, float), (n, 3))
        w = np.broadcast_to(np.asarray(0.0 if angular_velocity is None else angular_velocity, float), (n, 3))
        s = self.state
        grain_ids = s.clumps.add(np.full(n, props.mass), np.tile(props.principal_moments, (n, 1)), x, principal, v, w)
        offsets = (template.offsets - props.centre_of_mass) @ props.principal_axes   # principal frame
        world = np.einsum("nij,kj->nki", rotation_matrices(principal), offsets)       # [n, members, 3]
        members = (x[:, None, :] + world).reshape(-1, 3)
        radii = np.tile(template.radii, n)
        member_v = (v[:, None, :] + np.cross(w[:, None, :], world)).reshape(-1, 3)
        rows = s.add_spheres(members, radii, density, k, member_v)
        share = template.radii ** 3 / np.sum(template.radii ** 3) * props.mass
        p = s.particles
        p.mass[rows] = np.tile(share, n)
        p.inertia[rows] = 0.4 * p.mass[rows] * radii ** 2
        p.contact_mass[rows] = props.mass
        p.clump[rows] = np.repeat(grain_ids, template.count)
        p.clump_offset[rows] = np.tile(offsets, (n, 1))
        p.angular_velocity[rows] = np.repeat(w, template.count, axis=0)
        s.clumps.forget_rows()
        self._rebuild_due = True
        self._forces_valid = False
        return grain_ids

    def _clump_properties(self, template: Template, density: float) -> MassProperties:
        key = (template.name, template.offsets.tobytes(), template.radii.tobytes(), float(density))
        cache = self.__dict__.setdefault("_clump_cache", {})
        if key not in cache:
            cache[key] = mass_properties(template, density)
        return cache[key]

    def insert_packed_clumps(self, region: Region, template: Template, material: str, count: int, seed: int = 1,
                             velocity=(0.0, 0.0, 0.0)) -> np.ndarray:
        """`count` grains of `template` at random non-overlapping places in `region` (their bounding
        spheres packed like `insert_packed`) in random orientations (uniform, seeded). Returns their ids."""
        if int(count) != count or count < 0:
            raise ValueError(f"insert_packed_clumps: count = {count!r}; allowed: an integer >= 0")
        bounding = np.full(int(count), 2.0 * template.bounding_radius())
        centres = pack_region(region, bounding, seed, self.particles.position, self.particles.radius)
        props = self._clump_properties(template, self.materials.materials[self.materials.index(material)].density)
        # pack_region places the bounding spheres about the template origin: put the grains' centres there.
        turn = Rotation.random(int(count), random_state=np.random.default_rng(seed))
        com = centres + turn.apply(props.centre_of_mass)
        return self.insert_clumps(template, com, material, turn.as_quat()[:, [3, 0, 1, 2]], velocity)

    def add_walls(self, walls: list[Wall]) -> None:
        """Add analytic walls during a run (contacts with the existing walls keep their history)."""
        self.model = self.model.replace(walls=self.model.walls + tuple(walls))
        self.walls = build_wall_arrays(list(self.model.walls), self.materials.index)
        self.walls.update(self.time)
        self.state.set_wall_count(self.walls.count)
        if self._lists_valid:
            self._update_wall_near()
        self._forces_valid = False

    # ------------------------------------------------------------------ bodies
    def set_bodies(self, bodies: list[RigidBody]) -> None:
        """Make `bodies` (unique names) the simulation's bodies: their meshes join the model, their
        prescribed motions act from the current time, and their load sums start at zero."""
        self.model = self.model.replace(triangles=BodyTriangles.of(bodies, self.materials))
        self.bodies = bodies
        s = self.state
        if bodies and not s.mesh_slots.enabled:  # the slots exist only while there are bodies
            s.mesh_slots = mesh_contact.MeshContactState(s.particles.capacity, enabled=True)
        s.reset_bodies(len(bodies))
        self.meshes = BodyMeshes(bodies, self.model.triangles)
        self.apply_motions()

    def apply_motions(self) -> None:
        """Move the bodies with prescribed motions to the current time and their meshes with them."""
        self.meshes.apply_motions(self.time)
        self.meshes.update()

    def set_body_states(self, positions, quaternions, velocities, angular_velocities, indices=None,
                        at_reference_point: bool = False) -> None:
        """Set pose and twist of many bodies at once (vectorised door for machine models).

        positions [n, 3] (m), quaternions [n, 4] (w, x, y, z; normalised here), velocities [n, 3]
        (m/s), angular_velocities [n, 3] (rad/s), world frame, for the bodies `indices` [n] (rows of
        `self.bodies`; default all, in order). at_reference_point: the positions and velocities are
        those of each body's reference point (as machine models report them, like
        `RigidBody.set_reference_state`); otherwise of the body origin. The bodies' attributes are
        set (as views of fresh arrays); the world triangles follow in one compiled call, at
        `step_finish` when called between `step_begin` and it, else at once."""
        self.meshes.set_states(positions, quaternions, velocities, angular_velocities, indices, at_reference_point)
        if not self._mid_step:
            self.meshes.update()

    def update_meshes(self) -> None:
        """World triangles and body arrays from the bodies' current attributes (after setting them
        body by body with `RigidBody.set_state`; `set_body_states` and the steps do this themselves)."""
        self.meshes.update()

    def attach_particles(self, ids, body_name: str) -> None:
        """Carry the particles with persistent `ids` rigidly with body `body_name`: each step their
        position, velocity and angular velocity follow the body, and their contact loads (without
        gravity, which belongs to the machine) are added to the body's loads."""
        k = [b.name for b in self.bodies].index(self.body(body_name).name)
        self.meshes.attach(self.state, ids, k)

    def body_load_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Contact loads of all bodies from the last evaluation: force [B, 3] (N) and torque [B, 3]
        (N m, about each body's reference point), rows as `self.bodies` (live arrays: copy to keep)."""
        return self.meshes.force, self.meshes.torque

    def take_mean_body_loads(self) -> np.ndarray:
        """Mean force [N] and torque [N m] of each body [B, 6] over the steps since the last call."""
        s = self.state
        mean = s.body_load_sum / max(s.body_load_steps, 1)
        s.body_load_sum[:] = 0.0
        s.body_load_steps = 0
        return mean

    def body(self, name: str) -> RigidBody:
        """The body called `name`."""
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(f"body {name!r} is not defined; bodies: {', '.join(b.name for b in self.bodies) or 'none'}")

    # ------------------------------------------------------------------ time step
    def time_step_estimates(self) -> tuple[float, float]:
        """(Rayleigh time [s], shortest contact duration [s]): `time_step_check.time_step_estimates`."""
        return time_step_check.time_step_estimates(self.model, self.particles, self.walls, self.max_impact_speed)

    def sticking_critical_step(self) -> float:
        """Critical step [s] of the stiffest sticking tangential mode: `time_step_check.sticking_critical_step`."""
        return time_step_check.sticking_critical_step(self.model, self.particles, self.walls, self.max_impact_speed)

    def default_impact_speed(self) -> float:
        """Largest expected impact speed [m/s]: `time_step_check.default_impact_speed`."""
        return time_step_check.default_impact_speed(self.model, self.particles, self.walls)

    def check_time_step(self) -> str:
        """Warn when dt is above a safe fraction of the estimates; refuse (TimeStepError) when above the
        estimate itself, unless `allow_unsafe_time_step`. Returns the report text."""
        return time_step_check.check_time_step(self.model, self.particles, self.walls, self.max_impact_speed,
                                               self.allow_unsafe_time_step)

    # ------------------------------------------------------------------ neighbour list
    def rebuild(self) -> None:
        """Delete particles outside the domain or in deletion regions, sort the rest by cell, rebuild
        the Verlet list and carry the contact history over."""
        s = self.state
        self.nonfinite_deleted += stability.count_nonfinite_rows(s.particles.position)
        n_keep, r_max = s.rebuild_lists(self.domain, self.deletion_regions, self._lists_valid, bool(self.bodies))
        if s.clumps.count:
            s.clumps.prune(s.particles)   # grains deleted or lost whole; the member rows were sorted
        self._index_pairs(n_keep)
        self._update_wall_near()
        self._lists_valid = True
        self._rebuild_due = False
        self.meshes.drop_grid_coarser_than(2.0 * r_max)
        s.rebuilds += 1

    def _index_pairs(self, n: int) -> None:
        """Pair blocks, reverse index and load rows of the current list of n particles."""
        self.state.index_pairs(n, 1 if self._keep_pair_forces else neighbours.pair_block_rows(n))
        self._pair_forces_fresh = False  # partner_loads hold every pair's force once evaluated so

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
        s, w = self.state, self.walls
        s.wall_near = np.zeros(len(s.x_ref), np.int32)
        near_wall_masks(s.x_ref, s.particles.radius, w.kind, w.geometry, w.translating(), float(s.skin or 0.0),
                        s.wall_near)

    def _needs_rebuild(self) -> bool:
        s = self.state
        if not self._lists_valid or self._rebuild_due:
            return True
        if s.particles.count and s.displacement2.max() > (0.5 * (s.skin or 0.0)) ** 2:
            return True
        checked = [region for region in self.deletion_regions if region.remove_at == "step"]
        if not checked:
            return False
        x = s.clumps.test_positions(s.particles) if s.clumps.count else s.particles.position
        return any(region.region.contains(x).any() for region in checked)

    # ------------------------------------------------------------------ loads and step
    def compute_forces(self, finish: int = kernels.FINISH_NONE) -> None:
        """Loads on all particles at the current positions and velocities. `finish` (used by the
        step loop) also integrates once the loads are complete: kernels.FINISH_KICK gives the second
        half kick, kernels.FINISH_KICK_DRIFT also the next step's half kick and drift."""
        s, m, bm = self.state, self.model, self.meshes
        p = s.particles
        tri = m.triangles
        meshes = bm.has_triangles
        # The contact laws take contact_mass (a multisphere grain's mass for its members, else the mass).
        kernels.pair_forces(p.position, p.velocity, p.angular_velocity, p.radius, p.contact_mass, p.inertia,
                            p.material,
                            m.gravity, s.offsets, s.partners, s.pair_hist, m.table, m.dt,
                            m.contact_model, s.pair_block_rows, s.rev_slot, s.partner_loads, s.pair_active,
                            s.owner_contacts, s.owner_max_overlap, p.force, p.torque)
        self._pair_forces_fresh = self._keep_pair_forces
        w = self.walls
        kernels.gather_forces(p.position, p.velocity, p.angular_velocity, p.radius, p.contact_mass, p.inertia,
                              p.material,
                              s.rev_offsets, s.partner_loads, w.kind, w.geometry, w.motion, w.material,
                              s.wall_hist, s.wall_active, m.table, m.dt,
                              m.contact_model, p.force, p.torque, s.wall_contacts, s.wall_max_overlap,
                              kernels.FINISH_NONE if meshes else finish, s.x_ref, s.displacement2,
                              s.wall_near)
        if meshes:
            bm.ensure_grid(p)
            origin, cell, dims, start, items = bm.grid
            if bm.candidates < mesh_contact.scratch_candidates(0, s.mesh_slots.slots):
                self._grow_mesh_capacity(0, 0)  # slots grown elsewhere (a restored checkpoint)
            overflow = np.zeros(2, np.int64)
            overflow_rows = np.zeros(p.count, np.uint8)
            retry = False
            while True:
                ms = s.mesh_slots
                mesh_contact.mesh_forces(
                    p.position, p.velocity, p.angular_velocity, p.radius, p.contact_mass, p.inertia, p.material,
                    bm.tri_world, tri.body, tri.edges, tri.vertices, tri.edge_vertices, tri.surface_velocity,
                    tri.body_material, bm.body_arrays[0], bm.body_arrays[1], bm.body_arrays[2],
                    origin, cell, dims, start, items, ms.body, ms.normal, ms.history, ms.force, ms.point,
                    ms.rolling, m.table, m.dt, m.contact_model, p.force, p.torque, s.mesh_contacts,
                    s.mesh_max_overlap, overflow, overflow_rows, retry, *bm.scratch)
                if not overflow.any():
                    break
                # Rows that did not fit were left untouched: grow and evaluate only them again.
                # (A particle tests each triangle once: more candidates than triangles are never needed.)
                self._grow_mesh_capacity(min(2 * bm.candidates, len(bm.tri_world)) if overflow[0] else 0,
                                         2 * ms.slots if overflow[1] else 0)
                overflow[:] = 0
                retry = True
            if finish != kernels.FINISH_NONE:
                kernels.finish_step(p.position, p.velocity, p.angular_velocity, p.force, p.torque, p.mass,
                                    p.inertia, m.dt, finish, s.x_ref, s.displacement2)
        if self.bodies:
            mesh_contact.body_loads(s.mesh_slots.body, s.mesh_slots.force, s.mesh_slots.point, s.mesh_slots.rolling,
                                    p.count, bm.body_arrays[3], bm.force, bm.torque,
                                    s.mesh_contacts)
            bm.finish_loads(s, m.gravity)
        if s.clumps.count:
            s.clumps.gather_loads(p, m.gravity)
        self._forces_valid = True

    def _grow_mesh_capacity(self, candidates: int, slots: int) -> None:
        """Grow the mesh-contact capacities to at least `candidates` triangles and `slots` contacts
        per particle (0: keep); the candidate scratch always holds the copy of the slots."""
        ms, bm = self.state.mesh_slots, self.meshes
        ms.grow_slots(slots)
        bm.grow_candidates(mesh_contact.scratch_candidates(max(candidates, bm.candidates), ms.slots))

    def reserve_mesh_capacity(self, candidates: int = 0, slots: int = 0) -> None:
        """Make room for `candidates` distinct triangles [-] tested and `slots` mesh contacts [-] held
        per particle and step from now on (0: keep). The engine grows both itself when a load
        evaluation needs more (that evaluation is then redone for the particles concerned, with the
        same result); reserving them ahead saves those retries. `mesh_capacity` reports them."""
        for name, value in (("candidates", candidates), ("slots", slots)):
            if int(value) != value or value < 0:
                raise ValueError(f"reserve_mesh_capacity: {name} = {value}; allowed: an integer >= 0")
        if not self.state.mesh_slots.enabled:
            return
        self._grow_mesh_capacity(int(candidates), int(slots))

    @property
    def mesh_capacity(self) -> tuple[int, int]:
        """(candidate triangles, contact slots) per particle the mesh kernel holds now."""
        return self.meshes.candidates, self.state.mesh_slots.slots

    def prepare(self) -> None:
        """Build lists and loads for the current state (done by the first step if needed)."""
        if not self._lists_valid or self._rebuild_due:
            self.rebuild()
            self._forces_valid = False
        if not self._forces_valid:
            self.compute_forces()

    @contextlib.contextmanager
    def threads_for_size(self):
        """Run the enclosed steps on one thread when the system is small (below SERIAL_BELOW
        particles: waking a second thread costs more than it saves; results do not depend on it)."""
        threads = numba.get_num_threads()
        serial = threads > 1 and self.particles.count < SERIAL_BELOW
        if serial:
            numba.set_num_threads(1)
        try:
            yield
        finally:
            if serial:
                numba.set_num_threads(threads)

    def step(self, steps: int = 1) -> None:
        """Advance `steps` time steps of dt (`step_begin` then `step_finish`, each step)."""
        with self.threads_for_size():
            for s in range(steps):
                self.step_begin()
                self.step_finish(fuse_next=s < steps - 1)

    def step_begin(self) -> None:
        """First part of a step from t to t + dt: half kick with the loads at t and drift (unless the
        last `step_finish` did them), time t + dt, walls and prescribed motions at t + dt. Bodies may
        then be set (`set_body_states`) before `step_finish`."""
        if self._mid_step:
            raise RuntimeError("step_begin: the step begun last is not finished; allowed: step_finish first")
        s = self.state
        p = s.particles
        if not self._drifted:
            self.prepare()
            kernels.kick_drift(p.position, p.velocity, p.angular_velocity, p.force, p.torque, p.mass,
                               p.inertia, self.dt, s.x_ref, s.displacement2)
        s.clumps.begin(p, self.dt, s.x_ref, s.displacement2)  # members overwritten from their grains
        self._drifted = False
        self._mid_step = True
        s.step_count += 1
        s.time = s.step_count * self.dt
        self.walls.update(s.time)
        if self.bodies:
            self.meshes.apply_motions(s.time)

    def step_finish(self, fuse_next: bool = False) -> None:
        """Second part of the step `step_begin` began: meshes and carried particles follow the bodies,
        rate insertions, rebuild when due, loads at t + dt and the second half kick. fuse_next: also do
        the next step's half kick and drift (its `step_begin` then skips them; bit for bit the same)
        unless particles are carried by bodies or belong to multisphere grains (their velocities are
        set after the kick)."""
        if not self._mid_step:
            raise RuntimeError("step_finish: no step is begun; allowed: step_begin first")
        self._mid_step = False
        s = self.state
        if self.bodies:
            self.meshes.update()
            self.meshes.move_attached(s)
        for ins in self.insertions:
            if ins.due(s.time):
                self._insert_batch(ins)
        if self._needs_rebuild():
            self.rebuild()
        drifted = fuse_next and not len(s.attached_ids) and not s.clumps.count
        self.compute_forces(kernels.FINISH_KICK_DRIFT if drifted else kernels.FINISH_KICK)
        if len(s.attached_ids):
            self.meshes.move_attached(s)  # carried particles keep the body's velocity
        s.clumps.finish(s.particles, self.dt)
        self._drifted = drifted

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
        return self.state.diagnostics(self.deletion_regions, self.insertions)

    def pair_contact_forces(self) -> np.ndarray:
        """Force [N] on the owner of each particle pair in contact at the last load evaluation [K, 3].
        Needs `keep_pair_forces` set before that evaluation."""
        self.prepare()
        if not (self._keep_pair_forces and self._pair_forces_fresh):
            raise RuntimeError("pair_contact_forces needs the per-pair forces: set sim.keep_pair_forces = True "
                               "before the steps whose forces you want (default False, faster)")
        s = self.state
        return s.partner_loads[s.rev_slot[s.pair_active.astype(bool)], :3]

    def pair_contact_count(self) -> int:
        """Number of particle-particle contacts at the last load evaluation."""
        self.prepare()
        return int(self.state.owner_contacts.sum()) if self.particles.count else 0

    def total_wall_contacts(self) -> int:
        """Number of particle-wall contacts (analytic walls and meshes) at the last load evaluation."""
        return int(self.state.wall_contacts.sum() + self.state.mesh_contacts.sum())

    def particle_rows(self, ids) -> np.ndarray:
        """Current rows of the particles with persistent `ids` (KeyError naming the missing ones)."""
        return rows_of(self.particles, np.atleast_1d(np.asarray(ids, np.int64)))

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict[str, np.ndarray]:
        """Everything that determines the future of the run (for exact restarts): `state.to_dict()`
        after `state.capture` of the bodies' states and the counters of deletion regions and insertions."""
        self.prepare()
        s = self.state
        s.capture(self.bodies, self.deletion_regions, self.insertions)
        return s.to_dict()

    def load_state_dict(self, d: dict[str, np.ndarray]) -> None:
        """Restore a `state_dict`; the next step continues exactly as the original run would."""
        s = self.state = SimulationState.from_dict(d, self._new_state())
        s.release(self.bodies, self.deletion_regions, self.insertions)
        self.meshes.force[:], self.meshes.torque[:] = s.body_loads[:, :3], s.body_loads[:, 3:]
        self._index_pairs(s.particles.count)
        self.meshes.forget_poses()
        self.meshes.update()
        self._update_wall_near()
        self._lists_valid = True
        self._rebuild_due = False
        self._mid_step = self._drifted = False
        self.walls.update(s.time)
        # The loads of the last step are part of the particle state: no re-evaluation (it would
        # advance the tangential history a second time).
        self._forces_valid = True
