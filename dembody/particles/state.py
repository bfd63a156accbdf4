"""Particle state as structure-of-arrays with capacity growth.

Every field is one array over particles (vectors as [capacity, 3]); the first `count` rows are live.
Deletion compacts the arrays, so kernels loop over 0..count-1 without alive checks. Each particle
keeps a persistent `ids` entry: contact history is keyed by partner id, so it survives reordering
and deletion. Members of multisphere grains are ordinary rows that also carry their grain's id
(`clump`, -1 for a free sphere), their centre in the grain frame and the grain's mass for the contact
laws (`contact_mass`; `mass` is their share of the grain): dembody/engine/clumps.py.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

# name -> (trailing shape, dtype); one place that says what a particle carries.
FIELDS: dict[str, tuple[tuple[int, ...], type]] = {
    "position": ((3,), np.float64),          # m
    "velocity": ((3,), np.float64),          # m/s
    "angular_velocity": ((3,), np.float64),  # rad/s
    "force": ((3,), np.float64),             # N
    "torque": ((3,), np.float64),            # N m
    "radius": ((), np.float64),              # m
    "mass": ((), np.float64),                # kg
    "inertia": ((), np.float64),             # kg m^2 (sphere: 2/5 m r^2)
    "material": ((), np.int32),              # index into the material table
    "ids": ((), np.int64),                   # persistent id
    "contact_mass": ((), np.float64),        # kg: the mass the contact laws use (a grain's for its members)
    "clump": ((), np.int64),                 # persistent id of the multisphere grain, -1: a free sphere
    "clump_offset": ((3,), np.float64),      # m: centre in the grain's principal frame
}

# Fields a checkpoint written before them lacks, and their value there (None: the particle's mass).
DEFAULTS = {"contact_mass": None, "clump": -1, "clump_offset": 0.0}


@njit(cache=True, parallel=True)
def _gather_rows(source, order, out):
    for r in prange(order.shape[0]):
        o = order[r]
        for c in range(source.shape[1]):
            out[r, c] = source[o, c]


def permute_rows(array: np.ndarray, order: np.ndarray) -> None:
    """array[:len(order)] = array[order] in place, rows of any trailing shape (a compiled parallel
    gather: numpy's fancy indexing of the particle arrays was a serial part of every rebuild)."""
    if not array.flags.c_contiguous:   # reshape would copy, and the permutation be lost
        array[: len(order)] = array[order]
        return
    flat = array.reshape(array.shape[0], -1)   # a view
    out = np.empty((len(order), flat.shape[1]), array.dtype)
    _gather_rows(flat, np.ascontiguousarray(order, np.int64), out)
    flat[: len(order)] = out


class ParticleState:
    """Structure-of-arrays particle state; `count` live particles, `capacity` rows allocated."""

    def __init__(self, capacity: int = 1024) -> None:
        self.count = 0
        self.next_id = 0
        self.capacity = max(int(capacity), 1)
        self.arrays: dict[str, np.ndarray] = {
            name: np.zeros((self.capacity,) + shape, dtype=dtype) for name, (shape, dtype) in FIELDS.items()
        }

    def __getattr__(self, name: str) -> np.ndarray:
        arrays = self.__dict__.get("arrays")
        if arrays is not None and name in arrays:
            return arrays[name][: self.count]
        raise AttributeError(name)

    def ensure_capacity(self, needed: int) -> None:
        """Grow all arrays (by doubling) so that `needed` particles fit."""
        if needed <= self.capacity:
            return
        new_capacity = max(needed, 2 * self.capacity)
        for name, arr in self.arrays.items():
            grown = np.zeros((new_capacity,) + arr.shape[1:], dtype=arr.dtype)
            grown[: self.count] = arr[: self.count]
            self.arrays[name] = grown
        self.capacity = new_capacity

    def add_spheres(self, positions: np.ndarray, radii: np.ndarray, density: float, material: int,
                    velocity: np.ndarray | None = None) -> np.ndarray:
        """Append spheres [m] of `density` [kg/m^3]; returns their row indices."""
        positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
        radii = np.asarray(radii, dtype=np.float64).reshape(-1)
        if np.any(~np.isfinite(radii)) or np.any(radii <= 0):
            raise ValueError(f"radius = {radii[(radii <= 0) | ~np.isfinite(radii)][0]!r} is invalid; allowed: > 0 m")
        k = len(radii)
        start = self.count
        self.ensure_capacity(start + k)
        rows = slice(start, start + k)
        a = self.arrays
        a["position"][rows] = positions
        a["velocity"][rows] = 0.0 if velocity is None else np.asarray(velocity, dtype=np.float64)
        a["angular_velocity"][rows] = 0.0
        a["force"][rows] = 0.0
        a["torque"][rows] = 0.0
        a["radius"][rows] = radii
        mass = density * 4.0 / 3.0 * np.pi * radii ** 3
        a["mass"][rows] = mass
        a["inertia"][rows] = 0.4 * mass * radii ** 2
        a["contact_mass"][rows] = mass
        a["clump"][rows] = -1
        a["clump_offset"][rows] = 0.0
        a["material"][rows] = material
        a["ids"][rows] = np.arange(self.next_id, self.next_id + k)
        self.next_id += k
        self.count += k
        return np.arange(start, start + k)

    def permute(self, order: np.ndarray, keep: int) -> None:
        """Reorder the live rows as `order` (row indices, the first `keep` of them are kept)."""
        order = order[:keep]
        for arr in self.arrays.values():
            permute_rows(arr, order)
        self.count = keep

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy [J]."""
        v = self.velocity
        w = self.angular_velocity
        return float(0.5 * np.sum(self.mass * np.einsum("ij,ij->i", v, v))
                     + 0.5 * np.sum(self.inertia * np.einsum("ij,ij->i", w, w)))

    def to_dict(self) -> dict[str, np.ndarray]:
        """Live arrays and counters, for checkpoints."""
        d = {f"particles/{name}": arr[: self.count].copy() for name, arr in self.arrays.items()}
        d["particles/next_id"] = np.array(self.next_id)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, np.ndarray]) -> "ParticleState":
        """Inverse of `to_dict`."""
        count = len(d["particles/radius"])
        state = cls(capacity=max(count, 1024))
        for name in FIELDS:
            key = f"particles/{name}"
            if key in d:
                state.arrays[name][:count] = d[key]
            else:
                state.arrays[name][:count] = d["particles/mass"] if DEFAULTS[name] is None else DEFAULTS[name]
        state.count = count
        state.next_id = int(d["particles/next_id"])
        return state
