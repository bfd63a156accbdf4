"""The rigid-body integrator (`dembody.physics.rigid_body`, issue 20) against closed forms: the
torque-free asymmetric top (Euler's equations with the gyroscopic term) keeps |L| and its energy and
flips about its intermediate axis with the period of the Jacobi elliptic solution (Landau & Lifshitz,
Mechanics, section 37); a constant force and torque give the exact parabola and spin-up."""

import math

import numpy as np
import pytest
from scipy.special import ellipk

from dembody.physics.rigid_body import RigidBodies, to_body

I = np.array([1.0, 2.0, 3.0])       # kg m^2, I1 < I2 < I3


def _flip_half_period(inertia, omega_body) -> float:
    """Time between sign changes of the intermediate component omega_2 of the free asymmetric top:
    2 K(k) / lambda with lambda = sqrt((I3 - I2)(L^2 - 2 E I1) / (I1 I2 I3)) and
    k^2 = (I2 - I1)(2 E I3 - L^2) / ((I3 - I2)(L^2 - 2 E I1)) for L^2 > 2 E I2 (axes 1 and 3 swapped
    otherwise)."""
    i1, i2, i3 = inertia
    L2 = float(np.sum((inertia * omega_body) ** 2))
    e2 = float(np.sum(inertia * omega_body ** 2))       # 2 E
    if L2 < e2 * i2:
        i1, i3 = i3, i1
    lam = math.sqrt((i3 - i2) * (L2 - e2 * i1) / (i1 * i2 * i3))
    m = (i2 - i1) * (e2 * i3 - L2) / ((i3 - i2) * (L2 - e2 * i1))
    return 2.0 * ellipk(m) / lam


def test_torque_free_top_keeps_momentum_and_energy_and_flips_with_the_elliptic_period():
    """Spin 2 rad/s about the intermediate axis, a small wobble about the others; 1e5 steps of 1 ms
    (100 s, 13 flips): |L| kept to 1e-12 (each sub-rotation keeps it exactly), the energy within 1e-5
    (the splitting's error is O((omega dt)^2) = 4e-6; measured 3e-8), and the mean time between
    flips of omega_2 within 0.1 % of 2 K(k) / lambda = 7.8835 s (measured 7.8834 s; a crossing is
    found to one step, 1.3e-4 of the period)."""
    omega0 = np.array([0.02, 2.0, 0.05])
    body = RigidBodies([1.0], [I], [[0.0, 0.0, 0.0]], angular_velocity=[omega0])
    l0 = np.linalg.norm(body.angular_momentum)
    e0 = float(body.kinetic_energy()[0])
    dt, steps = 1e-3, 100_000
    zero = np.zeros((1, 3))
    w2 = np.empty(steps)
    worst_e = 0.0
    for k in range(steps):
        body.step(dt, zero, zero)
        w_body = to_body(body.quaternion, body.angular_momentum)[0] / I
        w2[k] = w_body[1]
        if k % 100 == 0:
            worst_e = max(worst_e, abs(float(body.kinetic_energy()[0]) - e0) / e0)
    assert np.linalg.norm(body.angular_momentum) == pytest.approx(l0, rel=1e-12)
    assert worst_e < 1e-5
    t = dt * np.arange(1, steps + 1)
    crossings = t[1:][np.sign(w2[1:]) != np.sign(w2[:-1])]
    assert len(crossings) >= 4
    measured = float(np.mean(np.diff(crossings)))
    assert measured == pytest.approx(_flip_half_period(I, omega0), rel=1e-3)


def test_constant_force_and_torque_give_the_closed_forms():
    """F = m g down and a torque T about a principal axis from rest: x = g t^2 / 2 and
    omega = T t / I exactly (the leapfrog is exact for constant loads), the orientation turned by
    T t^2 / (2 I) about that axis."""
    m, g, tq = 2.0, 9.81, 0.3
    body = RigidBodies([m], [I], [[0.0, 0.0, 1.0]])
    dt, steps = 1e-3, 500
    for _ in range(steps):
        body.step(dt, [[0.0, 0.0, -m * g]], [[0.0, 0.0, tq]])
    t = dt * steps
    assert body.position[0, 2] == pytest.approx(1.0 - 0.5 * g * t * t, abs=1e-12)
    assert body.velocity[0, 2] == pytest.approx(-g * t, rel=1e-12)
    assert body.angular_velocity()[0] == pytest.approx([0.0, 0.0, tq * t / I[2]], abs=1e-12)
    angle = 2.0 * math.atan2(body.quaternion[0, 3], body.quaternion[0, 0])
    assert angle == pytest.approx(tq * t * t / (2 * I[2]), rel=1e-9)


def test_state_dict_resumes_bit_for_bit():
    a = RigidBodies([1.0], [I], [[0.0, 0.0, 0.0]], angular_velocity=[[0.3, 1.0, -0.2]])
    f, tq = [[0.1, 0.0, -1.0]], [[0.01, 0.02, 0.0]]
    for _ in range(50):
        a.step(1e-3, f, tq)
    saved = a.state_dict()
    b = RigidBodies([1.0], [I], [[9.0, 9.0, 9.0]])
    b.load_state_dict(saved)
    for body in (a, b):
        for _ in range(50):
            body.step(1e-3, f, tq)
    assert np.array_equal(a.position, b.position) and np.array_equal(a.quaternion, b.quaternion)
    assert np.array_equal(a.angular_momentum, b.angular_momentum)


def test_bad_bodies_are_refused():
    with pytest.raises(ValueError, match=r"mass = \[0.0\] kg; allowed: finite, > 0"):
        RigidBodies([0.0], [I], [[0, 0, 0]])
    with pytest.raises(ValueError, match="inertia = .*positive-definite"):
        RigidBodies([1.0], [[1.0, -2.0, 3.0]], [[0, 0, 0]])
    with pytest.raises(ValueError, match="zero quaternion"):
        RigidBodies([1.0], [I], [[0, 0, 0]], quaternion=[[0, 0, 0, 0]])
