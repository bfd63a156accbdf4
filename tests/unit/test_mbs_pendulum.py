"""Plane pendulum: the energy verification of thesis section 3.1.4 and the `MachinePendulum` model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dembody.mbs import BodyLoad, MachinePendulum
from dembody.mbs.integrators import IntegratorRK4, IntegratorRK45
from dembody.mbs.protocol import MachineModel, MachineSignals, quaternion_to_matrix
from dembody.mbs.verify import ENERGY_TOLERANCE, exact_angle, exact_period, verify_pendulum


@pytest.fixture(scope="module")
def verification():
    return verify_pendulum()  # l = 1 m, g = 9.81, phi0 = pi/2, omega0 = 0, 20 s, Euler h = 1e-3 s, rk45


def test_explicit_euler_gains_energy_on_the_plane_pendulum(verification):
    """Section 3.1.4: explicit Euler (Eq. 80), h = 1e-3 s, gains energy; after 20 s more than +10 %
    (13.5 % measured) and the energy at the end is the largest seen (monotone growth per period)."""
    euler = verification.euler
    assert euler.method == "euler" and euler.settings == {"h": 1e-3}
    assert verification.euler_gains_energy
    assert euler.final_relative_energy_change > 0.10
    assert euler.energy[-1] == max(euler.energy)


def test_adaptive_method_keeps_the_energy_within_0_1_percent(verification):
    """Section 3.1.4: the adaptive Dormand-Prince method (ode45) keeps |E - E0| / E0 <= 0.1 % over 20 s,
    and its angle follows the exact elliptic solution within 1e-3 rad."""
    rk = verification.adaptive
    assert rk.method == "rk45" and verification.energy_tolerance == ENERGY_TOLERANCE == 1e-3
    assert verification.adaptive_within_tolerance
    assert rk.max_abs_relative_energy_change <= 1e-3
    assert rk.max_angle_error_rad < 1e-3
    assert verification.passed
    assert verification.initial_energy == pytest.approx(9.81, rel=1e-15)  # m g l with m = 1 kg


def test_result_json_and_plot(verification, tmp_path):
    import json

    d = json.loads(verification.to_json())
    assert d["checks"] == {"euler_gains_energy": True, "adaptive_within_tolerance": True, "passed": True}
    assert len(d["runs"][0]["time"]) == len(d["runs"][0]["energy"]) == 401
    path = verification.plot(tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 10_000 and path.endswith("p.png")


def test_exact_solution_period():
    """T = 4 K(k^2) sqrt(l/g) = 2.3678 s for phi0 = pi/2 (1.18 x the small-angle period); the closed form
    returns to phi0 after one period (1e-9 rad)."""
    T = exact_period(1.0, 9.81, math.pi / 2)
    assert T == pytest.approx(2 * math.pi * math.sqrt(1 / 9.81) * 1.18034, rel=1e-5)
    assert exact_angle(np.array([0.0, T, 0.5 * T]), 1.0, 9.81, math.pi / 2) == pytest.approx(
        [math.pi / 2, math.pi / 2, -math.pi / 2], abs=1e-9)


def test_pendulum_satisfies_the_protocol():
    m = MachinePendulum()
    assert isinstance(m, MachineModel) and isinstance(m, MachineSignals)
    assert m.body_names() == ["bob"]


def test_static_equilibrium_under_a_constant_horizontal_force():
    """Force F_x = m g at the bob: equilibrium tan(phi) = F_x / (m g) -> phi = pi/4; with damping
    c = 5 N m s/rad the pendulum settles there within 1e-6 rad after 30 s (RK4)."""
    m = MachinePendulum(mass=2.0, damping=5.0, phi0=0.0, integrator=IntegratorRK4(step=1e-3))
    m.initialize(0.0)
    m.apply_loads({"bob": BodyLoad(force=[2.0 * 9.81, 0.0, 0.0])})
    for k in range(300):
        m.step(k * 0.1, 0.1)
    assert m.angle == pytest.approx(math.pi / 4, abs=1e-6)
    st = m.body_states()["bob"]
    assert st.position == pytest.approx([math.sin(math.pi / 4), -math.cos(math.pi / 4), 0.0], abs=1e-6)


def test_torque_about_the_bob_acts_like_a_force_couple():
    """A torque T_z at the bob and a tangential force T_z / L give the same motion (same generalized force)."""
    a, b = MachinePendulum(length=0.5), MachinePendulum(length=0.5)
    for m in (a, b):
        m.initialize(0.0)
    a.apply_loads({"bob": BodyLoad(torque=[0.0, 0.0, 3.0])})
    # at phi = pi/2 the bob is at (L, 0): tangential direction +y
    b.apply_loads({"bob": BodyLoad(force=[0.0, 3.0 / 0.5, 0.0])})
    a.step(0.0, 1e-3)
    b.step(0.0, 1e-3)
    assert a.angular_velocity == pytest.approx(b.angular_velocity, rel=1e-6)


def test_general_plane_x_z_with_gravity_along_minus_z():
    """Axis -y, down -z: the same motion as the default x-y plane (energy, angle), bob in the x-z
    plane, orientation quaternion rotates the initial bob vector onto the current one, and the velocity
    is the time derivative of the position (central difference, 1e-6)."""
    ref = MachinePendulum(integrator=IntegratorRK45(rtol=1e-10, atol=1e-12))
    m = MachinePendulum(pivot=(0.3, 0.0, 1.0), axis=(0.0, -1.0, 0.0), down=(0.0, 0.0, -1.0),
                        integrator=IntegratorRK45(rtol=1e-10, atol=1e-12))
    for x in (ref, m):
        x.initialize(0.0)
        x.step(0.0, 0.7)
    assert m.angle == pytest.approx(ref.angle, abs=1e-10)
    assert m.energy() == pytest.approx(ref.energy(), rel=1e-10)
    st = m.body_states()["bob"].copy()
    w = m.angular_velocity
    assert st.angular_velocity == pytest.approx([0.0, -w, 0.0], abs=1e-15)
    r = st.position - m.pivot
    assert r[1] == pytest.approx(0.0, abs=1e-15) and np.linalg.norm(r) == pytest.approx(1.0, rel=1e-12)
    R = quaternion_to_matrix(st.quaternion)
    assert R @ np.array([0.0, 0.0, -1.0]) == pytest.approx(r, abs=1e-12)
    h = 1e-5
    m.step(0.7, h)
    p1 = m.body_states()["bob"].position.copy()
    back = MachinePendulum(pivot=(0.3, 0.0, 1.0), axis=(0.0, -1.0, 0.0), down=(0.0, 0.0, -1.0),
                           integrator=IntegratorRK45(rtol=1e-10, atol=1e-12))
    back.initialize(0.0)
    back.step(0.0, 0.7 - h)
    p0 = back.body_states()["bob"].position.copy()
    assert (p1 - p0) / (2 * h) == pytest.approx(st.velocity, abs=1e-6)


def test_bad_input_is_refused_with_names():
    m = MachinePendulum()
    with pytest.raises(RuntimeError, match="before initialize"):
        m.step(0.0, 1e-3)
    m.initialize(0.0)
    with pytest.raises(KeyError, match="no body named 'rotor'.*bob"):
        m.apply_loads({"rotor": BodyLoad()})
    with pytest.raises(ValueError, match="not the model time"):
        m.step(1.0, 1e-3)
    with pytest.raises(ValueError, match="length"):
        MachinePendulum(length=-1.0)
    with pytest.raises(ValueError, match="normal to axis"):
        MachinePendulum(axis=(0, 0, 1), down=(0, 0.5, 1))
