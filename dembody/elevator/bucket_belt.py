"""Bucket-belt model (Fig. 5-3/5-4): all buckets at once, one pitching DOF each, vectorised numpy.

Model (docs/reference_dissertation.md section 7). Belt point k moves on the trajectory (see
`dembody.elevator.trajectory`) at s_k(t) = s0 + k * pitch + v t (mod belt length); its motion is
prescribed. Bucket k hangs on it by a revolute joint (axis y) with a torsion spring-damper on the
relative angle theta_k = beta_k - phi(s_k), beta_k the bucket's absolute angle and phi the belt
tangent angle (both rotations about +y); theta = 0 is the bucket as mounted, its centre of mass
on the bucket-side belt normal n at r_B from the joint. Mass m_B is a point mass there, plus an
optional own inertia I about the centre of mass.

Equation of motion (derived here, rigid body with a pivot P of prescribed acceleration a_P):
the moment balance about the moving pivot is J beta'' = M_P - m_B (rho x a_P)_y with
J = m_B r_B^2 + I and rho = r_B e(beta), e(beta) = (sin beta, cos beta) in (x, z). With
beta = phi + theta and phi' = v kappa(s):

    J theta'' + d theta' + k theta = M(theta, s) - J v^2 kappa'(s)
    M = m_B g r_B sin(beta) - m_B r_B v^2 kappa sin(theta) + (rho x F_com)_y + T_y

(gravity; the pivot's centripetal acceleration a_P = -v^2 kappa n, which stiffens the bucket
outward; external force at the centre of mass and torque). At a tangent point kappa jumps by
Delta kappa, so phi' jumps by v Delta kappa while the bucket's beta' is continuous:
theta' jumps by -v Delta kappa (the impulse-like change of the belt direction's angular velocity;
phi'' is a Dirac pulse there, beta'' stays finite).

Integration: the linear part (k, d, J) is propagated *exactly* with the closed-form 2x2 matrix
exponential (an exponential integrator); M is held constant over a sub-step at its mid-step value
(belt position at t + h/2, theta from a predictor: an exponential midpoint rule); a tangent-point jump
inside a sub-step is added exactly as an impulse at its crossing time. Explicit RK4 would need
h < 2.8 / |lambda_max| with lambda_max = (d + sqrt(d^2 - 4 k J)) / (2 J): about 2e-5 s at the
defaults (k = 4e5 N m/rad, d = 200 N m s/rad, J = 1.37e-3 kg m^2, natural frequency
omega_n = sqrt(k / J) = 1.7e4 rad/s), i.e. 150,000 steps per revolution. The exact propagator has
no such limit; the sub-step is bounded instead by what is held constant: the angle the belt turns
(<= 0.005 rad per sub-step), the frequency sqrt(k_M / J) of the weak state-dependent moments
k_M = m_B r_B (g + v^2 kappa_max) (<= 0.1 rad per sub-step), and less than half the shortest
segment (at most one crossing per sub-step). The natural frequency omega_n sets the output
sampling of `revolution_kinematics` (T_d / 60 or log-spaced from 1 / (20 |lambda_max|)).

Bucket mass and inertia default: the dissertation does not give m_B (docs/reference_dissertation.md section 7). The
default is the sheet of the parametric 125 x 106 - C bucket (`dembody.geometry.bucket`, docs/bucket.md,
1 mm steel): m_B = `ElevatorDescription().bucket_mass` = 0.361 kg and its own inertia about the
centre of mass, about the pitching axis, I = 7.56e-4 kg m^2 (scaled with m_B when m_B is given), so
design and kinematics use the same numbers. The centre of mass stays at the dissertation's
r_B = 0.053 m (= e1 / 2); the sheet's own centre of mass is 0.040 m from the back plate (see
`bucket_bodies` and docs/elevator_kinematics.md).
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass, field, replace

import numpy as np

from dembody.elevator.description import ElevatorDescription
from dembody.elevator.trajectory import Trajectory, elevator_trajectory
from dembody.geometry.bucket import BucketGeometry, bucket_mesh
from dembody.geometry.mesh import TriangleMesh
from dembody.mbs.protocol import (
    BodyLoad,
    BodyState,
    MachineStateError,
    check_load_names,
    check_state_text,
    state_scalar,
)

_DEFAULT_DESCRIPTION = ElevatorDescription()
DEFAULT_BUCKET_MASS_KG = _DEFAULT_DESCRIPTION.bucket_mass                  # 0.361 kg, see module docstring
DEFAULT_BUCKET_INERTIA_KG_M2 = _DEFAULT_DESCRIPTION.bucket.estimated_inertia()  # 7.56e-4 kg m^2 at that mass
GRAVITY = 9.81  # m/s^2


def _range_error(name: str, value, allowed: str) -> ValueError:
    return ValueError(f"{name} = {value!r} is not allowed (allowed: {allowed})")


@dataclass(frozen=True)
class BucketBeltParams:
    """Parameters of the bucket belt, SI. Default: the test elevator at 4.22 m/s, k = 4e5."""

    axis_distance_m: float = 5.5            # head-tail drum centres H [m]
    pitch_radius_m: float = 0.205           # drum radius + belt thickness r_T [m]
    pitch_m: float = 0.138                  # bucket pitch l_T [m]
    bucket_count: int = 89
    belt_speed_m_per_s: float = 4.22        # v [m/s], > 0
    bucket_mass_kg: float = DEFAULT_BUCKET_MASS_KG   # m_B [kg]
    com_offset_m: float = 0.053             # r_B, joint -> centre of mass [m]
    bucket_inertia_kg_m2: float | None = None   # own inertia about the centre of mass I [kg m^2];
    #                                           None: the parametric bucket's, scaled by m_B / 0.361 kg
    stiffness_n_m_per_rad: float = 4e5      # k [N m/rad], > 0
    damping_n_m_s_per_rad: float = 2e2      # d [N m s/rad], >= 0
    gravity_m_per_s2: float = GRAVITY       # g [m/s^2], acts along -z
    s0_m: float = 0.0                       # belt position of bucket 0 at t = 0 [m]

    def __post_init__(self) -> None:
        if self.bucket_inertia_kg_m2 is None:
            m = self.bucket_mass_kg
            scaled = DEFAULT_BUCKET_INERTIA_KG_M2 * m / DEFAULT_BUCKET_MASS_KG \
                if isinstance(m, (int, float)) and math.isfinite(m) else DEFAULT_BUCKET_INERTIA_KG_M2
            object.__setattr__(self, "bucket_inertia_kg_m2", scaled)

        def pos(name, value, upper=math.inf, strict=True):
            ok = math.isfinite(value) and (value > 0.0 if strict else value >= 0.0) and value <= upper
            if not ok:
                lo = "> 0" if strict else ">= 0"
                raise _range_error(name, value, f"finite, {lo}" + ("" if upper == math.inf else f", <= {upper}"))
        pos("stiffness_n_m_per_rad", self.stiffness_n_m_per_rad)
        pos("damping_n_m_s_per_rad", self.damping_n_m_s_per_rad, strict=False)
        pos("belt_speed_m_per_s", self.belt_speed_m_per_s, 50.0)
        pos("bucket_mass_kg", self.bucket_mass_kg, 1000.0)
        pos("com_offset_m", self.com_offset_m, 5.0, strict=False)
        pos("bucket_inertia_kg_m2", self.bucket_inertia_kg_m2, strict=False)
        pos("gravity_m_per_s2", self.gravity_m_per_s2, strict=False)
        pos("pitch_m", self.pitch_m)
        if self.inertia <= 0.0:
            raise _range_error("bucket_mass_kg * com_offset_m^2 + bucket_inertia_kg_m2", self.inertia,
                               "> 0 (give com_offset_m > 0 or bucket_inertia_kg_m2 > 0)")
        if not isinstance(self.bucket_count, (int, np.integer)) or self.bucket_count < 1:
            raise _range_error("bucket_count", self.bucket_count, "integer >= 1")
        if not math.isfinite(self.s0_m):
            raise _range_error("s0_m", self.s0_m, "finite")

    @property
    def inertia(self) -> float:
        """J = m_B r_B^2 + I [kg m^2], inertia about the joint."""
        return self.bucket_mass_kg * self.com_offset_m ** 2 + self.bucket_inertia_kg_m2

    @property
    def natural_frequency(self) -> float:
        """omega_n = sqrt(k / J) [rad/s]."""
        return math.sqrt(self.stiffness_n_m_per_rad / self.inertia)

    @property
    def damping_ratio(self) -> float:
        """zeta = d / (2 sqrt(k J)) [-]."""
        return self.damping_n_m_s_per_rad / (2.0 * math.sqrt(self.stiffness_n_m_per_rad * self.inertia))

    @property
    def log_decrement(self) -> float:
        """delta = 2 pi zeta / sqrt(1 - zeta^2) [-] (underdamped only; inf otherwise)."""
        z = self.damping_ratio
        return 2.0 * math.pi * z / math.sqrt(1.0 - z * z) if z < 1.0 else math.inf

    @classmethod
    def from_description(cls, desc: ElevatorDescription, **overrides) -> "BucketBeltParams":
        """Parameters of an `ElevatorDescription` (equal drums only); keywords override."""
        if abs(desc.head_pitch_radius_m - desc.tail_pitch_radius_m) > 1e-12:
            raise ValueError(f"bucket belt: head and tail pitch radii differ ({desc.head_pitch_radius_m} "
                             f"vs {desc.tail_pitch_radius_m} m); only equal drums are modelled")
        values = dict(axis_distance_m=desc.axis_distance_m, pitch_radius_m=desc.tail_pitch_radius_m,
                      pitch_m=desc.bucket_pitch_m, bucket_count=desc.resolved_bucket_count,
                      belt_speed_m_per_s=desc.belt_speed, bucket_mass_kg=desc.bucket_mass,
                      bucket_inertia_kg_m2=desc.bucket.estimated_inertia() * desc.bucket_mass
                      / desc.bucket.estimated_mass(),
                      com_offset_m=desc.bucket_com_offset_m)
        values.update(overrides)
        return cls(**values)


#: Bucket frame (docs/bucket.md: x projection, y width, z up the back wall) -> body frame of the belt
#: model (x along the belt travel, z the bucket-side belt normal): x_body = z_b, y_body = -y_b,
#: z_body = x_b. On the up-going strand the opening then faces the travel direction (up).
BUCKET_TO_BODY = np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])


def bucket_body_mesh(geometry: BucketGeometry | None = None, name: str = "bucket") -> TriangleMesh:
    """The parametric bucket's mesh in the bucket-belt body frame [m]: the back plate's outer face
    on the belt (body z = 0), its mounting point at the joint (the body origin), the projection
    along +z (the belt normal), the opening towards +x (the belt travel).

    With the default geometry the mounting point is at the height of the sheet's centre of mass,
    so the sheet's centre of mass lies on the body z axis at x_S = 0.040 m; the model's point mass
    sits at r_B = `com_offset_m` (0.053 m by default) on the same axis.
    """
    return bucket_mesh(geometry or BucketGeometry(), name=name).transformed(BUCKET_TO_BODY, name=name)


def check_bucket_fit(params: "BucketBeltParams", geometry: BucketGeometry | None = None) -> None:
    """Refuse a bucket geometry that does not fit the belt (ValueError naming field, value, range).

    Along the belt a bucket reaches mount_height behind its joint and h - mount_height ahead, so on
    the straights neighbours collide when h >= pitch. On a drum the flat back plates, tangent at
    joints an angle l_T / r_T apart, cross at r_T tan(l_T / (2 r_T)) >= l_T / 2 from each joint; they
    touch only if both neighbours reach that point, which needs h >= 2 r_T tan(...) >= l_T: implied
    by the straight check (and the buckets fan out on the outside of the drum).
    """
    g = geometry or BucketGeometry()
    if g.height_m >= params.pitch_m:
        raise _range_error("bucket height_m", g.height_m,
                           f"< pitch_m = {params.pitch_m:g} m (neighbouring buckets would overlap on the straights)")


class _Propagator:
    """Exact solution operator of J x'' + d x' + k x = M (M constant) over a time h."""

    def __init__(self, k: float, d: float, j: float):
        self.k, self.j = k, j
        self.a, self.b = k / j, d / j
        disc = self.b * self.b - 4.0 * self.a
        self.critical = abs(disc) <= 1e-12 * self.b * self.b
        root = cmath.sqrt(disc)
        self.lam1, self.lam2 = 0.5 * (-self.b + root), 0.5 * (-self.b - root)
        self.lam_max = max(abs(self.lam1), abs(self.lam2))

    def coeffs(self, h):
        """c0, c1 of exp(A h) = c0 I + c1 A (A = [[0, 1], [-a, -b]]), vectorised over h."""
        h = np.asarray(h, dtype=float)
        if self.critical:
            lam = -0.5 * self.b
            e = np.exp(lam * h)
            return (1.0 - lam * h) * e, h * e
        e1, e2 = np.exp(self.lam1 * h), np.exp(self.lam2 * h)
        dl = self.lam1 - self.lam2
        c1 = ((e1 - e2) / dl).real
        c0 = ((self.lam1 * e2 - self.lam2 * e1) / dl).real
        return c0, c1

    def advance(self, theta, omega, moment, h):
        """(theta, omega) after h with the moment held constant."""
        c0, c1 = self.coeffs(h)
        th = c0 * theta + c1 * omega + (1.0 - c0) / self.k * moment
        om = -self.a * c1 * theta + (c0 - self.b * c1) * omega + c1 / self.j * moment
        return th, om

    def impulse(self, d_omega, h):
        """Effect after time h of a jump d_omega of the angular velocity."""
        c0, c1 = self.coeffs(h)
        return c1 * d_omega, (c0 - self.b * c1) * d_omega


class MachineBucketBelt:
    """All buckets of the belt as a `MachineModel` (bodies bucket_000, bucket_001, ...).

    Body frame: origin at the joint (the reference point on the belt), +z from the joint to the
    bucket's centre of mass, +x along the belt travel at theta = 0; the quaternion is the rotation
    about +y by the bucket's absolute angle beta. Loads: `apply_loads` torques are about the joint
    (protocol convention, they already hold the moment of the forces); only their y component
    acts (x and z are carried by the joint, as is the force). `set_com_loads` takes a force at the
    centre of mass and a torque instead.
    """

    def __init__(self, params: BucketBeltParams | None = None, trajectory: Trajectory | None = None,
                 theta0_rad=0.0, omega0_rad_per_s=0.0):
        self.params = p = params if params is not None else BucketBeltParams()
        self.trajectory = trajectory if trajectory is not None else elevator_trajectory(
            p.pitch_radius_m, p.axis_distance_m)
        n, length = p.bucket_count, self.trajectory.length
        if p.pitch_m * n > length * (1.0 + 1e-12):
            raise _range_error("pitch_m", p.pitch_m,
                               f"0 < pitch_m <= belt length / bucket_count = {length:.6g} m / {n} = "
                               f"{length / n:.6g} m")
        self.n = n
        self._names = [f"bucket_{k:03d}" for k in range(n)]
        self._index = {name: k for k, name in enumerate(self._names)}
        self._prop = _Propagator(p.stiffness_n_m_per_rad, p.damping_n_m_s_per_rad, p.inertia)
        self._offsets = p.s0_m + p.pitch_m * np.arange(n)
        self._theta0 = np.broadcast_to(np.asarray(theta0_rad, dtype=float), (n,)).copy()
        self._omega0 = np.broadcast_to(np.asarray(omega0_rad_per_s, dtype=float), (n,)).copy()
        self.h_max = self._max_substep()
        self._torque_y = np.zeros(n)
        self._force_com = np.zeros((n, 2))   # (x, z) [N] at the centre of mass
        self._pos, self._vel = np.zeros((n, 3)), np.zeros((n, 3))
        self._quat, self._angvel = np.zeros((n, 4)), np.zeros((n, 3))
        self._states = {name: BodyState(self._pos[k], self._quat[k], self._vel[k], self._angvel[k])
                        for k, name in enumerate(self._names)}
        self.initialize(0.0)

    # ------------------------------------------------------------------ set-up
    def _max_substep(self) -> float:
        p, tr = self.params, self.trajectory
        v, kmax = p.belt_speed_m_per_s, tr.max_abs_curvature
        h = 0.45 * float(np.min(tr.lengths)) / v          # at most one tangent point per sub-step
        if kmax > 0.0:
            h = min(h, 0.005 / (v * kmax))                # belt turns <= 0.005 rad: M held constant
        k_m = p.bucket_mass_kg * p.com_offset_m * (p.gravity_m_per_s2 + v * v * kmax)
        if k_m > 0.0:
            h = min(h, 0.1 / math.sqrt(k_m / p.inertia))  # explicit weak moments stay accurate
        return h

    def body_names(self) -> list[str]:
        return list(self._names)

    def bucket_bodies(self, geometry: BucketGeometry | None = None, material: str = "steel",
                      mesh: TriangleMesh | None = None) -> list:
        """One `RigidBody` per bucket (named as `body_names`), each carrying the bucket mesh in the
        body frame (`bucket_body_mesh(geometry)`, or `mesh` if given), posed at the current state.
        The body origin and reference point are the joint, so contact torques come back about the
        joint, as `apply_loads` expects."""
        from dembody.bodies import RigidBody

        if mesh is None:
            check_bucket_fit(self.params, geometry)
        m = mesh if mesh is not None else bucket_body_mesh(geometry)
        bodies = []
        for k, name in enumerate(self._names):
            bodies.append(RigidBody(name=name, meshes=[m], material=material, position=self._pos[k].copy(),
                                    quaternion=self._quat[k].copy(), velocity=self._vel[k].copy(),
                                    angular_velocity=self._angvel[k].copy()))
        return bodies

    def posed_vertices(self, vertices: np.ndarray) -> np.ndarray:
        """Body-frame vertices [V, 3] placed on every bucket now: [n, V, 3] in the world [m]."""
        c, s = self._quat[:, 0], self._quat[:, 2]           # rotation about +y by beta
        cb, sb = c * c - s * s, 2.0 * c * s                  # cos beta, sin beta
        v = np.asarray(vertices, float)
        out = np.empty((self.n, len(v), 3))
        out[:, :, 0] = cb[:, None] * v[None, :, 0] + sb[:, None] * v[None, :, 2] + self._pos[:, None, 0]
        out[:, :, 1] = v[None, :, 1] + self._pos[:, None, 1]
        out[:, :, 2] = -sb[:, None] * v[None, :, 0] + cb[:, None] * v[None, :, 2] + self._pos[:, None, 2]
        return out

    def initialize(self, t0: float) -> None:
        """Start at t0 [s] with theta = theta0, theta' = omega0 (default: relative rest)."""
        self.t = float(t0)
        self.theta = self._theta0.copy()
        self.omega = self._omega0.copy()
        self._seg = self.trajectory.segment_at(self.belt_position())
        self._torque_y[:] = 0.0
        self._force_com[:] = 0.0
        self._update_states()

    def terminate(self) -> None:
        pass

    # ------------------------------------------------------------------ loads
    def apply_loads(self, loads: dict[str, BodyLoad]) -> None:
        """Torques about the joints for the next step; unnamed buckets get zero load."""
        check_load_names("MachineBucketBelt", loads, self._index)
        self._torque_y[:] = 0.0
        self._force_com[:] = 0.0
        for name, load in loads.items():
            self._torque_y[self._index[name]] = float(load.torque[1])

    def apply_load_arrays(self, force_n, torque_n_m) -> None:
        """`apply_loads` as arrays (the coupling's array path): force [n, 3] (N, through the joint;
        carried by it) and torque [n, 3] (N m, about the joints; only y acts), rows in
        `body_names()` order."""
        torque = np.asarray(torque_n_m, float)
        if torque.shape != (self.n, 3) or np.asarray(force_n).shape != (self.n, 3):
            raise ValueError(f"MachineBucketBelt.apply_load_arrays: force and torque must have shape "
                             f"({self.n}, 3); got {np.asarray(force_n).shape} and {torque.shape}")
        self._force_com[:] = 0.0
        self._torque_y[:] = torque[:, 1]

    def set_com_loads(self, force_n=None, torque_n_m=None) -> None:
        """Force [N] (n, 3) at the centres of mass and torque [N m] (n, 3) per bucket."""
        self._force_com[:] = 0.0 if force_n is None else np.asarray(force_n, float).reshape(self.n, 3)[:, [0, 2]]
        self._torque_y[:] = 0.0 if torque_n_m is None else np.asarray(torque_n_m, float).reshape(self.n, 3)[:, 1]

    # ------------------------------------------------------------------ kinematics
    def belt_position(self, t=None) -> np.ndarray:
        """s_k [m] in [0, belt length) at time t (default: now)."""
        t = self.t if t is None else t
        return self.trajectory.wrap(self._offsets + self.params.belt_speed_m_per_s * t)

    def _moment(self, theta, s, loaded: bool = True) -> np.ndarray:
        """M(theta, s) - J v^2 kappa'(s) [N m]: everything but the spring-damper (loads if loaded)."""
        p, tr = self.params, self.trajectory
        v, m, r = p.belt_speed_m_per_s, p.bucket_mass_kg, p.com_offset_m
        _, phi, kap, rate = tr.frame(s)
        beta = phi + theta
        rx, rz = r * np.sin(beta), r * np.cos(beta)
        moment = (m * p.gravity_m_per_s2 * rx            # gravity -z at the centre of mass
                  - m * r * v * v * kap * np.sin(theta))  # pivot's centripetal acceleration
        if loaded:                                       # external force at the centre of mass
            moment = moment + rz * self._force_com[:, 0] - rx * self._force_com[:, 1] + self._torque_y
        return moment - p.inertia * v * v * rate

    def bucket_angular_acceleration(self) -> np.ndarray:
        """beta'' [rad/s^2] now (finite, also at the tangent points)."""
        p = self.params
        s = self.belt_position()
        th_dd = (self._moment(self.theta, s) - p.stiffness_n_m_per_rad * self.theta
                 - p.damping_n_m_s_per_rad * self.omega) / p.inertia
        return th_dd + p.belt_speed_m_per_s ** 2 * self.trajectory.curvature_rate(s)

    def _substep(self, h: float) -> None:
        tr, v = self.trajectory, self.params.belt_speed_m_per_s
        s_new = self.belt_position(self.t + h)
        seg_new = tr.segment_at(s_new)
        # tangent points passed in this sub-step: the jump of theta' propagated to the end
        # (the segment index is state, so a tangent point is never counted twice after rounding)
        cross = seg_new != self._seg
        dth = dom = 0.0
        if np.any(cross):
            nxt = seg_new[cross]
            d_omega = -v * tr.curvature_jumps[nxt]            # beta' continuous, phi' jumps
            rest = np.clip((s_new[cross] - tr.starts[nxt]) / v, 0.0, h)
            dth, dom = np.zeros(self.n), np.zeros(self.n)
            dth[cross], dom[cross] = self._prop.impulse(d_omega, rest)
        # moment held at its mid-step value: belt position at t + h/2, theta from a predictor
        # (exponential midpoint rule, second order; a start value would act as negative damping)
        s_mid = self.belt_position(self.t + 0.5 * h)
        th_p, _ = self._prop.advance(self.theta, self.omega, self._moment(self.theta, s_mid), h)
        th_mid = 0.5 * (self.theta + th_p + dth)
        th, om = self._prop.advance(self.theta, self.omega, self._moment(th_mid, s_mid), h)
        self.theta, self.omega, self._seg = th + dth, om + dom, seg_new
        self.t += h

    def advance(self, dt: float) -> None:
        """Advance by dt [s] in sub-steps of at most h_max."""
        if not (math.isfinite(dt) and dt >= 0.0):
            raise _range_error("dt", dt, "finite, >= 0")
        if dt == 0.0:
            return
        n_sub = max(1, math.ceil(dt / self.h_max - 1e-9))
        h = dt / n_sub
        for _ in range(n_sub):
            self._substep(h)
        self._update_states()

    def step(self, t: float, dt: float) -> None:
        """Advance from t [s] (must be the model's time) to t + dt."""
        if abs(t - self.t) > 1e-9 * max(1.0, abs(self.t)):
            raise ValueError(f"MachineBucketBelt.step: t = {t} s is not the model time {self.t} s")
        self.advance(dt)

    def _update_states(self) -> None:
        p, tr = self.params, self.trajectory
        v = p.belt_speed_m_per_s
        s = self.belt_position()
        pt, phi, kap = tr.point(s), tr.angle(s), tr.curvature(s)
        beta = phi + self.theta
        self._pos[:, 0], self._pos[:, 1], self._pos[:, 2] = pt[:, 0], 0.0, pt[:, 1]
        self._vel[:, 0], self._vel[:, 1], self._vel[:, 2] = v * np.cos(phi), 0.0, -v * np.sin(phi)
        self._quat[:, 0], self._quat[:, 1] = np.cos(0.5 * beta), 0.0
        self._quat[:, 2], self._quat[:, 3] = np.sin(0.5 * beta), 0.0
        self._angvel[:, 0], self._angvel[:, 1], self._angvel[:, 2] = 0.0, v * kap + self.omega, 0.0

    def body_states(self) -> dict[str, BodyState]:
        """States now (the arrays are reused by the next step; copy() to keep them)."""
        return self._states

    def body_state_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """States now as arrays in `body_names()` order, at the joints (the reference points):
        positions [n, 3] (m), quaternions [n, 4], velocities [n, 3] (m/s), angular velocities [n, 3]
        (rad/s); live arrays, reused by the next step (the coupling's array path)."""
        return self._pos, self._quat, self._vel, self._angvel

    def machine_state(self) -> dict[str, np.ndarray]:
        """`MachineCheckpoint.machine_state`: time t [s], deviation angles theta [rad] and rates
        omega [rad/s] per bucket, the segment index of each belt point and the held loads (torque
        about the joints [N m], force at the centres of mass (x, z) [N])."""
        return {"kind": np.array("MachineBucketBelt"), "time": np.array(self.t), "theta": self.theta.copy(),
                "omega": self.omega.copy(), "segment": np.asarray(self._seg, np.int64).copy(),
                "loads/torque_y": self._torque_y.copy(), "loads/force_com": self._force_com.copy()}

    def restore_machine_state(self, state: dict[str, np.ndarray]) -> None:
        """`MachineCheckpoint.restore_machine_state`: the saved time, angles, rates, segments and loads
        (the same parameters and trajectory are assumed: the bucket count is checked)."""
        who = "MachineBucketBelt"
        check_state_text(state, "kind", who, who)
        theta = np.asarray(state_scalar(state, "theta", who), np.float64)
        if theta.shape != (self.n,):
            raise MachineStateError(f"{who}: the saved state has {theta.size} buckets; this machine has {self.n}")
        self.t = float(state_scalar(state, "time", who))
        self.theta = theta.copy()
        self.omega = np.asarray(state_scalar(state, "omega", who), np.float64).copy()
        self._seg = np.asarray(state_scalar(state, "segment", who), np.int64).copy()
        self._torque_y[:] = state_scalar(state, "loads/torque_y", who)
        self._force_com[:] = state_scalar(state, "loads/force_com", who)
        self._update_states()

    def signals(self) -> dict[str, float]:
        return {"time_s": self.t,
                "max_abs_deviation_angle_rad": float(np.max(np.abs(self.theta))),
                "belt_speed_m_per_s": self.params.belt_speed_m_per_s}

    def com_velocity(self) -> np.ndarray:
        """Velocity (x, z) [m/s] of the bucket centres of mass."""
        p, tr = self.params, self.trajectory
        s = self.belt_position()
        phi = tr.angle(s)
        beta = phi + self.theta
        beta_d = p.belt_speed_m_per_s * tr.curvature(s) + self.omega
        vx = p.belt_speed_m_per_s * np.cos(phi) + beta_d * p.com_offset_m * np.cos(beta)
        vz = -p.belt_speed_m_per_s * np.sin(phi) - beta_d * p.com_offset_m * np.sin(beta)
        return np.stack([vx, vz], axis=-1)


# ---------------------------------------------------------------------------------- analysis
@dataclass
class RevolutionKinematics:
    """Time series of one bucket over one revolution (SI; angles about +y).

    deviation_angle_rad: theta, the angle from the belt normal to the joint -> centre-of-mass line
    (Fig. 5-20); > 0 the bucket leads (turned further in the belt's turning sense), < 0 it lags.
    The belt direction's angular acceleration holds the finite part v^2 kappa'(s); at the tangent
    points it also has Dirac pulses of weight `jump_delta_omega_rad_per_s` (Fig. 5-22: infinite).
    Samples at a tangent point hold the state just after it.
    """

    params: BucketBeltParams
    time_s: np.ndarray
    belt_position_m: np.ndarray                 # s, unwrapped from the start position
    segment: np.ndarray                         # index into trajectory.names
    segment_names: list[str]
    belt_angle_rad: np.ndarray                  # phi, unwrapped
    bucket_angle_rad: np.ndarray                # beta = phi + theta
    deviation_angle_rad: np.ndarray             # theta
    belt_angular_velocity_rad_per_s: np.ndarray
    bucket_angular_velocity_rad_per_s: np.ndarray
    belt_angular_acceleration_rad_per_s2: np.ndarray
    bucket_angular_acceleration_rad_per_s2: np.ndarray
    com_speed_m_per_s: np.ndarray
    jump_time_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    jump_belt_position_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    jump_delta_omega_rad_per_s: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def max_deviation_deg(self) -> float:
        return float(np.degrees(np.max(self.deviation_angle_rad)))

    @property
    def min_deviation_deg(self) -> float:
        return float(np.degrees(np.min(self.deviation_angle_rad)))


def _sample_times(model: MachineBucketBelt, s_start: float, revolutions: float) -> np.ndarray:
    """Coarse uniform grid plus fine grids after each tangent point (resolving the transient)."""
    p, tr, prop = model.params, model.trajectory, model._prop
    v = p.belt_speed_m_per_s
    t_end = revolutions * tr.length / v
    coarse = min(model.h_max, t_end / 4000.0)
    grids = [np.linspace(0.0, t_end, int(math.ceil(t_end / coarse)) + 1)]
    decay = min(abs(prop.lam1.real), abs(prop.lam2.real))          # slowest decay rate [1/s]
    window = float(np.min(tr.lengths)) / v              # fine sampling until the next tangent point
    if decay > 0.0:
        window = min(window, 10.0 / decay)                # ... or until the transient has died out
    underdamped = abs(prop.lam1.imag) > 0.0
    for i in range(len(tr.segments)):
        if tr.curvature_jumps[i] == 0.0:
            continue
        first = ((tr.starts[i] - s_start) % tr.length) / v
        for t_c in np.arange(first, t_end, tr.length / v):
            if underdamped:
                period = 2.0 * math.pi / abs(prop.lam1.imag)
                fine = t_c + np.arange(0.0, window, period / 60.0)
            else:
                fine = t_c + np.concatenate([[0.0], np.geomspace(1.0 / (20.0 * prop.lam_max), window, 400)])
            grids.append(fine[fine <= t_end])
    t = np.unique(np.concatenate(grids))
    return t[np.concatenate([[True], np.diff(t) > 1e-12])]


def revolution_kinematics(params: BucketBeltParams | None = None, trajectory: Trajectory | None = None,
                          bucket: int = 0, revolutions: float = 1.0,
                          start_m: float | None = None) -> RevolutionKinematics:
    """Run one bucket without external loads for `revolutions` laps from belt position start_m.

    start_m [m]: default the middle of the last segment (the down straight of the elevator), so
    one lap passes all four tangent points; bucket k of the belt is bucket 0 shifted by k pitches.
    The bucket starts at rest relative to the belt, at its static (gravity) deflection.
    Returns the time series of Figs. 5-20 to 5-23 (see `RevolutionKinematics`); neighbours do not
    interact, so one bucket suffices.
    """
    p = params if params is not None else BucketBeltParams()
    if not (isinstance(bucket, (int, np.integer)) and 0 <= bucket < p.bucket_count):
        raise _range_error("bucket", bucket, f"integer 0 ... {p.bucket_count - 1}")
    if not (math.isfinite(revolutions) and revolutions > 0.0):
        raise _range_error("revolutions", revolutions, "finite, > 0")
    full = MachineBucketBelt(p, trajectory)   # validates the pitch against the belt length
    tr = full.trajectory
    if start_m is None:
        start_m = float(tr.starts[-2] + 0.5 * tr.lengths[-1]) + bucket * p.pitch_m
    one = replace(p, bucket_count=1, s0_m=float(start_m))
    model = MachineBucketBelt(one, tr)
    s_start = float(model.belt_position(0.0)[0])
    model.theta = model._moment(model.theta, model.belt_position(), loaded=False) / p.stiffness_n_m_per_rad
    times = _sample_times(model, s_start, revolutions)
    n = times.size
    theta, omega = np.empty(n), np.empty(n)
    theta[0], omega[0] = model.theta[0], model.omega[0]
    for i in range(1, n):
        h = times[i] - model.t
        n_sub = max(1, math.ceil(h / model.h_max - 1e-9))
        for _ in range(n_sub):
            model._substep(h / n_sub)
        theta[i], omega[i] = model.theta[0], model.omega[0]
    v, r = p.belt_speed_m_per_s, p.com_offset_m
    s_unwrapped = s_start + v * times
    laps = np.floor(s_unwrapped / tr.length)
    phi = tr.angle(s_unwrapped) + 2.0 * math.pi * laps
    kap = tr.curvature(s_unwrapped)
    belt_acc = v * v * tr.curvature_rate(s_unwrapped)
    moment = model._moment(theta, s_unwrapped, loaded=False)
    acc = (moment - p.stiffness_n_m_per_rad * theta - p.damping_n_m_s_per_rad * omega) / p.inertia + belt_acc
    beta, beta_d = phi + theta, v * kap + omega
    com_speed = np.hypot(v * np.cos(phi) + beta_d * r * np.cos(beta),
                         -v * np.sin(phi) - beta_d * r * np.sin(beta))
    # tangent points passed: time, position and jump of phi'
    jt, js, jw = [], [], []
    for i in range(len(tr.segments)):
        if tr.curvature_jumps[i] == 0.0:
            continue
        first = ((tr.starts[i] - s_start) % tr.length) / v
        for t_c in np.arange(first, times[-1], tr.length / v):
            jt.append(t_c)
            js.append(s_start + v * t_c)
            jw.append(v * tr.curvature_jumps[i])
    order = np.argsort(jt)
    return RevolutionKinematics(
        params=p, time_s=times, belt_position_m=s_unwrapped, segment=tr.segment_at(s_unwrapped),
        segment_names=list(tr.names), belt_angle_rad=phi, bucket_angle_rad=beta,
        deviation_angle_rad=theta, belt_angular_velocity_rad_per_s=v * kap,
        bucket_angular_velocity_rad_per_s=beta_d, belt_angular_acceleration_rad_per_s2=belt_acc,
        bucket_angular_acceleration_rad_per_s2=acc, com_speed_m_per_s=com_speed,
        jump_time_s=np.asarray(jt)[order], jump_belt_position_m=np.asarray(js)[order],
        jump_delta_omega_rad_per_s=np.asarray(jw)[order])


# ---------------------------------------------------------------------------------- logger
#: Axes of the bucket-fixed 3-axis accelerometer (section 5.2.2.1, Fig. 5-7): "the Y axis points in
#: the direction of gravity [on the loaded strand], the Z axis orthogonally out of the bucket back".
#: In the body frame: Y = -x_body (against the travel: down on the up-going strand), Z = +z_body
#: (the belt normal, away from the belt), X = Y x Z = +y_body (along the drum axis).
LOGGER_AXES_IN_BODY = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])   # rows X, Y, Z


def logger_specific_force(kin: RevolutionKinematics, position_body_m=None) -> np.ndarray:
    """Specific force f = a - g [m/s^2] an accelerometer fixed to the bucket reads, in logger axes
    (X, Y, Z) = columns of the [n, 3] result, at every sample of `kin`.

    position_body_m: the sensor's (x, z) in the body frame [m] (x along the belt travel at
    theta = 0, z along the belt normal from the joint); default (0, r_B), at the model's centre of
    mass (the thesis does not say where in the bucket the logger sat, Fig. 5-7).
    Kinematics: a = a_P + beta'' (-x n_b + z t_b) - beta'^2 (x t_b + z n_b) with the joint's
    a_P = -v^2 kappa n (finite; at the tangent points it jumps), t_b = (cos beta, -sin beta),
    n_b = (sin beta, cos beta); gravity -g z. At rest upright f = +g up, so Y reads -g on the
    up-going strand and +g on the down-going one; X is 0 (planar model).
    """
    p = kin.params
    px, pz = (0.0, p.com_offset_m) if position_body_m is None else (float(position_body_m[0]),
                                                                     float(position_body_m[1]))
    if not (math.isfinite(px) and math.isfinite(pz) and math.hypot(px, pz) <= 5.0):
        raise _range_error("position_body_m", position_body_m, "finite (x, z) within 5 m of the joint")
    v, g = p.belt_speed_m_per_s, p.gravity_m_per_s2
    phi, beta = kin.belt_angle_rad, kin.bucket_angle_rad
    kap = kin.belt_angular_velocity_rad_per_s / v
    bd, bdd = kin.bucket_angular_velocity_rad_per_s, kin.bucket_angular_acceleration_rad_per_s2
    n_belt = np.stack([np.sin(phi), np.cos(phi)], axis=-1)
    t_b = np.stack([np.cos(beta), -np.sin(beta)], axis=-1)
    n_b = np.stack([np.sin(beta), np.cos(beta)], axis=-1)
    acc = (-(v * v * kap)[:, None] * n_belt + bdd[:, None] * (-px * n_b + pz * t_b)
           - (bd * bd)[:, None] * (px * t_b + pz * n_b))
    f = acc + np.array([0.0, g])[None, :]
    out = np.zeros((len(phi), 3))
    out[:, 1] = -np.einsum("ij,ij->i", f, t_b)
    out[:, 2] = np.einsum("ij,ij->i", f, n_b)
    return out
