"""Rigid bodies moved by the loads on them (issue 20): one integrator, vectorised over n bodies, for
free mesh bodies (`dembody.mbs.free_body`) and multisphere grains.

State (world frame, SI): centre-of-mass position x [m] and velocity v [m/s], orientation quaternion
q = (w, x, y, z) (body frame -> world; the body frame is the principal frame), angular momentum
L [kg m^2/s] about the centre of mass; per body mass m [kg] and principal inertia I = (I1, I2, I3)
[kg m^2].

Scheme (order 2, time reversible; docs/rigid_bodies.md): a leapfrog. With the force F and torque T
at the current pose,

    v += dt F / m,  L += dt T            (kick; with the previous step's half kick fused in)
    x += dt v,  q <- free rotation of q with L for dt

where the free rotation is the splitting of Dullweber, Leimkuhler and McLachlan (J. Chem. Phys. 107,
5840, 1997): exact rotations about the principal axes, axis 1 for dt/2, axis 2 for dt/2, axis 3 for
dt, axis 2 for dt/2, axis 1 for dt/2. Each sub-rotation turns the body about one of its own axes
by phi = h L_k / I_k, so L stays the same in the world and |L| exactly; the gyroscopic term
omega x (I omega) of the Euler equations is in the free rotation itself (nothing is dropped). The
quaternion is renormalised after each step (the sub-rotations are unit quaternions; this removes
round-off only).
"""

from __future__ import annotations

import numpy as np


def _rows(a, width: int, name: str) -> np.ndarray:
    arr = np.ascontiguousarray(a, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr.reshape(1, -1)
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{name} has shape {arr.shape}; allowed: (n, {width})")
    return arr


def quaternion_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products a b of quaternions (w, x, y, z), rows [n, 4]."""
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def rotation_matrices(q: np.ndarray) -> np.ndarray:
    """Rotation matrices [n, 3, 3] (body -> world) of unit quaternions q [n, 4]."""
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1)], axis=-2)


def to_body(q: np.ndarray, v_world: np.ndarray) -> np.ndarray:
    """World vectors [n, 3] in the body frames of q [n, 4] (R^T v)."""
    return np.einsum("nji,nj->ni", rotation_matrices(q), v_world)


def to_world(q: np.ndarray, v_body: np.ndarray) -> np.ndarray:
    """Body-frame vectors [n, 3] in the world (R v)."""
    return np.einsum("nij,nj->ni", rotation_matrices(q), v_body)


def angular_velocity(q: np.ndarray, angular_momentum: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """omega [rad/s] (world, [n, 3]) = R I^-1 R^T L of orientation q, angular momentum L [kg m^2/s]
    and principal inertia I [kg m^2] ([n, 3])."""
    return to_world(q, to_body(q, angular_momentum) / inertia)


def angular_momentum_of(q: np.ndarray, omega_world: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """L [kg m^2/s] (world) = R I R^T omega of an angular velocity omega [rad/s] (world)."""
    return to_world(q, to_body(q, omega_world) * inertia)


def _axis_rotation(phi: np.ndarray, axis: int) -> np.ndarray:
    """Unit quaternions of rotations by phi [rad] ([n]) about body axis `axis` (0, 1, 2)."""
    out = np.zeros(phi.shape + (4,))
    out[..., 0] = np.cos(0.5 * phi)
    out[..., 1 + axis] = np.sin(0.5 * phi)
    return out


def _rotate_about(l_body: np.ndarray, phi: np.ndarray, axis: int) -> np.ndarray:
    """L in the body frame after the body turned by phi about its axis `axis`: rotated by -phi."""
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    c, s = np.cos(phi), np.sin(phi)
    out = l_body.copy()
    out[:, i] = c * l_body[:, i] + s * l_body[:, j]
    out[:, j] = -s * l_body[:, i] + c * l_body[:, j]
    return out


def free_rotation(q: np.ndarray, angular_momentum: np.ndarray, inertia: np.ndarray, dt: float) -> np.ndarray:
    """Orientation after a torque-free rotation for dt [s] with world angular momentum L (kept),
    by the symmetric splitting 1(dt/2) 2(dt/2) 3(dt) 2(dt/2) 1(dt/2) (module docstring); returns
    the new unit quaternions [n, 4]."""
    l_body = to_body(q, angular_momentum)
    out = q.copy()
    for axis, h in ((0, 0.5 * dt), (1, 0.5 * dt), (2, dt), (1, 0.5 * dt), (0, 0.5 * dt)):
        phi = h * l_body[:, axis] / inertia[:, axis]
        out = quaternion_multiply(out, _axis_rotation(phi, axis))
        l_body = _rotate_about(l_body, phi, axis)
    return out / np.linalg.norm(out, axis=1)[:, None]


class RigidBodies:
    """n rigid bodies (see the module docstring for frames and units): `position`, `quaternion` of the
    current pose; `velocity` [m/s] and `angular_momentum` [kg m^2/s] at the pose's time (predicted
    half a step ahead of the leapfrog's half-step values with the last loads: exact for constant
    loads, O(dt^2) otherwise); `mass`, `inertia`. `step(dt, force, torque)` advances by the leapfrog
    of the module docstring with the loads [N], [N m] of the current pose."""

    def __init__(self, mass, inertia, position, quaternion=None, velocity=None, angular_velocity=None) -> None:
        self.mass = np.ascontiguousarray(mass, dtype=np.float64).reshape(-1)
        n = len(self.mass)
        self.inertia = _rows(inertia, 3, "inertia")
        self.position = _rows(position, 3, "position").copy()
        if self.inertia.shape[0] != n or self.position.shape[0] != n:
            raise ValueError(f"mass has {n} bodies, inertia {self.inertia.shape[0]}, position {self.position.shape[0]}; "
                             "allowed: one row per body")
        if not (np.all(np.isfinite(self.mass)) and np.all(self.mass > 0)):
            raise ValueError(f"mass = {self.mass.tolist()} kg; allowed: finite, > 0")
        if not (np.all(np.isfinite(self.inertia)) and np.all(self.inertia > 0)):
            raise ValueError(f"inertia = {self.inertia.tolist()} kg m^2; allowed: finite, > 0 (a positive-definite "
                             "principal inertia)")
        q = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)) if quaternion is None else _rows(quaternion, 4, "quaternion")
        norm = np.linalg.norm(q, axis=1)
        if not np.all(norm > 0):
            raise ValueError("quaternion: a zero quaternion; allowed: any non-zero (it is normalised)")
        self.quaternion = q / norm[:, None]
        self.velocity = np.zeros((n, 3)) if velocity is None else _rows(velocity, 3, "velocity").copy()
        omega = np.zeros((n, 3)) if angular_velocity is None else _rows(angular_velocity, 3, "angular_velocity")
        self.angular_momentum = angular_momentum_of(self.quaternion, omega, self.inertia)
        self._v_half = self.velocity.copy()      # leapfrog values half a step behind the next pose
        self._l_half = self.angular_momentum.copy()
        self._dt_last = 0.0                      # 0: the next kick is the first (by dt / 2)

    @property
    def count(self) -> int:
        return len(self.mass)

    def step(self, dt: float, force, torque) -> None:
        """Advance by dt [s] with the force [N] and torque [N m] ([n, 3], world, about the centres of
        mass) at the current pose: kick by (dt_last + dt) / 2 (dt / 2 the first time: the velocities
        given at the start are at the pose's time), drift, free rotation."""
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt = {dt!r} s; allowed: finite, > 0")
        f = _rows(force, 3, "force")
        t = _rows(torque, 3, "torque")
        kick = 0.5 * (self._dt_last + dt)
        if self._dt_last == 0.0:
            self._v_half, self._l_half = self.velocity.copy(), self.angular_momentum.copy()
        self._v_half += kick * f / self.mass[:, None]
        self._l_half += kick * t
        self.position += dt * self._v_half
        self.quaternion = free_rotation(self.quaternion, self._l_half, self.inertia, dt)
        self.velocity = self._v_half + 0.5 * dt * f / self.mass[:, None]
        self.angular_momentum = self._l_half + 0.5 * dt * t
        self._dt_last = float(dt)

    def angular_velocity(self) -> np.ndarray:
        """omega [rad/s] (world) of `angular_momentum` at the current orientation."""
        return angular_velocity(self.quaternion, self.angular_momentum, self.inertia)

    def kinetic_energy(self) -> np.ndarray:
        """Translational plus rotational kinetic energy [J] per body."""
        l_body = to_body(self.quaternion, self.angular_momentum)
        return 0.5 * self.mass * np.sum(self.velocity ** 2, axis=1) + 0.5 * np.sum(l_body ** 2 / self.inertia, axis=1)

    def state_dict(self) -> dict[str, np.ndarray]:
        """Everything a checkpoint needs to continue bit for bit (SI arrays)."""
        return {"position": self.position.copy(), "quaternion": self.quaternion.copy(),
                "velocity": self.velocity.copy(), "angular_momentum": self.angular_momentum.copy(),
                "velocity_half": self._v_half.copy(), "angular_momentum_half": self._l_half.copy(),
                "dt_last": np.array(self._dt_last)}

    def load_state_dict(self, d: dict) -> None:
        """Restore a `state_dict` of the same bodies."""
        for key in ("position", "quaternion", "velocity", "angular_momentum"):
            arr = np.asarray(d[key], dtype=np.float64)
            if arr.shape != getattr(self, key).shape:
                raise ValueError(f"rigid bodies: saved {key} has shape {arr.shape}; allowed: {getattr(self, key).shape}")
            setattr(self, key, arr.copy())
        self._v_half = np.asarray(d["velocity_half"], dtype=np.float64).copy()
        self._l_half = np.asarray(d["angular_momentum_half"], dtype=np.float64).copy()
        self._dt_last = float(d["dt_last"])
