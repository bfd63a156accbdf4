"""The state of a simulation: everything that changes during a run and determines its future.

`SimulationState` holds the particles, the contact history (pairs in the Verlet list, walls, mesh
slots), the Verlet-list arrays, the bodies' states and load sums, the carried particles, the clock,
the step and rebuild counters and the lost, deleted and inserted amounts. Its checkpoint is generic:
`to_dict` writes every field whose declaration names a checkpoint key (`saved(...)`) and
`from_dict` reads them back, so a new field needs only its declaration. Fields without a key are
derived from the others (reverse index, pair blocks, near-wall masks) and rebuilt on restore.

Key layout (that of the checkpoints written before this module, which still restore):
`particles/<name>`, `time`, `step_count`, `rebuilds`, `skin`, `lost_mass`, `lost_count`,
`lists/...`, `walls/history`, `mesh_slots/<name>` (rows of the live particles), `deletion/...`,
`insertions/state`, `diag/...`, `bodies/<k>/state`, `bodies/<k>/loads` (one row per body),
`bodies/load_sum`, `bodies/load_steps`, `attached/...`, `clumps/...`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from dembody.engine import neighbours
from dembody.engine.clumps import Clumps
from dembody.engine.mesh_contact import MeshContactState
from dembody.particles.insertion import Region
from dembody.particles.state import ParticleState, permute_rows
from dembody.physics.contact import HISTORY_SLOTS


def _unit(unit: str):
    """Field metadata: the unit of a diagnostic, the suffix of its CSV column ("" for counts, ratios)."""
    return field(metadata={"unit": unit})


@dataclass
class Diagnostics:
    """Per-output summary of the state. Energies are those of the particles (carried ones
    included): `kinetic_energy` = `translational_energy` + `rotational_energy`. The unit of each
    field is in its metadata (`unit`), the suffix of its column in timeseries.csv."""

    time: float = _unit("s")
    step: int = _unit("")
    particles: int = _unit("")
    kinetic_energy: float = _unit("J")          # translational + rotational
    translational_energy: float = _unit("J")    # sum of 1/2 m v^2
    rotational_energy: float = _unit("J")       # sum of 1/2 I w^2 (spin)
    max_overlap_ratio: float = _unit("")        # max overlap / radius
    contacts: int = _unit("")                   # particle-particle + particle-wall contacts
    neighbour_rebuilds: int = _unit("")
    deleted_mass: float = _unit("kg")           # cumulative, in deletion regions
    inserted_mass: float = field(default=0.0, metadata={"unit": "kg"})  # cumulative, by rate insertions


@dataclass
class DeletionRegion:
    """Particles whose centre enters `region` are removed and their mass [kg] and count counted.
    With `log` (a list) each deletion also appends (ids, positions [m] [k, 3], masses [kg] [k]) of
    the removed particles, for studies that count where they went (the caller drains the list).

    `remove_at`: 'step' checks every step and rebuilds the neighbour list as soon as a centre is
    inside (removal on the step it enters); 'rebuild' removes them at the next rebuild that motion
    triggers anyway (a removed particle travels at most half the skin farther). Use 'rebuild' where
    particles cross the region steadily: with 'step' every crossing forces a full rebuild."""

    region: Region
    name: str = "deletion"
    deleted_mass: float = 0.0
    deleted_count: int = 0
    log: list | None = None
    remove_at: str = "step"

    def __post_init__(self) -> None:
        if self.remove_at not in REMOVE_AT:
            raise ValueError(f"deletion region {self.name!r}: remove_at = {self.remove_at!r}; "
                             f"allowed: {', '.join(map(repr, REMOVE_AT))}")


REMOVE_AT = ("step", "rebuild")


# How a checkpointed field is stored: a scalar, an array, the live particle rows of a capacity-sized
# array, one key per row (`bodies/<k>/...`), or a component with its own to_dict/from_dict.
SCALAR, ARRAY, LIVE_ROWS, PER_ROW, COMPONENT = "scalar", "array", "live_rows", "per_row", "component"


def saved(key: str, default, how: str = ARRAY, dtype=None):
    """A checkpointed field: stored under `key` (for PER_ROW a pattern with one `{}` for the row;
    for COMPONENT a prefix), cast to `dtype` on restore; `default` is a value or a factory."""
    meta = {"key": key, "how": how, "dtype": dtype}
    if callable(default):
        return field(default_factory=default, metadata=meta)
    return field(default=default, metadata=meta)


def derived(default):
    """A field rebuilt from the others (not in the checkpoint)."""
    return field(default_factory=default) if callable(default) else field(default=default)


def _zeros(shape, dtype=float):
    return lambda: np.zeros(shape, dtype)


@dataclass(eq=False)
class SimulationState:
    """See the module docstring. Arrays over particles have the live particles in their first
    `particles.count` rows; arrays over pairs follow the half Verlet list (`offsets`, `partners`).
    Units: time [s], masses [kg], lengths [m], history as `physics.contact` keeps it."""

    particles: ParticleState = saved("particles/", ParticleState, COMPONENT)
    time: float = saved("time", 0.0, SCALAR, float)
    step_count: int = saved("step_count", 0, SCALAR, int)
    rebuilds: int = saved("rebuilds", 0, SCALAR, int)
    skin: float | None = saved("skin", None, SCALAR, float)        # m; None: set by the first rebuild
    lost_mass: float = saved("lost_mass", 0.0, SCALAR, float)      # kg, left the domain
    lost_count: int = saved("lost_count", 0, SCALAR, int)
    # Verlet list: row offsets [n + 1], partner rows, pair history; positions of the last build.
    offsets: np.ndarray = saved("lists/offsets", _zeros(1, np.int64))
    partners: np.ndarray = saved("lists/partners", _zeros(0, neighbours.INDEX), dtype=neighbours.INDEX)
    pair_hist: np.ndarray = saved("lists/pair_hist", _zeros((0, HISTORY_SLOTS)))
    x_ref: np.ndarray = saved("lists/x_ref", _zeros((0, 3)))
    displacement2: np.ndarray = saved("lists/displacement2", _zeros(0))
    wall_hist: np.ndarray = saved("walls/history", _zeros((0, 0, HISTORY_SLOTS)), LIVE_ROWS)
    mesh_slots: MeshContactState = saved("mesh_slots/", lambda: MeshContactState(0, enabled=False), COMPONENT)
    deletion_mass: np.ndarray = saved("deletion/mass", _zeros(0))       # kg per deletion region
    deletion_count: np.ndarray = saved("deletion/count", _zeros(0))
    insertion_state: np.ndarray = saved("insertions/state", _zeros((0, 3)))  # mass, count, batches
    owner_contacts: np.ndarray = saved("diag/owner_contacts", _zeros(0, np.int32), dtype=np.int32)
    owner_max_overlap: np.ndarray = saved("diag/owner_max_overlap", _zeros(0))
    wall_contacts: np.ndarray = saved("diag/wall_contacts", _zeros(0, np.int32), dtype=np.int32)
    wall_max_overlap: np.ndarray = saved("diag/wall_max_overlap", _zeros(0))
    mesh_contacts: np.ndarray = saved("diag/mesh_contacts", _zeros(0, np.int32), dtype=np.int32)
    mesh_max_overlap: np.ndarray = saved("diag/mesh_max_overlap", _zeros(0))
    # Bodies: position, quaternion, velocity, angular velocity [B, 13]; force, torque [B, 6].
    body_state: np.ndarray = saved("bodies/{}/state", _zeros((0, 13)), PER_ROW)
    body_loads: np.ndarray = saved("bodies/{}/loads", _zeros((0, 6)), PER_ROW)
    body_load_sum: np.ndarray = saved("bodies/load_sum", _zeros((0, 6)))
    body_load_steps: int = saved("bodies/load_steps", 0, SCALAR, int)
    # Particles carried by bodies: persistent ids, body row, offset in the body frame [m].
    attached_ids: np.ndarray = saved("attached/ids", _zeros(0, np.int64))
    attached_body: np.ndarray = saved("attached/body", _zeros(0, np.int64))
    attached_offset: np.ndarray = saved("attached/offset", _zeros((0, 3)))
    # Multisphere grains (dembody/engine/clumps.py); their members are particle rows.
    clumps: Clumps = saved("clumps/", Clumps, COMPONENT)
    # Derived: wall-contact flags, near-wall masks, pair blocks, reverse index and its loads.
    wall_active: np.ndarray = derived(_zeros((0, 0), np.uint8))
    wall_near: np.ndarray = derived(_zeros(0, np.int32))
    pair_block_rows: int = derived(1)
    rev_offsets: np.ndarray = derived(_zeros(1, np.int64))
    rev_slot: np.ndarray = derived(_zeros(0, np.int64))
    partner_loads: np.ndarray = derived(_zeros((0, 6)))
    pair_active: np.ndarray = derived(_zeros(0, np.uint8))

    @classmethod
    def empty(cls, walls: int, bodies: int, deletion_regions: int, insertions: int) -> "SimulationState":
        """A state without particles, sized for the counts of walls, bodies, deletion regions and insertions."""
        s = cls()
        cap = s.particles.capacity
        s.wall_hist = np.zeros((cap, walls, HISTORY_SLOTS))
        s.wall_active = np.ones((cap, walls), np.uint8)
        s.mesh_slots = MeshContactState(cap, enabled=bodies > 0)
        s.reset_bodies(bodies)
        s.deletion_mass, s.deletion_count = np.zeros(deletion_regions), np.zeros(deletion_regions)
        s.insertion_state = np.zeros((insertions, 3))
        return s

    def mark_deletions(self, lower, upper, regions: list[DeletionRegion]):
        """Particles to keep at a rebuild [n] (bool) and the box [m] of the kept centres: those outside
        the domain box (lower, upper) are counted as lost, those in a deletion region by the region.
        Members of multisphere grains are tested at their grain's centre of mass (a grain goes whole)."""
        p = self.particles
        x = self.clumps.test_positions(p) if self.clumps.count else p.position
        inside, box_lo, box_hi = neighbours.inside_box(x, lower, upper)
        keep = inside.copy()
        if not inside.all():
            self.lost_mass += float(p.mass[~inside].sum())
            self.lost_count += int((~inside).sum())
        deleted = False
        for region in regions:
            hit = region.region.contains(x) & keep
            if hit.any():
                region.deleted_mass += float(p.mass[hit].sum())
                region.deleted_count += int(hit.sum())
                if region.log is not None:
                    region.log.append((p.ids[hit].copy(), x[hit].copy(), p.mass[hit].copy()))
                keep &= ~hit
                deleted = True
        if deleted and keep.any():
            box_lo, box_hi = x[keep].min(axis=0), x[keep].max(axis=0)
        return keep, box_lo, box_hi

    def diagnostics(self, deletion_regions: list[DeletionRegion], insertions) -> Diagnostics:
        """Summary of the state at the last load evaluation."""
        n = self.particles.count
        max_ratio, contacts = 0.0, 0
        if n:
            max_ratio = float(max(self.owner_max_overlap.max(), self.wall_max_overlap.max(),
                                  self.mesh_max_overlap.max(initial=0.0)))
            contacts = int(self.owner_contacts.sum() + self.wall_contacts.sum() + self.mesh_contacts.sum())
        p = self.particles
        v, w = p.velocity, p.angular_velocity
        # The same two sums as ParticleState.kinetic_energy, so their total is that value bit for bit.
        translational = 0.5 * np.sum(p.mass * np.einsum("ij,ij->i", v, v))
        rotational = 0.5 * np.sum(p.inertia * np.einsum("ij,ij->i", w, w))
        return Diagnostics(time=self.time, step=self.step_count, particles=n,
                           kinetic_energy=float(translational + rotational),
                           translational_energy=float(translational), rotational_energy=float(rotational),
                           max_overlap_ratio=max_ratio,
                           contacts=contacts, neighbour_rebuilds=self.rebuilds,
                           deleted_mass=sum(r.deleted_mass for r in deletion_regions),
                           inserted_mass=sum(i.inserted_mass for i in insertions))

    # ------------------------------------------------------------------ rows and columns
    def add_spheres(self, positions, radii, density: float, material: int, velocity=None) -> np.ndarray:
        """`ParticleState.add_spheres` with the contact arrays grown to the capacity; the new rows
        start without contacts (they may hold data of deleted particles). Returns the new rows."""
        p = self.particles
        first = p.count
        rows = p.add_spheres(positions, radii, density, material, velocity)
        cap = p.capacity
        self.mesh_slots.grow(cap)
        if self.wall_hist.shape[0] < cap:
            hist = np.zeros((cap,) + self.wall_hist.shape[1:])
            hist[: self.wall_hist.shape[0]] = self.wall_hist
            active = np.ones((cap, self.wall_hist.shape[1]), np.uint8)
            active[: self.wall_active.shape[0]] = self.wall_active
            self.wall_hist, self.wall_active = hist, active
        self.wall_hist[first:p.count] = 0.0
        self.wall_active[first:p.count] = 0
        for name, arr in self.mesh_slots.arrays().items():
            arr[first:p.count] = -1 if name == "body" else 0.0
        return rows

    def set_wall_count(self, count: int) -> None:
        """Room for `count` walls (walls added last): the existing walls' history is kept."""
        cap, old = self.wall_hist.shape[0], self.wall_hist.shape[1]
        hist = np.zeros((cap, count, HISTORY_SLOTS))
        hist[:, :old] = self.wall_hist
        active = np.ones((cap, count), np.uint8)
        active[:, :old] = self.wall_active
        self.wall_hist, self.wall_active = hist, active

    def rebuild_lists(self, domain, deletion_regions: list["DeletionRegion"], lists_valid: bool,
                      with_bodies: bool) -> tuple[int, float]:
        """Delete particles outside `domain` (lower, upper) [m] or in the deletion regions, sort the
        rest by cell (spatial order), build the half Verlet list (cutoff 2 r_max + skin) and carry
        the pair history over from the old list (`lists_valid`: the current list matches the
        particles); reset the per-particle counters. Returns (particles kept, largest radius [m])."""
        s = self
        p = s.particles
        if s.skin is None and p.count:
            s.skin = 0.4 * float(p.radius.max(initial=0.0))  # fixed by the first particles present
        n = p.count
        x = p.position
        keep, box_lo, box_hi = s.mark_deletions(*domain, deletion_regions)
        n_kept = int(keep.sum())
        r_max = float(p.radius.max(initial=0.0))
        skin = s.skin or 0.0
        cutoff = max(2.0 * r_max + skin, 1e-9)
        origin, cell_size, dims = neighbours.grid_for_box(box_lo, box_hi, n_kept, cutoff / neighbours.CELL_REACH)
        cells = neighbours.cell_indices(x, origin, cell_size, dims)
        order, cell_start = neighbours.counting_sort(cells, keep, int(np.prod(dims)))

        n_listed = len(s.offsets) - 1 if lists_valid else 0
        if lists_valid:
            old_offsets, old_partner_ids, old_hist = s.offsets, p.ids[s.partners], s.pair_hist
        else:
            old_offsets = np.zeros(n + 1, np.int64)
            old_partner_ids = np.zeros(0, np.int64)
            old_hist = np.zeros((0, HISTORY_SLOTS))
        n_keep = len(order)
        permute_rows(s.wall_hist, order)
        permute_rows(s.wall_active, order)
        if with_bodies:
            s.mesh_slots.permute(order)
        p.permute(order, n_keep)
        s.offsets, s.partners = neighbours.build_pairs(p.position, p.radius, p.ids, p.clump, cells[order], cell_start,
                                                      dims, skin)
        s.pair_hist = np.zeros((len(s.partners), HISTORY_SLOTS))
        old_row_of = np.where(order < n_listed, order, -1)  # inserted particles have no old row
        neighbours.transfer_history(old_row_of, s.offsets, s.partners, p.ids, old_offsets,
                                    old_partner_ids, old_hist, s.pair_hist)
        s.x_ref = p.position.copy()
        s.displacement2 = np.zeros(n_keep)
        s.owner_contacts, s.wall_contacts, s.mesh_contacts = (np.zeros(n_keep, np.int32) for _ in range(3))
        s.owner_max_overlap, s.wall_max_overlap, s.mesh_max_overlap = (np.zeros(n_keep) for _ in range(3))
        return n_keep, r_max

    def index_pairs(self, n: int, block_rows: int) -> None:
        """Pair blocks of `block_rows` rows, reverse index and load rows of the list of n particles;
        every pair flagged active (the first evaluation clears what is not in contact)."""
        self.pair_block_rows = block_rows
        self.rev_offsets, self.rev_slot = neighbours.reverse_index(self.offsets, self.partners, n, block_rows)
        self.partner_loads = np.zeros((int(self.rev_offsets[-1]), 6))
        self.pair_active = np.ones(len(self.partners), np.uint8)

    def reset_bodies(self, count: int) -> None:
        """Body arrays for `count` new bodies, load sums at zero."""
        self.body_state, self.body_loads, self.body_load_sum = (np.zeros((count, 13)), np.zeros((count, 6)),
                                                                np.zeros((count, 6)))
        self.body_load_steps = 0

    # ------------------------------------------------------------------ checkpoints
    def capture(self, bodies, deletion_regions, insertions) -> None:
        """Copy the counters kept on the deletion regions and insertions and the bodies' states and
        loads into the state (before `to_dict`)."""
        self.deletion_mass = np.array([r.deleted_mass for r in deletion_regions])
        self.deletion_count = np.array([r.deleted_count for r in deletion_regions])
        self.insertion_state = np.array([[i.inserted_mass, i.inserted_count, i.batches] for i in insertions],
                                        dtype=float).reshape(-1, 3)
        self.body_state = np.array([np.r_[b.position, b.quaternion, b.velocity, b.angular_velocity]
                                    for b in bodies]).reshape(-1, 13)
        self.body_loads = np.array([np.r_[b.force, b.torque] for b in bodies]).reshape(-1, 6)

    def release(self, bodies, deletion_regions, insertions) -> None:
        """The inverse of `capture` (after `from_dict`)."""
        for r, m, c in zip(deletion_regions, self.deletion_mass, self.deletion_count):
            r.deleted_mass, r.deleted_count = float(m), int(c)
        for ins, row in zip(insertions, self.insertion_state):
            ins.inserted_mass, ins.inserted_count, ins.batches = float(row[0]), int(row[1]), int(row[2])
        for b, st, loads in zip(bodies, self.body_state, self.body_loads):
            b.set_state(st[0:3], st[3:7], st[7:10], st[10:13])
            b.force, b.torque = loads[:3].copy(), loads[3:].copy()

    @staticmethod
    def checkpoint_fields() -> list[dataclasses.Field]:
        """The fields that go into a checkpoint, in declaration order."""
        return [f for f in dataclasses.fields(SimulationState) if "key" in f.metadata]

    def to_dict(self) -> dict[str, np.ndarray]:
        """Every checkpointed field as arrays under its key (copies of the live rows)."""
        n = self.particles.count
        d: dict[str, np.ndarray] = {}
        for f in self.checkpoint_fields():
            key, how, value = f.metadata["key"], f.metadata["how"], getattr(self, f.name)
            if how == COMPONENT:
                d.update(_component_dict(key, value, n))
            elif how == SCALAR:
                d[key] = np.array(np.nan if value is None else value)
            elif how == LIVE_ROWS:
                d[key] = value[:n].copy()
            elif how == PER_ROW:
                d.update({key.format(k): row.copy() for k, row in enumerate(value)})
            else:
                d[key] = np.asarray(value).copy()
        return d

    @classmethod
    def from_dict(cls, d: dict[str, np.ndarray], defaults: "SimulationState") -> "SimulationState":
        """Inverse of `to_dict`. `defaults` is the state of the freshly built simulation: a field
        whose key the checkpoint lacks (checkpoints older than the field) keeps its value there, and
        the shapes of the capacity-sized arrays (wall count, mesh slots on or off) follow it."""
        values = {}
        count = len(d["particles/radius"])
        for f in cls.checkpoint_fields():
            key, how, dtype = f.metadata["key"], f.metadata["how"], f.metadata["dtype"]
            default = getattr(defaults, f.name)
            if how == COMPONENT:
                values[f.name] = _component_from(key, d, default, count)
            elif how == PER_ROW:
                rows = [d[key.format(k)] for k in range(len(default)) if key.format(k) in d]
                values[f.name] = np.array(rows, float).reshape(default.shape) if rows else default.copy()
            elif key not in d:
                values[f.name] = default.copy() if isinstance(default, np.ndarray) else default
            elif how == SCALAR:
                v = d[key]
                values[f.name] = None if f.name == "skin" and np.isnan(v) else dtype(v)
            elif how == LIVE_ROWS:
                values[f.name] = d[key]  # sized to the capacity by `_fit_capacity`
            else:
                values[f.name] = d[key].astype(dtype or d[key].dtype, copy=True)
        state = cls(**values)
        capacity = state.particles.capacity
        tail = defaults.wall_hist.shape[1:]
        hist = np.zeros((capacity,) + tail)
        hist[:count] = values["wall_hist"]
        state.wall_hist = hist
        state.wall_active = np.ones((capacity, tail[0]), np.uint8)
        return state


def _component_dict(prefix: str, value, n: int) -> dict[str, np.ndarray]:
    if isinstance(value, ParticleState):
        return value.to_dict()
    if isinstance(value, Clumps):
        return value.to_dict(prefix)
    # Copies: a dict taken now must not change with the steps that follow.
    return {f"{prefix}{name}": arr[:n].copy() for name, arr in value.arrays().items()}


def _component_from(prefix: str, d: dict, default, count: int):
    if isinstance(default, ParticleState):
        return ParticleState.from_dict(d)
    if isinstance(default, Clumps):
        return Clumps.from_dict(prefix, d)
    capacity = max(count, 1024)
    # Slots per particle: as many as the checkpoint holds (the engine grows them when a particle
    # needs more; checkpoints before that hold 6), at least the fresh simulation's.
    saved_slots = d[f"{prefix}body"].shape[1] if f"{prefix}body" in d and d[f"{prefix}body"].ndim == 2 else 0
    slots = MeshContactState(capacity, enabled=default.enabled, slots=max(default.slots, saved_slots))
    if slots.enabled:
        for name, arr in slots.arrays().items():
            if f"{prefix}{name}" in d:  # checkpoints older than a slot array keep its fresh value
                saved = d[f"{prefix}{name}"]
                arr[:count, : saved.shape[1]] = saved
    return slots


class PartAttribute:
    """A `Simulation` attribute that is the attribute of the same name of one of its parts:
    of the frozen `model` (read-only) or of the `state` (read and write)."""

    def __init__(self, part: str) -> None:
        self.part = part

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, obj, owner=None):
        return self if obj is None else getattr(getattr(obj, self.part), self.name)

    def __set__(self, obj, value) -> None:
        if self.part == "model":
            raise AttributeError(f"Simulation.{self.name} is part of the frozen model; allowed: set it when "
                                 "building the Simulation")
        setattr(getattr(obj, self.part), self.name, value)
