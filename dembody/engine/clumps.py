"""Multisphere grains ("clumps") in the engine: rigid bodies made of member spheres (issue 20).

The members are ordinary particle rows: their contacts with spheres, walls, meshes and other
grains' members are computed by the same kernels. Each member row carries its grain's persistent id
(`clump`, -1 for a free sphere), its centre in the grain's principal frame (`clump_offset` [m]) and
the mass the contact laws use (`contact_mass` [kg]: the whole grain's, as LIGGGHTS' multisphere does,
so a grain hitting a wall on one member sees the restitution of the material; `mass` is the member's
share of the grain, so mass balances, deletion and lost counts stay exact). Pairs of members of one
grain are never listed (`neighbours.build_pairs`).

`Clumps` holds the grains, one row each (SI, world frame): persistent `ids` (ascending), `mass`,
principal `inertia` [G, 3], centre-of-mass `position`, orientation `quaternion` (w, x, y, z) of the
principal frame, `velocity`, `angular_momentum` (about the centre of mass) and the `force` / `torque`
of the last load evaluation. The step is the engine's velocity Verlet split around the loads:

    begin:  V += dt/2 F/M,  L += dt/2 T,  X += dt V,  q <- free rotation of q with L for dt
            (`physics.rigid_body.free_rotation`: Dullweber-Leimkuhler-McLachlan, gyroscopic term kept)
    loads:  F = sum(f_i - m_c,i g) + M g,  T = sum((x_i - X) x (f_i - m_c,i g) + t_i)
    finish: V += dt/2 F/M,  L += dt/2 T

and after each part the members are set from the grain: x_i = X + R o_i, v_i = V + omega x (x_i - X),
omega_i = omega = R I^-1 R^T L. This is `physics.rigid_body.RigidBodies`' leapfrog (order 2, time
reversible) with the kicks split; the members' own free kick and drift are overwritten.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange

from dembody.geometry.rotation import quaternion_row_to_matrix
from dembody.physics.rigid_body import angular_momentum_of, angular_velocity

ARRAYS = {"ids": ((), np.int64), "mass": ((), np.float64), "inertia": ((3,), np.float64),
          "position": ((3,), np.float64), "quaternion": ((4,), np.float64), "velocity": ((3,), np.float64),
          "angular_momentum": ((3,), np.float64), "force": ((3,), np.float64), "torque": ((3,), np.float64)}


def _empty(name: str) -> np.ndarray:
    shape, dtype = ARRAYS[name]
    return np.zeros((0,) + shape, dtype)


@dataclass(eq=False)
class Clumps:
    """The multisphere grains of a simulation (module docstring)."""

    ids: np.ndarray = field(default_factory=lambda: _empty("ids"))
    mass: np.ndarray = field(default_factory=lambda: _empty("mass"))
    inertia: np.ndarray = field(default_factory=lambda: _empty("inertia"))
    position: np.ndarray = field(default_factory=lambda: _empty("position"))
    quaternion: np.ndarray = field(default_factory=lambda: _empty("quaternion"))
    velocity: np.ndarray = field(default_factory=lambda: _empty("velocity"))
    angular_momentum: np.ndarray = field(default_factory=lambda: _empty("angular_momentum"))
    force: np.ndarray = field(default_factory=lambda: _empty("force"))
    torque: np.ndarray = field(default_factory=lambda: _empty("torque"))
    next_id: int = 0
    _rows: tuple | None = field(default=None, repr=False)   # (member rows, grain row of each): derived

    @property
    def count(self) -> int:
        return len(self.ids)

    # ------------------------------------------------------------------ grains in and out
    def add(self, mass, inertia, position, quaternion, velocity, angular_velocity) -> np.ndarray:
        """Append grains (rows [n], [n, 3], [n, 3], [n, 4] unit, [n, 3], [n, 3] rad/s); returns their ids."""
        n = len(mass)
        new_ids = np.arange(self.next_id, self.next_id + n, dtype=np.int64)
        q = np.asarray(quaternion, float).reshape(n, 4)
        inertia = np.asarray(inertia, float).reshape(n, 3)
        new = {"ids": new_ids, "mass": np.asarray(mass, float).reshape(n), "inertia": inertia,
               "position": np.asarray(position, float).reshape(n, 3), "quaternion": q,
               "velocity": np.asarray(velocity, float).reshape(n, 3),
               "angular_momentum": angular_momentum_of(q, np.asarray(angular_velocity, float).reshape(n, 3), inertia),
               "force": np.zeros((n, 3)), "torque": np.zeros((n, 3))}
        for name, arr in new.items():
            setattr(self, name, np.concatenate([getattr(self, name), arr]))
        self.next_id += n
        self._rows = None
        return new_ids

    def forget_rows(self) -> None:
        """The particle rows moved (a rebuild sorted them, particles were added or restored)."""
        self._rows = None

    def member_rows(self, p) -> tuple[np.ndarray, np.ndarray]:
        """(rows of the member particles, grain row of each) in the particle state p."""
        if self._rows is None:
            rows = np.flatnonzero(p.clump >= 0)
            grain = np.searchsorted(self.ids, p.clump[rows])
            if len(rows) and (grain.max() >= len(self.ids) or np.any(self.ids[grain] != p.clump[rows])):
                raise RuntimeError("clumps: member particles of grains that are not in the grain table")
            self._rows = (rows, grain)
        return self._rows

    def test_positions(self, p) -> np.ndarray:
        """Particle centres [m] with each member replaced by its grain's centre of mass: deletion
        regions and the domain decide per grain, so a grain leaves whole."""
        x = p.position.copy()
        rows, grain = self.member_rows(p)
        x[rows] = self.position[grain]
        return x

    def prune(self, p) -> int:
        """Drop the grains whose members are no longer in p (deleted or lost); returns how many."""
        self._rows = None
        present = np.isin(self.ids, p.clump[p.clump >= 0])
        gone = int((~present).sum())
        if gone:
            for name in ARRAYS:
                setattr(self, name, getattr(self, name)[present])
        return gone

    # ------------------------------------------------------------------ loads and motion
    def gather_loads(self, p, gravity: np.ndarray) -> None:
        """Force [N] and torque [N m] (about the centre of mass) of each grain from its members'
        loads at the current pose (the members' weight at their contact mass replaced by the grain's)."""
        rows, grain = self.member_rows(p)
        self.force = np.zeros((self.count, 3))
        self.torque = np.zeros((self.count, 3))
        _gather(rows, grain, p.force, p.torque, p.position, p.contact_mass, np.asarray(gravity, float),
                self.position, self.mass, self.force, self.torque)

    def begin(self, p, dt: float, x_ref: np.ndarray, displacement2: np.ndarray) -> None:
        """Half kick with the loads of the last evaluation, drift and free rotation for dt [s]; the
        members follow (positions, velocities, spins, and their displacement since the last rebuild)."""
        if not self.count:
            return
        rows, grain = self.member_rows(p)
        rotation, omega = _begin(self.position, self.velocity, self.quaternion, self.angular_momentum, self.force,
                                 self.torque, self.mass, self.inertia, dt)
        _place_members(rows, grain, rotation, omega, self.position, self.velocity, p.clump_offset, p.position,
                       p.velocity, p.angular_velocity, x_ref, displacement2)

    def finish(self, p, dt: float) -> None:
        """Second half kick with the loads at the new pose [s]; the members' velocities and spins follow."""
        if not self.count:
            return
        rows, grain = self.member_rows(p)
        omega = _kick(self.velocity, self.quaternion, self.angular_momentum, self.force, self.torque, self.mass,
                      self.inertia, 0.5 * dt)
        _member_velocities(rows, grain, omega, self.position, self.velocity, p.position, p.velocity,
                           p.angular_velocity)

    def angular_velocity(self) -> np.ndarray:
        """omega [rad/s] (world) of each grain."""
        return angular_velocity(self.quaternion, self.angular_momentum, self.inertia)

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy [J] of all grains (exact, unlike the members'
        sphere sums in the diagnostics)."""
        omega = self.angular_velocity()
        return float(0.5 * np.sum(self.mass * np.einsum("ij,ij->i", self.velocity, self.velocity))
                     + 0.5 * np.sum(np.einsum("ij,ij->i", omega, self.angular_momentum)))

    def momentum(self) -> np.ndarray:
        """Total linear momentum [kg m/s] of the grains."""
        return (self.mass[:, None] * self.velocity).sum(axis=0)

    def total_angular_momentum(self, about=(0.0, 0.0, 0.0)) -> np.ndarray:
        """Total angular momentum [kg m^2/s] of the grains about the point `about` [m]."""
        r = self.position - np.asarray(about, float)
        return (np.cross(r, self.mass[:, None] * self.velocity) + self.angular_momentum).sum(axis=0)

    # ------------------------------------------------------------------ checkpoints
    def to_dict(self, prefix: str) -> dict[str, np.ndarray]:
        """Every grain array under prefix + name (copies) and the id counter."""
        d = {f"{prefix}{name}": getattr(self, name).copy() for name in ARRAYS}
        d[f"{prefix}next_id"] = np.array(self.next_id)
        return d

    @classmethod
    def from_dict(cls, prefix: str, d: dict) -> "Clumps":
        """Inverse of `to_dict`; a checkpoint without grains (older than them) gives none."""
        if f"{prefix}ids" not in d:
            return cls()
        values = {name: np.asarray(d[f"{prefix}{name}"], dtype).reshape((-1,) + shape)
                  for name, (shape, dtype) in ARRAYS.items()}
        return cls(**values, next_id=int(d[f"{prefix}next_id"]))


# ---------------------------------------------------------------- compiled kernels
# The same scheme as `physics.rigid_body` (its numpy form is the reference the tests compare with),
# compiled: per grain a handful of 3 x 3 products, per member a rotation of its offset.

@njit(cache=True)
def _gather(rows, grain, force, torque, position, contact_mass, g, x_grain, mass, f_out, t_out):
    """Grain loads from member loads (serial: one summation order on any thread count)."""
    for k in range(rows.shape[0]):
        i = rows[k]
        c = grain[k]
        fx = force[i, 0] - contact_mass[i] * g[0]
        fy = force[i, 1] - contact_mass[i] * g[1]
        fz = force[i, 2] - contact_mass[i] * g[2]
        rx = position[i, 0] - x_grain[c, 0]
        ry = position[i, 1] - x_grain[c, 1]
        rz = position[i, 2] - x_grain[c, 2]
        f_out[c, 0] += fx
        f_out[c, 1] += fy
        f_out[c, 2] += fz
        t_out[c, 0] += ry * fz - rz * fy + torque[i, 0]
        t_out[c, 1] += rz * fx - rx * fz + torque[i, 1]
        t_out[c, 2] += rx * fy - ry * fx + torque[i, 2]
    for c in range(mass.shape[0]):
        for a in range(3):
            f_out[c, a] += mass[c] * g[a]


# Helpers index the grain row c of whole arrays: views of rows would cost a reference count each.

@njit(cache=True, inline="always")
def _omega(rotation, ang, inertia, c, out):
    """omega[c] = R I^-1 R^T L of grain c into out[c] [3]."""
    for a in range(3):
        out[c, a] = 0.0
    for k in range(3):
        lb = (rotation[c, 0, k] * ang[c, 0] + rotation[c, 1, k] * ang[c, 1] + rotation[c, 2, k] * ang[c, 2]) \
            / inertia[c, k]
        for a in range(3):
            out[c, a] += rotation[c, a, k] * lb


@njit(cache=True, inline="always")
def _turn(axis, phi, qw, qx, qy, qz, l0, l1, l2):
    """One sub-rotation of the splitting: q <- q (cos(phi/2), sin(phi/2) e_axis), and the body-frame
    angular momentum turned by -phi about that axis."""
    y = 0.5 * phi
    if abs(y) < 5e-3:
        # A DEM step turns a grain by far less than 1e-2 rad: the series to y^8 is exact to round-off
        # there (next term below 1e-26) and several times cheaper than the library calls.
        y2 = y * y
        sw = y * (1.0 - y2 / 6.0 * (1.0 - y2 / 20.0 * (1.0 - y2 / 42.0)))
        cw = 1.0 - y2 / 2.0 * (1.0 - y2 / 12.0 * (1.0 - y2 / 30.0 * (1.0 - y2 / 56.0)))
    else:
        cw = math.cos(y)
        sw = math.sin(y)
    cp = cw * cw - sw * sw       # cos(phi), sin(phi) from the half angle
    sp = 2.0 * sw * cw
    if axis == 0:
        return (qw * cw - qx * sw, qx * cw + qw * sw, qy * cw + qz * sw, qz * cw - qy * sw,
                l0, cp * l1 + sp * l2, -sp * l1 + cp * l2)
    if axis == 1:
        return (qw * cw - qy * sw, qx * cw - qz * sw, qy * cw + qw * sw, qz * cw + qx * sw,
                -sp * l2 + cp * l0, l1, cp * l2 + sp * l0)
    return (qw * cw - qz * sw, qx * cw + qy * sw, qy * cw - qx * sw, qz * cw + qw * sw,
            cp * l0 + sp * l1, -sp * l0 + cp * l1, l2)


@njit(cache=True, parallel=True)
def _begin(x, v, q, ang, force, torque, mass, inertia, dt):
    """Half kick, drift and the free rotation 1(dt/2) 2(dt/2) 3(dt) 2(dt/2) 1(dt/2) of every grain (in
    place); returns the rotation matrices [G, 3, 3] and angular velocities [G, 3] of the new pose.
    Each sub-rotation is one pass over the grains: a grain's five turns form one dependency chain, so
    the passes let the processor overlap grains (3x faster than a grain at a time)."""
    n = mass.shape[0]
    h = 0.5 * dt
    rotation = np.empty((n, 3, 3))
    omega = np.empty((n, 3))
    lb = np.empty((n, 3))
    for c in prange(n):
        for a in range(3):
            v[c, a] += h * force[c, a] / mass[c]
            ang[c, a] += h * torque[c, a]
            x[c, a] += dt * v[c, a]
        quaternion_row_to_matrix(q, c, rotation)
        for k in range(3):
            lb[c, k] = rotation[c, 0, k] * ang[c, 0] + rotation[c, 1, k] * ang[c, 1] + rotation[c, 2, k] * ang[c, 2]
    for axis, step in ((0, h), (1, h), (2, dt), (1, h), (0, h)):
        for c in prange(n):
            qw, qx, qy, qz, l0, l1, l2 = _turn(axis, step * lb[c, axis] / inertia[c, axis], q[c, 0], q[c, 1],
                                               q[c, 2], q[c, 3], lb[c, 0], lb[c, 1], lb[c, 2])
            q[c, 0], q[c, 1], q[c, 2], q[c, 3] = qw, qx, qy, qz
            lb[c, 0], lb[c, 1], lb[c, 2] = l0, l1, l2
    for c in prange(n):
        norm = math.sqrt(q[c, 0] * q[c, 0] + q[c, 1] * q[c, 1] + q[c, 2] * q[c, 2] + q[c, 3] * q[c, 3])
        for a in range(4):
            q[c, a] /= norm
        quaternion_row_to_matrix(q, c, rotation)
        _omega(rotation, ang, inertia, c, omega)
    return rotation, omega


@njit(cache=True, parallel=True)
def _kick(v, q, ang, force, torque, mass, inertia, h):
    """Kick every grain by h [s] (in place); returns the angular velocities [G, 3]."""
    n = mass.shape[0]
    omega = np.empty((n, 3))
    rotation = np.empty((n, 3, 3))
    for c in prange(n):
        for a in range(3):
            v[c, a] += h * force[c, a] / mass[c]
            ang[c, a] += h * torque[c, a]
        quaternion_row_to_matrix(q, c, rotation)
        _omega(rotation, ang, inertia, c, omega)
    return omega


@njit(cache=True, parallel=True)
def _place_members(rows, grain, rotation, omega, x_grain, v_grain, offset, x, v, w, x_ref, displacement2):
    """Members to their grains' pose and twist: x = X + R o, v = V + omega x (x - X), spin omega; and
    their squared displacement since the last rebuild."""
    for k in prange(rows.shape[0]):
        i = rows[k]
        c = grain[k]
        o0, o1, o2 = offset[i, 0], offset[i, 1], offset[i, 2]
        r0 = rotation[c, 0, 0] * o0 + rotation[c, 0, 1] * o1 + rotation[c, 0, 2] * o2
        r1 = rotation[c, 1, 0] * o0 + rotation[c, 1, 1] * o1 + rotation[c, 1, 2] * o2
        r2 = rotation[c, 2, 0] * o0 + rotation[c, 2, 1] * o1 + rotation[c, 2, 2] * o2
        x[i, 0] = x_grain[c, 0] + r0
        x[i, 1] = x_grain[c, 1] + r1
        x[i, 2] = x_grain[c, 2] + r2
        d0 = x[i, 0] - x_ref[i, 0]
        d1 = x[i, 1] - x_ref[i, 1]
        d2 = x[i, 2] - x_ref[i, 2]
        displacement2[i] = d0 * d0 + d1 * d1 + d2 * d2
        v[i, 0] = v_grain[c, 0] + omega[c, 1] * r2 - omega[c, 2] * r1
        v[i, 1] = v_grain[c, 1] + omega[c, 2] * r0 - omega[c, 0] * r2
        v[i, 2] = v_grain[c, 2] + omega[c, 0] * r1 - omega[c, 1] * r0
        for a in range(3):
            w[i, a] = omega[c, a]


@njit(cache=True, parallel=True)
def _member_velocities(rows, grain, omega, x_grain, v_grain, x, v, w):
    """Members' velocities and spins from their grains' twist at the current pose."""
    for k in prange(rows.shape[0]):
        i = rows[k]
        c = grain[k]
        rx = x[i, 0] - x_grain[c, 0]
        ry = x[i, 1] - x_grain[c, 1]
        rz = x[i, 2] - x_grain[c, 2]
        v[i, 0] = v_grain[c, 0] + omega[c, 1] * rz - omega[c, 2] * ry
        v[i, 1] = v_grain[c, 1] + omega[c, 2] * rx - omega[c, 0] * rz
        v[i, 2] = v_grain[c, 2] + omega[c, 0] * ry - omega[c, 1] * rx
        for a in range(3):
            w[i, a] = omega[c, a]
