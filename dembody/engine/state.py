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
`bodies/load_sum`, `bodies/load_steps`, `attached/...`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from dembody.engine import neighbours
from dembody.engine.mesh_contact import MeshContactState
from dembody.particles.state import ParticleState
from dembody.physics.contact import HISTORY_SLOTS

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
    # Derived: wall-contact flags, near-wall masks, pair blocks, reverse index and its loads.
    wall_active: np.ndarray = derived(_zeros((0, 0), np.uint8))
    wall_near: np.ndarray = derived(_zeros(0, np.int32))
    pair_block_rows: int = derived(1)
    rev_offsets: np.ndarray = derived(_zeros(1, np.int64))
    rev_slot: np.ndarray = derived(_zeros(0, np.int64))
    partner_loads: np.ndarray = derived(_zeros((0, 6)))
    pair_active: np.ndarray = derived(_zeros(0, np.uint8))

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
    return {f"{prefix}{name}": arr[:n] for name, arr in value.arrays().items()}


def _component_from(prefix: str, d: dict, default, count: int):
    if isinstance(default, ParticleState):
        return ParticleState.from_dict(d)
    capacity = max(count, 1024)
    slots = MeshContactState(capacity, enabled=default.enabled)
    if slots.enabled:
        for name, arr in slots.arrays().items():
            arr[:count] = d[f"{prefix}{name}"]
    return slots
