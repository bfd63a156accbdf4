"""Rigid bodies: what the particle engine and the machine model share.

A `RigidBody` has a pose (position of its origin [m], orientation quaternion (w, x, y, z)), a twist
(velocity of its origin [m/s], angular velocity [rad/s], world frame), a reference point fixed in the
body (the point about which loads are reported and exchanged with the machine, Fig. 4-9), attached
triangle meshes in the body frame, and the force [N] and torque [N m] the particles put on it in the
last step (torque about the current reference point). Its state is set each step either by a
prescribed `Motion` or from outside (a machine model) through `set_state`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from dembody.geometry.mesh import TriangleMesh
from dembody.geometry.rotation import axis_angle_matrix, matrix_to_quaternion, quaternion_to_matrix

REFERENCE_POINT_LIMIT = 1.0e4  # m: a reference point farther than this from the body is refused


# ---------------------------------------------------------------- motions
def _cross(a, b) -> np.ndarray:
    """a x b of two 3-vectors (np.cross costs tens of microseconds a call; motions run every step)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


class Motion:
    """A rigid motion applied to the body's initial pose: y = R(t) x + d(t).

    `transform(t)` returns (R [3, 3], d [m], omega [rad/s], d_dot [m/s]); a point y on the body then
    moves with dy/dt = omega x (y - d) + d_dot."""

    def transform(self, t: float):  # pragma: no cover - interface
        raise NotImplementedError


@dataclass
class MotionLinear(Motion):
    """Constant translation `velocity` [m/s] from time `start` [s] on."""

    velocity: tuple[float, float, float]
    start: float = 0.0

    def transform(self, t):
        v = np.asarray(self.velocity, float)
        moving = t >= self.start
        return np.eye(3), v * max(0.0, t - self.start), np.zeros(3), v if moving else np.zeros(3)


@dataclass
class MotionRotation(Motion):
    """Rotation at `angular_speed` [rad/s] about `axis` through `point` [m], from `start` [s] on."""

    axis: tuple[float, float, float]
    point: tuple[float, float, float]
    angular_speed: float
    start: float = 0.0

    def transform(self, t):
        ax, ay, az = (float(c) for c in self.axis)
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        a = np.array([ax / norm, ay / norm, az / norm])
        p = np.asarray(self.point, float)
        tau = max(0.0, t - self.start)
        r = axis_angle_matrix(a, self.angular_speed * tau)
        omega = self.angular_speed * a if t >= self.start else np.zeros(3)
        rp = r @ p
        return r, p - rp, omega, -_cross(omega, rp)


@dataclass
class MotionSinusoid(Motion):
    """Translation d(t) = amplitude [m] (sin(2 pi f t + phase) - sin(phase)), frequency f [Hz]."""

    amplitude: tuple[float, float, float]
    frequency: float
    phase: float = 0.0

    def transform(self, t):
        a = np.asarray(self.amplitude, float)
        w = 2 * math.pi * self.frequency
        return (np.eye(3), a * (math.sin(w * t + self.phase) - math.sin(self.phase)), np.zeros(3),
                a * w * math.cos(w * t + self.phase))


@dataclass
class MotionSuperposition(Motion):
    """Motions applied one after the other: y = g_n(...g_2(g_1(x))). A rotation followed by a
    translation turns about an axis that itself translates."""

    motions: list[Motion]

    def transform(self, t):
        r, d, omega, d_dot = np.eye(3), np.zeros(3), np.zeros(3), np.zeros(3)
        for m in self.motions:
            r2, d2, w2, dd2 = m.transform(t)
            # y = R2 (R x + d) + d2
            d_dot = _cross(w2, r2 @ d) + r2 @ d_dot + dd2
            omega = w2 + r2 @ omega
            d = r2 @ d + d2
            r = r2 @ r
        return r, d, omega, d_dot


@dataclass
class MotionFunction(Motion):
    """Any motion from Python: `function(t)` returns (R [3, 3] or quaternion (w, x, y, z), d [m],
    omega [rad/s], d_dot [m/s]) as in `Motion.transform`."""

    function: Callable[[float], tuple]

    def transform(self, t):
        r, d, omega, d_dot = self.function(t)
        r = np.asarray(r, float)
        if r.shape == (4,):
            r = quaternion_to_matrix(r)
        return r, np.asarray(d, float), np.asarray(omega, float), np.asarray(d_dot, float)


MOTION_KINDS = {"linear": MotionLinear, "rotation": MotionRotation, "sinusoid": MotionSinusoid}


# ---------------------------------------------------------------- the body
@dataclass
class RigidBody:
    """A rigid body carrying meshes (body frame) with a material; see the module docstring."""

    name: str
    meshes: list[TriangleMesh] = field(default_factory=list)
    material: str = "steel"
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    quaternion: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    reference_point: np.ndarray = field(default_factory=lambda: np.zeros(3))  # body frame [m]
    motion: Motion | None = None
    force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    torque: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        for attr in ("position", "velocity", "angular_velocity", "reference_point"):
            value = np.asarray(getattr(self, attr), dtype=float).reshape(3)
            if not np.all(np.isfinite(value)):
                raise ValueError(f"body '{self.name}': {attr} = {value.tolist()} is invalid; allowed: finite values")
            setattr(self, attr, value)
        q = np.asarray(self.quaternion, float).reshape(4)
        if not (np.all(np.isfinite(q)) and np.linalg.norm(q) > 0):
            raise ValueError(f"body '{self.name}': quaternion = {q.tolist()} is invalid; allowed: a non-zero (w, x, y, z)")
        self.quaternion = q / np.linalg.norm(q)
        if np.linalg.norm(self.reference_point) > REFERENCE_POINT_LIMIT:
            raise ValueError(f"body '{self.name}': reference_point = {self.reference_point.tolist()} is invalid; "
                             f"allowed: within {REFERENCE_POINT_LIMIT:g} m of the body origin")
        self._initial = (self.position.copy(), quaternion_to_matrix(self.quaternion))

    @property
    def rotation(self) -> np.ndarray:
        """Body-to-world rotation matrix."""
        return quaternion_to_matrix(self.quaternion)

    def reference_point_world(self) -> np.ndarray:
        """Current position of the reference point [m]."""
        return self.position + self.rotation @ self.reference_point

    def point_velocity(self, point) -> np.ndarray:
        """Velocity [m/s] of the body-fixed point now at `point` [m]."""
        return self.velocity + np.cross(self.angular_velocity, np.asarray(point, float) - self.position)

    def set_state(self, position, quaternion, velocity, angular_velocity) -> None:
        """Set pose and twist of the body origin (world frame); the door for machine models."""
        self.position = np.asarray(position, float).reshape(3)
        q = np.asarray(quaternion, float).reshape(4)
        self.quaternion = q / np.linalg.norm(q)
        self.velocity = np.asarray(velocity, float).reshape(3)
        self.angular_velocity = np.asarray(angular_velocity, float).reshape(3)

    def set_reference_state(self, position, quaternion, velocity, angular_velocity) -> None:
        """Set pose and twist given at the reference point (as machine models report them)."""
        q = np.asarray(quaternion, float).reshape(4)
        r = quaternion_to_matrix(q)
        offset = r @ self.reference_point
        w = np.asarray(angular_velocity, float).reshape(3)
        self.set_state(np.asarray(position, float) - offset, q, np.asarray(velocity, float) - np.cross(w, offset), w)

    def reference_point_velocity(self) -> np.ndarray:
        """Velocity [m/s] of the reference point."""
        return self.point_velocity(self.reference_point_world())

    def advance(self, dt: float) -> None:
        """Move the body over dt [s] with its current twist held constant."""
        w = np.linalg.norm(self.angular_velocity)
        if w > 0:
            r = axis_angle_matrix(self.angular_velocity / w, w * dt)
            self.quaternion = matrix_to_quaternion(r @ self.rotation)
        self.position = self.position + self.velocity * dt

    @property
    def initial_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(position [m], rotation matrix) of the body at creation: what a prescribed motion moves."""
        return self._initial

    def apply_motion(self, t: float) -> None:
        """Move the body by its prescribed motion to time t [s] (no-op without a motion)."""
        if self.motion is None:
            return
        x0, r0 = self.initial_pose
        r, d, omega, d_dot = self.motion.transform(t)
        position = r @ x0 + d
        self.set_state(position, matrix_to_quaternion(r @ r0), np.cross(omega, position - d) + d_dot, omega)
