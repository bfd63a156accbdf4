"""`MachineFreeBodies`: rigid bodies moved by the bulk alone (6-DOF, issue 20), as a machine model.

Each body is integrated from gravity, the contact loads the coupling hands over (the torque about its
reference point, moved to the centre of mass here) and optional springs to the world:
a linear spring-damper to its start position and a torsion spring-damper to its start orientation
(torque -k_r theta with theta the rotation vector from the start orientation). Forces and torques
can be switched off per world axis (`lock_force`, `lock_torque`). The integrator is
`dembody.physics.rigid_body.RigidBodies` (leapfrog with the symmetric principal-axis splitting for
the rotation, order 2; the gyroscopic term kept): the pose is advanced from the current state, never
re-accumulated from increments of the mesh, so the meshes (posed from the pose each step) do not
drift. A full inertia tensor is diagonalised once; the integrator runs in the principal frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dembody.mbs.protocol import (
    BodyLoad,
    BodyState,
    BuiltInMachine,
    MachineArraysFromDicts,
    MachineStateError,
    check_load_names,
    check_state_text,
    state_scalar,
)
from dembody.physics.rigid_body import RigidBodies, quaternion_multiply, to_world


def _bad(name: str, value, allowed: str) -> ValueError:
    return ValueError(f"{name} = {value!r} is not allowed (allowed: {allowed})")


def _matrix_to_quaternion(r: np.ndarray) -> np.ndarray:
    from dembody.geometry.rotation import matrix_to_quaternion
    return np.asarray(matrix_to_quaternion(r), dtype=np.float64)


def _rotation_vector(q: np.ndarray) -> np.ndarray:
    """Rotation vector [rad] (axis times angle in (-pi, pi]) of a unit quaternion (w, x, y, z)."""
    q = q if q[0] >= 0.0 else -q
    s = float(np.linalg.norm(q[1:]))
    if s < 1e-300:
        return np.zeros(3)
    angle = 2.0 * math.atan2(s, q[0])
    return q[1:] / s * angle


def _conjugate(q: np.ndarray) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]])


@dataclass
class FreeBody:
    """One free body, SI: `mass` [kg]; `inertia` [kg m^2] about the centre of mass in the body frame,
    a (3, 3) tensor or its diagonal (3,); `centre_of_mass` and `reference_point` [m] in the body
    frame (the machine takes loads about the reference point and reports its state, as the engine
    does); the start pose of the body frame `position` [m] (its origin) and `quaternion` (w, x, y, z);
    `velocity` [m/s] of the centre of mass and `angular_velocity` [rad/s] (world);
    `gravity` [m/s^2]; `lock_force` / `lock_torque`: world axes whose force / torque is switched
    off; `spring_stiffness` [N/m] and `spring_damping` [N s/m] to the start position,
    `torsion_stiffness` [N m/rad] and `torsion_damping` [N m s/rad] to the start orientation."""

    name: str
    mass: float
    inertia: object
    position: tuple = (0.0, 0.0, 0.0)
    quaternion: tuple = (1.0, 0.0, 0.0, 0.0)
    velocity: tuple = (0.0, 0.0, 0.0)
    angular_velocity: tuple = (0.0, 0.0, 0.0)
    centre_of_mass: tuple = (0.0, 0.0, 0.0)
    reference_point: tuple = (0.0, 0.0, 0.0)
    gravity: tuple = (0.0, 0.0, -9.81)
    lock_force: tuple = (False, False, False)
    lock_torque: tuple = (False, False, False)
    spring_stiffness: float = 0.0
    spring_damping: float = 0.0
    torsion_stiffness: float = 0.0
    torsion_damping: float = 0.0
    principal_inertia: np.ndarray = field(init=False, repr=False)
    principal_rotation: np.ndarray = field(init=False, repr=False)   # quaternion: principal frame in the body frame

    def __post_init__(self) -> None:
        who = f"free body {self.name!r}"
        if not (isinstance(self.mass, (int, float)) and math.isfinite(self.mass) and self.mass > 0):
            raise _bad(f"{who}: mass", self.mass, "finite, > 0 kg")
        tensor = np.asarray(self.inertia, dtype=np.float64)
        if tensor.shape == (3,):
            tensor = np.diag(tensor)
        if tensor.shape != (3, 3) or not np.all(np.isfinite(tensor)) or not np.allclose(tensor, tensor.T, rtol=1e-9,
                                                                                          atol=1e-15):
            raise _bad(f"{who}: inertia", np.asarray(self.inertia).tolist(), "a finite symmetric (3, 3) tensor or "
                                                                             "its diagonal (3,) [kg m^2]")
        values, vectors = np.linalg.eigh(0.5 * (tensor + tensor.T))
        if not values.min() > 0.0:
            raise _bad(f"{who}: inertia", tensor.tolist(), f"positive definite (eigenvalues {values.tolist()})")
        a, b, c = values
        if a + b < c * (1.0 - 1e-9):
            raise _bad(f"{who}: inertia", tensor.tolist(), "a rigid body's principal moments: I1 + I2 >= I3 "
                                                           f"({a:.6g} + {b:.6g} < {c:.6g})")
        if np.linalg.det(vectors) < 0:
            vectors[:, 2] *= -1.0
        self.principal_inertia = values
        self.principal_rotation = _matrix_to_quaternion(vectors)
        for key in ("spring_stiffness", "spring_damping", "torsion_stiffness", "torsion_damping"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise _bad(f"{who}: {key}", v, "finite, >= 0")
        for key, n in (("position", 3), ("quaternion", 4), ("velocity", 3), ("angular_velocity", 3), ("gravity", 3),
                       ("lock_force", 3), ("lock_torque", 3), ("centre_of_mass", 3), ("reference_point", 3)):
            arr = np.asarray(getattr(self, key))
            if arr.shape != (n,) or (arr.dtype.kind == "f" and not np.all(np.isfinite(arr))):
                raise _bad(f"{who}: {key}", getattr(self, key), f"{n} finite components")
        q = np.asarray(self.quaternion, float)
        if not np.linalg.norm(q) > 0:
            raise _bad(f"{who}: quaternion", self.quaternion, "a non-zero quaternion (it is normalised)")


class MachineFreeBodies(BuiltInMachine, MachineArraysFromDicts):
    """Free bodies (`FreeBody`) as a machine model: each coupling step takes the contact loads of
    its bodies (world, about the centres of mass), adds gravity and the springs, switches off the
    locked components and advances the poses (`RigidBodies.step`)."""

    def __init__(self, bodies: list[FreeBody]) -> None:
        if not bodies:
            raise _bad("bodies", bodies, "at least one FreeBody")
        names = [b.name for b in bodies]
        if len(set(names)) != len(names):
            raise _bad("bodies", names, "unique names")
        self.bodies = list(bodies)
        self._names = names
        self._loads = {n: BodyLoad() for n in names}
        self._states = {n: BodyState() for n in names}
        self.t = math.nan
        self.t0 = math.nan
        self._initialized = False
        self.rigid: RigidBodies | None = None

    # ------------------------------------------------------------------ protocol
    def body_names(self) -> list[str]:
        """Names of the free bodies."""
        return list(self._names)

    def initialize(self, t0: float = 0.0) -> None:
        """Start poses and velocities at t0 [s]; loads reset to zero."""
        if not math.isfinite(t0):
            raise _bad("MachineFreeBodies.initialize: t0", t0, "finite")
        b = self.bodies
        q_body = np.array([np.asarray(x.quaternion, float) / np.linalg.norm(x.quaternion) for x in b])
        q_principal = quaternion_multiply(q_body, np.array([x.principal_rotation for x in b]))
        self._com_body = np.array([x.centre_of_mass for x in b], dtype=np.float64)
        self._ref_body = np.array([x.reference_point for x in b], dtype=np.float64)
        com = np.array([x.position for x in b], dtype=np.float64) + to_world(q_body, self._com_body)
        self.rigid = RigidBodies([x.mass for x in b], [x.principal_inertia for x in b], com,
                                 q_principal, [x.velocity for x in b], [x.angular_velocity for x in b])
        self._anchor = com.copy()
        self._q0 = q_principal.copy()
        self.t = self.t0 = float(t0)
        for load in self._loads.values():
            load.force[:] = 0.0
            load.torque[:] = 0.0
        self._initialized = True
        self._write_states()

    def apply_loads(self, loads: dict[str, BodyLoad]) -> None:
        """Contact loads (world, torque about each body's reference point) held over the next step."""
        check_load_names(type(self).__name__, loads, self._names)
        for name, load in loads.items():
            self._loads[name].force[:] = load.force
            self._loads[name].torque[:] = load.torque

    def total_loads(self) -> tuple[np.ndarray, np.ndarray]:
        """Force [N] and torque [N m] ([n, 3], world, about the centres of mass) the next step uses:
        contact loads + gravity + springs, locked components off."""
        r = self.rigid
        force = np.array([self._loads[n].force for n in self._names])
        torque = np.array([self._loads[n].torque for n in self._names])
        torque += np.cross(self._reference_offsets(), force)       # about the centre of mass
        omega = r.angular_velocity()
        for k, b in enumerate(self.bodies):
            force[k] += b.mass * np.asarray(b.gravity, float)
            force[k] -= b.spring_stiffness * (r.position[k] - self._anchor[k]) + b.spring_damping * r.velocity[k]
            if b.torsion_stiffness or b.torsion_damping:
                theta = _rotation_vector(quaternion_multiply(r.quaternion[k:k + 1], _conjugate(self._q0[k])[None])[0])
                torque[k] -= b.torsion_stiffness * theta + b.torsion_damping * omega[k]
            force[k, np.asarray(b.lock_force, bool)] = 0.0
            torque[k, np.asarray(b.lock_torque, bool)] = 0.0
        return force, torque

    def step(self, t: float, dt: float) -> None:
        """Advance from t [s] to t + dt [s] with the held loads."""
        if not self._initialized:
            raise RuntimeError("MachineFreeBodies.step called before initialize()")
        if not dt > 0:
            raise _bad("MachineFreeBodies.step: dt", dt, "> 0 s")
        if abs(t - self.t) > 1e-9 * max(1.0, abs(t)):
            raise _bad("MachineFreeBodies.step: t", t, f"the model time {self.t!r} s")
        force, torque = self.total_loads()
        self.rigid.step(dt, force, torque)
        self.t = t + dt
        self._write_states()

    def _body_quaternions(self) -> np.ndarray:
        return quaternion_multiply(self.rigid.quaternion,
                                   np.array([_conjugate(b.principal_rotation) for b in self.bodies]))

    def _reference_offsets(self) -> np.ndarray:
        """Reference point minus centre of mass [m] (world, [n, 3]) at the current pose."""
        return to_world(self._body_quaternions(), self._ref_body - self._com_body)

    def _write_states(self) -> None:
        r = self.rigid
        omega = r.angular_velocity()
        q_body = self._body_quaternions()
        offset = to_world(q_body, self._ref_body - self._com_body)
        for k, name in enumerate(self._names):
            st = self._states[name]
            st.position[:] = r.position[k] + offset[k]
            st.quaternion[:] = q_body[k]
            st.velocity[:] = r.velocity[k] + np.cross(omega[k], offset[k])
            st.angular_velocity[:] = omega[k]

    def body_states(self) -> dict[str, BodyState]:
        """States at the reference points (position, body-frame quaternion, velocity, angular
        velocity; arrays reused) now."""
        if not self._initialized:
            raise RuntimeError("MachineFreeBodies.body_states called before initialize()")
        return self._states

    def kinetic_energy(self) -> np.ndarray:
        """Kinetic energy [J] per body."""
        return self.rigid.kinetic_energy()

    # ------------------------------------------------------------------ checkpoints
    def machine_state(self) -> dict[str, np.ndarray]:
        """`MachineCheckpoint.machine_state`: time, the integrator's arrays, the held loads."""
        if not self._initialized:
            raise MachineStateError("MachineFreeBodies: machine_state asked before initialize()")
        state = {"kind": np.array("MachineFreeBodies"), "initial_time": np.array(self.t0), "time": np.array(self.t),
                 "loads/force": np.array([self._loads[n].force for n in self._names]),
                 "loads/torque": np.array([self._loads[n].torque for n in self._names])}
        for key, value in self.rigid.state_dict().items():
            state[f"rigid/{key}"] = value
        return state

    def restore_machine_state(self, state: dict[str, np.ndarray]) -> None:
        """`MachineCheckpoint.restore_machine_state`: the saved time, poses, velocities and loads."""
        who = "MachineFreeBodies"
        check_state_text(state, "kind", who, who)
        self.initialize(float(state_scalar(state, "initial_time", who)))
        force = np.asarray(state_scalar(state, "loads/force", who), dtype=np.float64)
        if force.shape != (len(self._names), 3):
            raise MachineStateError(f"{who}: the saved state has {len(force)} bodies; this machine has {len(self._names)}")
        torque = np.asarray(state_scalar(state, "loads/torque", who), dtype=np.float64)
        self.rigid.load_state_dict({k[len("rigid/"):]: v for k, v in state.items() if k.startswith("rigid/")})
        self.t = float(state_scalar(state, "time", who))
        for k, n in enumerate(self._names):
            self._loads[n].force[:] = force[k]
            self._loads[n].torque[:] = torque[k]
        self._write_states()

