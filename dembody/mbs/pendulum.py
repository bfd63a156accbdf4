"""`MachinePendulum`: a point mass on a massless rod, free revolute joint at a fixed pivot.

Plane pendulum of thesis section 3.1.4 and the pendulum-impact verification (section 4.4.2,
docs/reference_dissertation.md section 4): pivot p, rotation axis a (unit), "down" direction d (unit, normal to a; the
direction of gravity), side direction s = a x d. With the angle phi from the downward vertical
(positive about a) the bob, which is the body's reference point, is at

    r(phi) = p + L (cos(phi) d + sin(phi) s)

and the equation of motion (minimal coordinate phi) is

    (m L^2 + I_b) phi'' = -m g L sin(phi) - c phi' + a . ((r - p) x F + T)

with F [N] and T [N m] the external force and torque on the bob (world frame, about the bob), I_b an
optional own inertia of the bob about a [kg m^2] and c a viscous pivot damping [N m s/rad]. Energy
E = 1/2 (m L^2 + I_b) phi'^2 + m g L (1 - cos phi) [J] is constant for c = 0 and no load.
Defaults: x-y plane (a = +z, d = -y), so the bob is at (L sin phi, -L cos phi, 0).
"""

from __future__ import annotations

import math

import numpy as np

from dembody.mbs.base import MachineOde


def _unit(v, name: str) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    if a.shape != (3,):
        raise ValueError(f"MachinePendulum.{name} must have 3 components, got {a.shape[0]}")
    n = float(np.linalg.norm(a))
    if not n > 0:
        raise ValueError(f"MachinePendulum.{name} must not be the zero vector")
    return a / n


class MachinePendulum(MachineOde):
    """Plane pendulum, one body (`body`, default "bob") whose reference point is the bob.

    length L [m], mass m [kg], gravity g [m/s^2] (magnitude, along `down`), damping c [N m s/rad],
    phi0 [rad], omega0 [rad/s], pivot [m] (3,), axis (3,), down (3,) (normal to axis), bob_inertia
    [kg m^2], integrator (see `dembody.mbs.integrators`; default RK4, sub-steps <= 1e-3 s).
    """

    def __init__(self, length: float = 1.0, mass: float = 1.0, gravity: float = 9.81, damping: float = 0.0,
                 phi0: float = math.pi / 2, omega0: float = 0.0, pivot=(0.0, 0.0, 0.0), axis=(0.0, 0.0, 1.0),
                 down=(0.0, -1.0, 0.0), bob_inertia: float = 0.0, body: str = "bob", integrator=None) -> None:
        for name, v, low in (("length", length, 0.0), ("mass", mass, 0.0)):
            if not (math.isfinite(v) and v > low):
                raise ValueError(f"MachinePendulum.{name} must be > 0, got {v!r}")
        for name, v in (("gravity", gravity), ("damping", damping), ("bob_inertia", bob_inertia)):
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"MachinePendulum.{name} must be >= 0, got {v!r}")
        super().__init__([body], integrator)
        self.length, self.mass, self.gravity, self.damping = float(length), float(mass), float(gravity), float(damping)
        self.phi0, self.omega0, self.bob_inertia = float(phi0), float(omega0), float(bob_inertia)
        self.pivot = np.asarray(pivot, dtype=np.float64).reshape(3)
        self.axis = _unit(axis, "axis")
        d = _unit(down, "down")
        if abs(float(self.axis @ d)) > 1e-9:
            raise ValueError(f"MachinePendulum.down {tuple(down)} must be normal to axis {tuple(axis)}")
        self.down = d
        self.side = np.cross(self.axis, d)
        self.inertia = self.mass * self.length ** 2 + self.bob_inertia
        self._body = body
        self._fs = self._fd = self._ta = 0.0

    # ------------------------------------------------------------------------------ model
    def _initial_state(self) -> np.ndarray:
        return np.array([self.phi0, self.omega0])

    def _take_loads(self, loads) -> None:
        load = self._loads[self._body]
        self._fs = float(load.force @ self.side)
        self._fd = float(load.force @ self.down)
        self._ta = float(load.torque @ self.axis)

    def generalized_force(self, phi: float, omega: float) -> float:
        """Right-hand side of the equation of motion [N m] (gravity, damping, load) at phi [rad],
        omega [rad/s]."""
        L = self.length
        return (-self.mass * self.gravity * L * math.sin(phi) - self.damping * omega
                + L * (math.cos(phi) * self._fs - math.sin(phi) * self._fd) + self._ta)

    def _rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        phi, omega = y[0], y[1]
        return np.array([omega, self.generalized_force(phi, omega) / self.inertia])

    def _write_states(self) -> None:
        phi, omega = float(self.y[0]), float(self.y[1])
        c, s = math.cos(phi), math.sin(phi)
        L = self.length
        st = self._states[self._body]
        radial = c * self.down + s * self.side
        st.position[:] = self.pivot + L * radial
        st.velocity[:] = (L * omega) * (c * self.side - s * self.down)
        st.angular_velocity[:] = omega * self.axis
        h = 0.5 * phi
        st.quaternion[0] = math.cos(h)
        st.quaternion[1:] = math.sin(h) * self.axis

    # --------------------------------------------------------------------------- outputs
    @property
    def angle(self) -> float:
        """phi [rad] from the downward vertical."""
        return float(self.y[0])

    @property
    def angular_velocity(self) -> float:
        """phi' [rad/s]."""
        return float(self.y[1])

    def energy(self) -> float:
        """Mechanical energy E = 1/2 I phi'^2 + m g L (1 - cos phi) [J] (zero at rest at the bottom)."""
        phi, omega = float(self.y[0]), float(self.y[1])
        return 0.5 * self.inertia * omega * omega + self.mass * self.gravity * self.length * (1.0 - math.cos(phi))

    def signals(self) -> dict[str, float]:
        """angle_rad, angular_velocity_rad_per_s, kinetic/potential/total energy in J."""
        phi, omega = float(self.y[0]), float(self.y[1])
        ek = 0.5 * self.inertia * omega * omega
        ep = self.mass * self.gravity * self.length * (1.0 - math.cos(phi))
        return {"angle_rad": phi, "angular_velocity_rad_per_s": omega, "kinetic_energy_J": ek,
                "potential_energy_J": ep, "energy_J": ek + ep}
