"""`MachineMotorRotor`: Kloss induction motor -> belt ratio -> rotor with bearing friction.

The drive of the simplified test rig (thesis section 4.4.3, docs/reference_dissertation.md section 6): an inverter-fed
induction motor (Eq. 131-133, Table 4-6) drives the rotor (the cross with the bucket) through a belt
with speed ratio i = w_motor / w_rotor. Minimal coordinate: the rotor angle theta about the axis a.

    J_eq theta'' = i M(i theta', f(t)) - c theta' - T_c tanh(theta' / w_eps) - m_e g r_e sin(theta + phi_e)
                   + a . T_ext
    J_eq = J_rotor + i^2 J_motor + m_e r_e^2

M is the Kloss torque (`MotorKloss.torque`), f(t) the inverter ramp (`FrequencyRamp`), c a viscous
and T_c a (smoothed) Coulomb bearing/belt friction at the rotor, T_ext the external torque about the
rotor's reference point (a point on the axis) from the DEM. The belt is ideal (no slip, no losses).
Mechanical motor power P = M w_motor [W] (the thesis' Fig. 4-25 computes the same; it compares it with
the efficiency-corrected electrical power).

Optional eccentric point mass m_e at radius r_e (series II of the rig: 4 kg at 0.129 m) on a horizontal
axis: theta + phi_e is its angle from hanging straight down, so gravity g pulls it back with
-m_e g r_e sin(theta + phi_e).

`breakdown_scaling`: 'constant' holds M_k over the inverter frequency (constant V/f, the default);
'frequency' scales it as M_k f / f_rated, which is what setting the Matlab function's rated power per
experiment (Fig. 4-25/4-27, constant (8)) to P_N f / f_rated amounts to. Only the latter keeps the
4 kg load of series II from starting at 5 Hz (docs/rig.md shows the numbers).

The thesis gives the belt ratio as 1:4.8 in the text and 1:4.48 in the Simulink figure; the default
here is the text's 4.8 (a parameter). Rotor inertia and friction are not given in the text (they
were fitted to the no-load series I); the defaults are placeholders to calibrate.
"""

from __future__ import annotations

import math

import numpy as np

from dembody.mbs.base import MachineOde
from dembody.mbs.motor import FrequencyRamp, MotorKloss

BREAKDOWN_SCALINGS = ("constant", "frequency")


class MachineMotorRotor(MachineOde):
    """Motor + belt + rotor, one body (`body`, default "rotor") turning about `axis` through `center`.

    motor (`MotorKloss`, default Table 4-6), ramp (`FrequencyRamp`, default 0 -> 50 Hz in 1 s),
    ratio i = w_motor / w_rotor [-], rotor_inertia [kg m^2] (about the axis, without the motor),
    viscous_friction c [N m s/rad], coulomb_friction T_c [N m], friction_speed w_eps [rad/s],
    theta0 [rad], omega0 [rad/s] (rotor), center [m] (3,), axis (3,), integrator (default RK4,
    sub-steps <= 1e-3 s).
    """

    def __init__(self, motor: MotorKloss | None = None, ramp: FrequencyRamp | None = None, ratio: float = 4.8,
                 rotor_inertia: float = 0.1, viscous_friction: float = 0.02, coulomb_friction: float = 0.2,
                 friction_speed: float = 0.05, theta0: float = 0.0, omega0: float = 0.0,
                 center=(0.0, 0.0, 0.0), axis=(0.0, 0.0, 1.0), body: str = "rotor", integrator=None,
                 eccentric_mass: float = 0.0, eccentric_radius: float = 0.129, eccentric_phase: float = 0.0,
                 gravity: float = 9.81, breakdown_scaling: str = "constant", rated_frequency: float = 50.0) -> None:
        for name, v in (("ratio", ratio), ("rotor_inertia", rotor_inertia), ("friction_speed", friction_speed)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"MachineMotorRotor.{name} must be > 0, got {v!r}")
        for name, v in (("viscous_friction", viscous_friction), ("coulomb_friction", coulomb_friction),
                        ("eccentric_mass", eccentric_mass), ("eccentric_radius", eccentric_radius),
                        ("gravity", gravity)):
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"MachineMotorRotor.{name} must be >= 0, got {v!r}")
        if not (math.isfinite(rated_frequency) and rated_frequency > 0):
            raise ValueError(f"MachineMotorRotor.rated_frequency must be > 0 Hz, got {rated_frequency!r}")
        if breakdown_scaling not in BREAKDOWN_SCALINGS:
            raise ValueError(f"MachineMotorRotor.breakdown_scaling = {breakdown_scaling!r} is unknown; allowed: "
                             f"{', '.join(BREAKDOWN_SCALINGS)}")
        super().__init__([body], integrator)
        self.motor = motor or MotorKloss()
        self.ramp = ramp or FrequencyRamp()
        self.ratio = float(ratio)
        self.rotor_inertia = float(rotor_inertia)
        self.viscous_friction, self.coulomb_friction = float(viscous_friction), float(coulomb_friction)
        self.friction_speed = float(friction_speed)
        self.theta0, self.omega0 = float(theta0), float(omega0)
        self.center = np.asarray(center, dtype=np.float64).reshape(3)
        a = np.asarray(axis, dtype=np.float64).reshape(3)
        if not np.linalg.norm(a) > 0:
            raise ValueError("MachineMotorRotor.axis must not be the zero vector")
        self.axis = a / np.linalg.norm(a)
        self.eccentric_mass, self.eccentric_radius = float(eccentric_mass), float(eccentric_radius)
        self.eccentric_phase, self.gravity = float(eccentric_phase), float(gravity)
        self.breakdown_scaling, self.rated_frequency = breakdown_scaling, float(rated_frequency)
        self.inertia = (self.rotor_inertia + self.ratio ** 2 * self.motor.inertia
                        + self.eccentric_mass * self.eccentric_radius ** 2)
        self._body = body
        self._mk = self.motor.breakdown_torque
        self._sk = self.motor.breakdown_slip
        self._text = 0.0

    def _initial_state(self) -> np.ndarray:
        return np.array([self.theta0, self.omega0])

    def _take_loads(self, loads) -> None:
        self._text = float(self._loads[self._body].torque @ self.axis)

    def motor_torque(self, t: float, omega: float) -> float:
        """Kloss torque at the motor shaft [N m] at time t [s] for rotor speed omega [rad/s]."""
        return self._kloss(self.ratio * omega, self.ramp(t))

    def _kloss(self, wm: float, f: float) -> float:
        m = self.motor.torque(wm, f)
        if self.breakdown_scaling == "frequency":
            m *= f / self.rated_frequency
        return m

    def eccentric_torque(self, theta: float) -> float:
        """Gravity torque of the eccentric mass about the axis [N m] at rotor angle theta [rad]."""
        return -self.eccentric_mass * self.gravity * self.eccentric_radius * math.sin(theta + self.eccentric_phase)

    def friction_torque(self, omega: float) -> float:
        """Friction torque at the rotor [N m] (opposes omega [rad/s])."""
        return self.viscous_friction * omega + self.coulomb_friction * math.tanh(omega / self.friction_speed)

    def _rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        omega = y[1]
        drive = self.ratio * self.motor_torque(t, omega)
        load = self._text + self.eccentric_torque(y[0]) if self.eccentric_mass else self._text
        return np.array([omega, (drive - self.friction_torque(omega) + load) / self.inertia])

    def _write_states(self) -> None:
        theta, omega = float(self.y[0]), float(self.y[1])
        st = self._states[self._body]
        st.position[:] = self.center
        st.velocity[:] = 0.0
        st.angular_velocity[:] = omega * self.axis
        st.quaternion[0] = math.cos(0.5 * theta)
        st.quaternion[1:] = math.sin(0.5 * theta) * self.axis

    def signals(self) -> dict[str, float]:
        """frequency_Hz, rotor angle/speed, motor speed (rad/s, rpm), motor torque, slip, power."""
        theta, omega = float(self.y[0]), float(self.y[1])
        f = self.ramp(self.t)
        wm = self.ratio * omega
        m = self._kloss(wm, f)
        return {"frequency_Hz": f, "rotor_angle_rad": theta, "rotor_speed_rad_per_s": omega,
                "rotor_speed_rpm": omega * 30.0 / math.pi, "motor_speed_rad_per_s": wm,
                "motor_speed_rpm": wm * 30.0 / math.pi, "motor_torque_N_m": m,
                "slip": self.motor.slip(wm, f), "power_W": m * wm,
                "external_torque_N_m": self._text, "eccentric_torque_N_m": self.eccentric_torque(theta)}
