"""`MachineAssembly`: built-in multibody components in minimal (joint) coordinates.

A tree of rigid bodies, each the child of one joint (revolute, prismatic or fixed) whose parent is
another body or the world. Joints are free, prescribed (a profile q(t)) or tied to another joint by a
gear/belt ratio. Force elements: point-to-point linear spring-dampers, torsional spring-dampers and
friction on joints, Kloss induction-motor drives on joints, gravity, and the external loads the DEM
puts on bodies (at each body's reference point).

Formulation (explicit joint-coordinate formulation, thesis Eq. 63-77 in minimal coordinates): all
joint coordinates are affine in the independent coordinates z, q = B z + b(t) (b from prescribed
joints and gear offsets). With the joint-space mass matrix M(q), the velocity-product terms h(q, q')
and the generalized forces Q (gravity, elements, loads) from body Jacobians,

    M = sum_k m_k Jc_k^T Jc_k + Jw_k^T I_k Jw_k,  h = sum_k m_k Jc_k^T a_c,k + Jw_k^T (I_k alpha_k + w_k x I_k w_k)
    (B^T M B) z'' = B^T (Q - h - M b'')

where Jc, Jw are the COM-velocity and angular-velocity Jacobians and a_c, alpha the accelerations at
q'' = 0. The state is y = (z, z'), integrated by any of `dembody.mbs.integrators`.

Frames: a body's frame coincides with its parent's frame at q = 0 and is rotated by q about the
(parent-frame) axis of a revolute joint; a prismatic joint translates it by q along its axis. The body's
reference point is at `joint.origin` (parent frame, relative to the parent's reference point) plus
`joint.child_offset` (child frame). The pose of the world is the identity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from dembody.mbs.base import MachineOde
from dembody.mbs.motor import FrequencyRamp, MotorKloss
from dembody.mbs.protocol import axis_rotation_matrix, quaternion_from_matrix

Profile = Callable[[float], tuple[float, float, float]]


def _v3(v, name: str) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 3 finite numbers, got {v!r}")
    return a


def _unit(v, name: str) -> np.ndarray:
    a = _v3(v, name)
    n = float(np.linalg.norm(a))
    if n == 0.0:
        raise ValueError(f"{name} must not be the zero vector")
    return a / n


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _cross_cols(a: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Column-wise a_j x r for a (3, n) matrix a."""
    return np.stack([a[1] * r[2] - a[2] * r[1], a[2] * r[0] - a[0] * r[2], a[0] * r[1] - a[1] * r[0]])


# ------------------------------------------------------------------------------------ components
@dataclass
class Body:
    """Rigid body: mass [kg], inertia [kg m^2] about the centre of mass in the body frame ((3,)
    principal values or (3, 3)), com [m] = centre of mass relative to the reference point (body frame).
    Meshes belong to the DEM side; they move with the reference point and orientation."""

    name: str
    mass: float
    inertia: object = (0.0, 0.0, 0.0)
    com: object = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mass) and self.mass >= 0):
            raise ValueError(f"body {self.name!r}: mass must be >= 0 kg, got {self.mass!r}")
        i = np.asarray(self.inertia, dtype=np.float64)
        if i.shape == (3,):
            i = np.diag(i)
        if i.shape != (3, 3) or not np.all(np.isfinite(i)):
            raise ValueError(f"body {self.name!r}: inertia must be 3 principal values or a 3x3 matrix [kg m^2]")
        if not np.allclose(i, i.T) or np.min(np.linalg.eigvalsh(i)) < -1e-12:
            raise ValueError(f"body {self.name!r}: inertia must be symmetric positive semi-definite")
        self.inertia = i
        self.com = _v3(self.com, f"body {self.name!r}: com")


@dataclass
class _Joint:
    name: str
    parent: str | None
    child: str
    origin: object = (0.0, 0.0, 0.0)
    child_offset: object = (0.0, 0.0, 0.0)

    def _check_common(self) -> None:
        self.origin = _v3(self.origin, f"joint {self.name!r}: origin")
        self.child_offset = _v3(self.child_offset, f"joint {self.name!r}: child_offset")


@dataclass
class _AxisJoint(_Joint):
    """A joint with one coordinate q along or about `axis` (parent frame, normalized here): free
    (`motion` None: initial q0, qd0) or prescribed by the profile q(t) `motion`."""

    axis: object = (0.0, 0.0, 1.0)
    q0: float = 0.0
    qd0: float = 0.0
    motion: Profile | None = None

    def __post_init__(self) -> None:
        self._check_common()
        self.axis = _unit(self.axis, f"joint {self.name!r}: axis")


@dataclass
class JointRevolute(_AxisJoint):
    """Revolute joint about `axis` (parent frame) through `origin` (parent frame) [m]; q [rad].
    `motion` None: free (initial q0 [rad], qd0 [rad/s]); else a profile q(t) (prescribed)."""

    axis: object = (0.0, 0.0, 1.0)


@dataclass
class JointPrismatic(_AxisJoint):
    """Prismatic joint along `axis` (parent frame); q [m]. Free or prescribed as `JointRevolute`."""

    axis: object = (1.0, 0.0, 0.0)


@dataclass
class JointFixed(_Joint):
    """Rigid connection (no coordinate): the child's reference point at origin + child_offset."""

    def __post_init__(self) -> None:
        self._check_common()


@dataclass
class GearRatio:
    """Gear or belt: q_driven = ratio * q_driver + const (velocities: w_driven = ratio * w_driver).
    An ideal, lossless, rigid transmission (reduction i = w_motor / w_rotor: driver = rotor joint,
    driven = motor joint, ratio = i)."""

    driver: str
    driven: str
    ratio: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.ratio) and self.ratio != 0):
            raise ValueError(f"gear {self.driver}->{self.driven}: ratio must be finite and non-zero, got {self.ratio!r}")


@dataclass
class SpringDamperLinear:
    """Point-to-point spring-damper: tension f = stiffness (l - rest_length) + damping l' [N], with
    l = |x_b - x_a| [m]; points in the frames of body_a / body_b (None: world) [m]; stiffness [N/m],
    damping [N s/m]."""

    name: str
    body_a: str | None
    point_a: object
    body_b: str | None
    point_b: object
    stiffness: float
    damping: float = 0.0
    rest_length: float = 0.0

    def __post_init__(self) -> None:
        self.point_a = _v3(self.point_a, f"spring {self.name!r}: point_a")
        self.point_b = _v3(self.point_b, f"spring {self.name!r}: point_b")
        for k in ("stiffness", "damping", "rest_length"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"spring {self.name!r}: {k} must be >= 0, got {v!r}")


@dataclass
class SpringDamperTorsional:
    """Torsional spring-damper on a revolute joint: torque -stiffness (q - q_rest) - damping q'
    [N m]; stiffness [N m/rad], damping [N m s/rad], q_rest [rad]."""

    joint: str
    stiffness: float
    damping: float = 0.0
    q_rest: float = 0.0

    def __post_init__(self) -> None:
        for k in ("stiffness", "damping"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"torsional spring on {self.joint!r}: {k} must be >= 0, got {v!r}")


@dataclass
class JointFriction:
    """Friction in a joint: -viscous q' - coulomb tanh(q' / speed) [N m or N]; viscous [N m s/rad],
    coulomb [N m], speed [rad/s] (smoothing of the Coulomb part)."""

    joint: str
    viscous: float = 0.0
    coulomb: float = 0.0
    speed: float = 0.05

    def __post_init__(self) -> None:
        if not (self.viscous >= 0 and self.coulomb >= 0 and self.speed > 0):
            raise ValueError(f"friction on {self.joint!r}: viscous, coulomb >= 0 and speed > 0 required")


@dataclass
class DriveKloss:
    """Induction-motor drive on a revolute joint (the motor shaft): torque M(q', f(t)) by the Kloss
    formula (Eq. 131-133). The motor's rotor inertia belongs to the body of that joint."""

    joint: str
    motor: MotorKloss = field(default_factory=MotorKloss)
    ramp: FrequencyRamp = field(default_factory=FrequencyRamp)


# --------------------------------------------------------------------------------------- assembly
_PARENT_WORLD = -1


class MachineAssembly(MachineOde):
    """Machine model from components (see module docstring). `gravity` [m/s^2] (3,)."""

    def __init__(self, bodies: list[Body], joints: list, gears: list[GearRatio] = (),
                 springs: list[SpringDamperLinear] = (), torsional: list[SpringDamperTorsional] = (),
                 friction: list[JointFriction] = (), drives: list[DriveKloss] = (), gravity=(0.0, 0.0, -9.81),
                 integrator=None) -> None:
        names = [b.name for b in bodies]
        if len(set(names)) != len(names):
            raise ValueError(f"MachineAssembly: body names must be unique, got {names}")
        super().__init__(names, integrator)
        self.bodies = list(bodies)
        self.gravity = _v3(gravity, "MachineAssembly.gravity")
        self._bidx = {n: i for i, n in enumerate(names)}
        jnames = [j.name for j in joints]
        if len(set(jnames)) != len(jnames):
            raise ValueError(f"MachineAssembly: joint names must be unique, got {jnames}")
        by_child = {}
        for j in joints:
            if j.child not in self._bidx:
                raise ValueError(f"joint {j.name!r}: child body {j.child!r} is not a body; bodies: {', '.join(names)}")
            if j.parent is not None and j.parent not in self._bidx:
                raise ValueError(f"joint {j.name!r}: parent {j.parent!r} is not a body (None means the world)")
            if j.child in by_child:
                raise ValueError(f"body {j.child!r} is the child of two joints ({by_child[j.child].name!r}, {j.name!r})")
            by_child[j.child] = j
        missing = [n for n in names if n not in by_child]
        if missing:
            raise ValueError(f"bodies without a joint: {', '.join(missing)} (use JointFixed to fix a body)")
        # topological order: parents before children
        order, placed = [], set()
        while len(order) < len(names):
            progressed = False
            for n in names:
                if n in placed:
                    continue
                j = by_child[n]
                if j.parent is None or j.parent in placed:
                    order.append(n)
                    placed.add(n)
                    progressed = True
            if not progressed:
                raise ValueError("the joints form a loop; a MachineAssembly must be a tree "
                                 "(close loops with gears or springs)")
        self._order = [self._bidx[n] for n in order]
        self._joint_of = [by_child[n] for n in names]
        self._parent = [_PARENT_WORLD if by_child[n].parent is None else self._bidx[by_child[n].parent] for n in names]
        # joint coordinates: one per revolute/prismatic joint
        self.joints = list(joints)
        self._coord_joints = [j for j in joints if not isinstance(j, JointFixed)]
        self._jidx = {j.name: i for i, j in enumerate(self._coord_joints)}
        self._coord_of_body = [self._jidx.get(by_child[n].name, -1) for n in names]
        self._kind = [0 if isinstance(j, JointRevolute) else 1 for j in self._coord_joints]  # 0 rev, 1 prism
        self.gears = list(gears)
        self.springs = list(springs)
        self.torsional = list(torsional)
        self.friction = list(friction)
        self.drives = list(drives)
        for s in self.springs:
            for b in (s.body_a, s.body_b):
                if b is not None and b not in self._bidx:
                    raise ValueError(f"spring {s.name!r}: body {b!r} is not a body; bodies: {', '.join(names)}")
        for what, items in (("torsional spring", self.torsional), ("friction", self.friction), ("drive", self.drives)):
            for e in items:
                self._coord(e.joint, what)
                if what in ("torsional spring", "drive") and not isinstance(self._coord_joints[self._jidx[e.joint]], JointRevolute):
                    raise ValueError(f"{what} on joint {e.joint!r}: needs a revolute joint")
        self._build_map()
        n = len(self._coord_joints)
        self._inertia_body = [b.inertia for b in self.bodies]
        self._q = np.zeros(n)
        self._qd = np.zeros(n)
        self._qdd_presc = np.zeros(n)

    def _coord(self, name: str, what: str) -> int:
        if name not in self._jidx:
            raise ValueError(f"{what}: joint {name!r} is not a revolute or prismatic joint; joints: "
                             f"{', '.join(self._jidx)}")
        return self._jidx[name]

    # -------------------------------------------------------------------- coordinate map q = B z + b
    def _build_map(self) -> None:
        n = len(self._coord_joints)
        driven = {}
        for g in self.gears:
            i_a, i_b = self._coord(g.driver, "gear driver"), self._coord(g.driven, "gear driven")
            if i_b in driven:
                raise ValueError(f"joint {g.driven!r} is driven by two gears")
            if self._coord_joints[i_b].motion is not None:
                raise ValueError(f"joint {g.driven!r} is prescribed and cannot also be driven by a gear")
            if i_a == i_b:
                raise ValueError(f"gear on joint {g.driver!r} drives itself")
            driven[i_b] = (i_a, g.ratio)
        self._driven = driven
        # resolve: each joint is 'free' (own z), 'presc' or driven (chain)
        self._free = [i for i in range(n) if i not in driven and self._coord_joints[i].motion is None]
        self._presc = [i for i in range(n) if self._coord_joints[i].motion is not None]
        nz = len(self._free)
        B = np.zeros((n, nz))
        for k, i in enumerate(self._free):
            B[i, k] = 1.0
        # chains of gears: root (free or prescribed) and total ratio
        self._root = {}
        for i in range(n):
            ratio, j, seen = 1.0, i, set()
            while j in driven:
                if j in seen:
                    raise ValueError("gears form a loop between joints " +
                                     ", ".join(self._coord_joints[k].name for k in seen))
                seen.add(j)
                j, r = driven[j][0], driven[j][1]
                ratio *= r
            self._root[i] = (j, ratio)
            if i in driven and j in self._free:
                B[i, self._free.index(j)] = ratio
        self.B = B
        self.n_free = nz
        self._offset = np.zeros(n)

    def _joint_coords(self, t: float, z: np.ndarray, zd: np.ndarray):
        q = self.B @ z + self._offset
        qd = self.B @ zd
        qdd = np.zeros(len(q))
        for i in range(len(q)):
            root, ratio = self._root[i]
            if self._coord_joints[root].motion is not None:
                a, b, c = self._coord_joints[root].motion(t)
                q[i] += ratio * a
                qd[i] += ratio * b
                qdd[i] = ratio * c
        return q, qd, qdd

    # ------------------------------------------------------------------------------- kinematics
    def _kinematics(self, q: np.ndarray, qd: np.ndarray, jacobians: bool):
        nb, n = len(self.bodies), len(q)
        R = [None] * nb
        p = [None] * nb
        w = [None] * nb
        v = [None] * nb
        al = [None] * nb
        ac = [None] * nb
        Jw = [None] * nb
        Jv = [None] * nb
        # joint world data for Jacobians: (kind, axis_w, point_w)
        jw_axis = np.zeros((3, n))
        jw_point = np.zeros((3, n))
        for k in self._order:
            j = self._joint_of[k]
            pa = self._parent[k]
            if pa == _PARENT_WORLD:
                Rp, pp, wp, vp, alp, acp = np.eye(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
                Jwp, Jvp = np.zeros((3, n)), np.zeros((3, n))
            else:
                Rp, pp, wp, vp, alp, acp = R[pa], p[pa], w[pa], v[pa], al[pa], ac[pa]
                Jwp, Jvp = Jw[pa], Jv[pa]
            ci = self._coord_of_body[k]
            if ci < 0:  # fixed
                Rk, wk, alk = Rp, wp, alp
                o = pp + Rp @ j.origin
                ro = o - pp
                vo = vp + _cross(wp, ro)
                ao = acp + _cross(alp, ro) + _cross(wp, _cross(wp, ro))
            elif self._kind[ci] == 0:  # revolute
                aw = Rp @ j.axis
                Rk = Rp @ axis_rotation_matrix(j.axis, q[ci])
                wk = wp + aw * qd[ci]
                alk = alp + _cross(wp, aw * qd[ci])
                o = pp + Rp @ j.origin
                ro = o - pp
                vo = vp + _cross(wp, ro)
                ao = acp + _cross(alp, ro) + _cross(wp, _cross(wp, ro))
            else:  # prismatic
                aw = Rp @ j.axis
                Rk, wk, alk = Rp, wp, alp
                o = pp + Rp @ (j.origin + q[ci] * j.axis)
                ro = o - pp
                vo = vp + _cross(wp, ro) + aw * qd[ci]
                ao = acp + _cross(alp, ro) + _cross(wp, _cross(wp, ro)) + 2.0 * _cross(wp, aw * qd[ci])
            r = Rk @ j.child_offset
            pk = o + r
            R[k], p[k], w[k], al[k] = Rk, pk, wk, alk
            v[k] = vo + _cross(wk, r)
            ac[k] = ao + _cross(alk, r) + _cross(wk, _cross(wk, r))
            if ci >= 0:
                jw_axis[:, ci] = aw
                jw_point[:, ci] = o
            if jacobians:
                # reference-point Jacobians: parent's shifted to pk, plus own column
                Jwk = Jwp.copy()
                Jvk = Jvp + _cross_cols(Jwp, pk - pp)
                if ci >= 0:
                    if self._kind[ci] == 0:
                        Jwk[:, ci] = aw
                        Jvk[:, ci] = _cross(aw, pk - o)
                    else:
                        Jvk[:, ci] = aw
                Jw[k], Jv[k] = Jwk, Jvk
        return R, p, w, v, al, ac, Jw, Jv

    # ---------------------------------------------------------------------------------- dynamics
    def _joint_space(self, t: float, q: np.ndarray, qd: np.ndarray):
        """M (n, n), h (n,), Q (n,) in joint coordinates at time t [s]."""
        R, p, w, v, al, ac, Jw, Jv = self._kinematics(q, qd, True)
        n = len(q)
        M = np.zeros((n, n))
        h = np.zeros(n)
        Q = np.zeros(n)
        for k, body in enumerate(self.bodies):
            Rk = R[k]
            c = Rk @ body.com
            Jc = Jv[k] + _cross_cols(Jw[k], c)
            a_c = ac[k] + _cross(al[k], c) + _cross(w[k], _cross(w[k], c))
            Iw = Rk @ self._inertia_body[k] @ Rk.T
            m = body.mass
            M += m * (Jc.T @ Jc) + Jw[k].T @ Iw @ Jw[k]
            h += m * (Jc.T @ a_c) + Jw[k].T @ (Iw @ al[k] + _cross(w[k], Iw @ w[k]))
            Q += m * (Jc.T @ self.gravity)
            load = self._loads[body.name]
            Q += Jv[k].T @ load.force + Jw[k].T @ load.torque
        for s in self.springs:
            xa, va, Ja = self._point(s.body_a, s.point_a, R, p, w, v, Jw, Jv, n)
            xb, vb, Jb = self._point(s.body_b, s.point_b, R, p, w, v, Jw, Jv, n)
            d = xb - xa
            length = float(np.linalg.norm(d))
            if length == 0.0:
                continue
            u = d / length
            f = s.stiffness * (length - s.rest_length) + s.damping * float(u @ (vb - va))
            Q += Ja.T @ (f * u) - Jb.T @ (f * u)
        for e in self.torsional:
            i = self._jidx[e.joint]
            Q[i] -= e.stiffness * (q[i] - e.q_rest) + e.damping * qd[i]
        for e in self.friction:
            i = self._jidx[e.joint]
            Q[i] -= e.viscous * qd[i] + e.coulomb * math.tanh(qd[i] / e.speed)
        for e in self.drives:
            i = self._jidx[e.joint]
            Q[i] += e.motor.torque(qd[i], e.ramp(t))
        return M, h, Q

    def _point(self, body, point, R, p, w, v, Jw, Jv, n):
        """World position [m], velocity [m/s] and (3, n) Jacobian of a point fixed on `body` (None: world)."""
        if body is None:
            return point, np.zeros(3), np.zeros((3, n))
        k = self._bidx[body]
        r = R[k] @ point
        return p[k] + r, v[k] + _cross(w[k], r), Jv[k] + _cross_cols(Jw[k], r)

    def _rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        nz = self.n_free
        z, zd = y[:nz], y[nz:]
        q, qd, qdd_b = self._joint_coords(t, z, zd)
        M, h, Q = self._joint_space(t, q, qd)
        B = self.B
        rhs = B.T @ (Q - h - M @ qdd_b)
        zdd = np.linalg.solve(B.T @ M @ B, rhs) if nz else np.zeros(0)
        return np.concatenate([zd, zdd])

    # ----------------------------------------------------------------------------- protocol parts
    def _initial_state(self) -> np.ndarray:
        n = len(self._coord_joints)
        t0 = self.t
        q0 = np.array([float(j.q0) for j in self._coord_joints])
        for i in self._presc:
            q0[i] = self._coord_joints[i].motion(t0)[0]
        self._offset = np.zeros(n)
        z0 = np.array([q0[i] for i in self._free])
        zd0 = np.array([float(self._coord_joints[i].qd0) for i in self._free])
        q, _, _ = self._joint_coords(t0, z0, zd0)
        self._offset = q0 - q  # gear offsets keep each driven joint's own q0
        for i in self._free + self._presc:
            self._offset[i] = 0.0
        return np.concatenate([z0, zd0])

    def step(self, t: float, dt: float) -> None:
        """Advance from t to t + dt [s]; a fully prescribed assembly is only evaluated at t + dt."""
        if self.n_free == 0:
            if not self._initialized:
                raise RuntimeError("MachineAssembly.step called before initialize()")
            self.t = t + dt
            self._write_states()
            return
        super().step(t, dt)

    def joint_coordinates(self) -> dict[str, tuple[float, float]]:
        """(q, q') of every revolute/prismatic joint at the current time [rad or m, per s]."""
        nz = self.n_free
        q, qd, _ = self._joint_coords(self.t, self.y[:nz], self.y[nz:])
        return {j.name: (float(q[i]), float(qd[i])) for i, j in enumerate(self._coord_joints)}

    def _write_states(self) -> None:
        nz = self.n_free
        q, qd, _ = self._joint_coords(self.t, self.y[:nz], self.y[nz:])
        R, p, w, v, *_ = self._kinematics(q, qd, False)

        for k, body in enumerate(self.bodies):
            st = self._states[body.name]
            st.position[:] = p[k]
            st.velocity[:] = v[k]
            st.angular_velocity[:] = w[k]
            st.quaternion[:] = quaternion_from_matrix(R[k])

    def energy(self) -> float:
        """Kinetic + gravitational + spring energy [J] (gravity potential zero at the origin)."""
        nz = self.n_free
        q, qd, _ = self._joint_coords(self.t, self.y[:nz], self.y[nz:])
        R, p, w, v, al, ac, Jw, Jv = self._kinematics(q, qd, True)
        e = 0.0
        for k, body in enumerate(self.bodies):
            c = R[k] @ body.com
            vc = v[k] + _cross(w[k], c)
            Iw = R[k] @ body.inertia @ R[k].T
            e += 0.5 * body.mass * float(vc @ vc) + 0.5 * float(w[k] @ Iw @ w[k])
            e -= body.mass * float(self.gravity @ (p[k] + c))
        n = len(q)
        for s in self.springs:
            xa = self._point(s.body_a, s.point_a, R, p, w, v, Jw, Jv, n)[0]
            xb = self._point(s.body_b, s.point_b, R, p, w, v, Jw, Jv, n)[0]
            e += 0.5 * s.stiffness * (float(np.linalg.norm(xb - xa)) - s.rest_length) ** 2
        for ts in self.torsional:
            i = self._jidx[ts.joint]
            e += 0.5 * ts.stiffness * (q[i] - ts.q_rest) ** 2
        return e

    def signals(self) -> dict[str, float]:
        """Joint coordinates and speeds (`q_<joint>`, `qd_<joint>`), energy_J, and for every
        prescribed joint the drive effort `drive_<joint>` [N m or N] it needs."""
        out = {}
        nz = self.n_free
        q, qd, qdd = self._joint_coords(self.t, self.y[:nz], self.y[nz:])
        for i, j in enumerate(self._coord_joints):
            out[f"q_{j.name}"] = float(q[i])
            out[f"qd_{j.name}"] = float(qd[i])
        if self._presc:
            M, h, Q = self._joint_space(self.t, q, qd)
            if nz:
                B = self.B
                zdd = np.linalg.solve(B.T @ M @ B, B.T @ (Q - h - M @ qdd))
                qdd = qdd + B @ zdd
            effort = M @ qdd + h - Q
            for i in self._presc:
                out[f"drive_{self._coord_joints[i].name}"] = float(effort[i])
        out["energy_J"] = self.energy()
        return out

