"""The two ways of applying the Coulomb and rolling limits, one contact against closed forms.

Hertz-Mindlin (docs/reference_dissertation.md section 2, Eq. 110-122): k_n = 4/3 Y* sqrt(R* d), k_t = 8 G* sqrt(R* d),
gamma = -2 sqrt(5/6) beta sqrt(S m*) with S_n = 2 Y* sqrt(R* d), S_t = k_t; F_n = k_n d - gamma_n v_n;
F_t = -k_t s - gamma_t v_t, s the tangential spring [m]. 'dembody' caps |F_t| at mu max(F_n, 0);
'liggghts' (LIGGGHTS 3.8, tangential_model_history.h) tests the spring alone against mu |F_n| and adds
the damping only while the spring sticks. EPSD2 (Eq. 125-126): the rolling spring grows by
k_r w_t dt, k_r = R*^2 k_t, w_t the tangential part of the relative spin; at a wall 'liggghts' takes the
particle's spin alone (surface_model_default.h), 'dembody' the spin relative to the wall.
"""

import math

import numpy as np
import pytest

from dembody.engine.simulation import ContactSettings
from dembody.materials import preset
from dembody.physics.contact import contact_model_bundle, contact_response, surface_contact
from tests.conftest import single_material_sim

R1 = R2 = 0.002          # m
DELTA = 2e-5             # m
DT = 1e-6                # s


def closed_form(vn: float) -> dict:
    """Stiffnesses, damping coefficients and F_n of the PVC pair at DELTA with normal velocity vn [m/s]."""
    m = preset("pvc")
    y_eff = 1.0 / (2 * (1 - m.poisson_ratio ** 2) / m.youngs_modulus)
    g_eff = 1.0 / (2 * 2 * (2 - m.poisson_ratio) * (1 + m.poisson_ratio) / m.youngs_modulus)
    r_eff = R1 * R2 / (R1 + R2)
    mass = m.density * 4.0 / 3.0 * math.pi * R1 ** 3
    m_eff = mass / 2
    root = math.sqrt(r_eff * DELTA)
    beta = math.log(m.restitution) / math.sqrt(math.log(m.restitution) ** 2 + math.pi ** 2)
    k_n, k_t = 4.0 / 3.0 * y_eff * root, 8.0 * g_eff * root
    gamma_n = -2.0 * math.sqrt(5.0 / 6.0) * beta * math.sqrt(2.0 * y_eff * root * m_eff)
    gamma_t = -2.0 * math.sqrt(5.0 / 6.0) * beta * math.sqrt(k_t * m_eff)
    return {"k_n": k_n, "k_t": k_t, "gamma_n": gamma_n, "gamma_t": gamma_t, "f_n": k_n * DELTA - gamma_n * vn,
            "mu": m.friction, "r_eff": r_eff, "m_eff": m_eff, "mu_r": m.rolling_friction}


def respond(convention: str, vn: float, vt: float, wt: float = 0.0):
    """(force [N], rolling torque [N m], history) of one fresh contact along z, sliding along x at vt."""
    sim = single_material_sim()
    c = closed_form(vn)
    hist = np.zeros((1, 6))
    out = contact_response(0.0, 0.0, 1.0, DELTA, c["r_eff"], c["m_eff"], 1e-12,
                           vt, 0.0, vn, 0.0, wt, 0.0, sim.table, 0, 0, hist, 0, DT,
                           contact_model_bundle("hertz", "epsd2", False, convention, 0.3))
    return np.array(out[:3]), np.array(out[3:]), hist[0]


def test_sticking_spring_with_large_damping():
    """Spring below mu F_n, spring + damping above: 'dembody' caps the total at mu F_n, 'liggghts'
    returns spring + damping uncapped and keeps the spring at v_t dt."""
    c = closed_form(0.0)
    spring_per_speed = c["k_t"] * DT
    # A speed where the spring is half the limit: the damping (gamma_t >> k_t dt) then exceeds it.
    vt = 0.5 * c["mu"] * c["f_n"] / spring_per_speed
    assert (spring_per_speed + c["gamma_t"]) * vt > 2 * c["mu"] * c["f_n"]  # the case is what it claims
    f_d, _, h_d = respond("dembody", 0.0, vt)
    f_l, _, h_l = respond("liggghts", 0.0, vt)
    assert f_d[2] == pytest.approx(c["f_n"], rel=1e-10)
    assert f_l[2] == pytest.approx(c["f_n"], rel=1e-10)
    assert f_d[0] == pytest.approx(-c["mu"] * c["f_n"], rel=1e-10)
    assert h_d[0] == pytest.approx(c["mu"] * c["f_n"] / c["k_t"], rel=1e-10)
    assert f_l[0] == pytest.approx(-(spring_per_speed + c["gamma_t"]) * vt, rel=1e-10)
    assert h_l[0] == pytest.approx(vt * DT, rel=1e-10)


def test_sliding_spring_liggghts_drops_damping():
    """Spring above mu F_n: both give mu F_n against the sliding, 'liggghts' without damping."""
    c = closed_form(0.0)
    vt = 3.0 * c["mu"] * c["f_n"] / (c["k_t"] * DT)
    f_d, _, _ = respond("dembody", 0.0, vt)
    f_l, _, h_l = respond("liggghts", 0.0, vt)
    assert f_d[0] == pytest.approx(-c["mu"] * c["f_n"], rel=1e-10)
    assert f_l[0] == pytest.approx(-c["mu"] * c["f_n"], rel=1e-10)
    assert h_l[0] == pytest.approx(c["mu"] * c["f_n"] / c["k_t"], rel=1e-10)


def test_tensile_damped_normal_force():
    """Receding contact, F_n = k_n d - gamma_n v_n < 0: 'dembody' has no friction and no rolling torque,
    'liggghts' limits both with |F_n| (mu |F_n| and mu_r R* |F_n|)."""
    c0 = closed_form(0.0)
    vn = 3.0 * c0["k_n"] * DELTA / c0["gamma_n"]          # damping three times the elastic force
    c = closed_form(vn)
    assert c["f_n"] < 0
    vt = 3.0 * c["mu"] * abs(c["f_n"]) / (c["k_t"] * DT)   # the spring alone is past the limit
    wt = 3.0 * c["mu_r"] * abs(c["f_n"]) / (c["r_eff"] * c["k_t"] * DT)  # rolling spring R*^2 k_t w dt past it
    f_d, m_d, _ = respond("dembody", vn, vt, wt)
    f_l, m_l, _ = respond("liggghts", vn, vt, wt)
    assert f_d[2] == pytest.approx(c["f_n"], rel=1e-10)
    assert f_d[0] == 0.0
    assert np.all(m_d == 0.0)
    assert f_l[2] == pytest.approx(c["f_n"], rel=1e-10)
    assert f_l[0] == pytest.approx(-c["mu"] * abs(c["f_n"]), rel=1e-10)
    assert np.linalg.norm(m_l) == pytest.approx(c["mu_r"] * c["r_eff"] * abs(c["f_n"]), rel=1e-10)


@pytest.mark.parametrize("spin_like_wall", [False, True])
def test_wall_rolling_sees_relative_or_own_spin(spin_like_wall):
    """A sphere on a wall turning at 20 rad/s about x: at rest, 'dembody' feels a rolling torque
    k_r w dt and 'liggghts' none; spinning with the wall, the reverse."""
    m = preset("pvc")
    sim = single_material_sim()
    omega_wall = 20.0
    r_eff, mass = R1, m.density * 4.0 / 3.0 * math.pi * R1 ** 3
    g_eff = 1.0 / (2 * 2 * (2 - m.poisson_ratio) * (1 + m.poisson_ratio) / m.youngs_modulus)  # wall also PVC
    k_r = r_eff ** 2 * 8.0 * g_eff * math.sqrt(r_eff * DELTA)
    torques = {}
    for convention in ("dembody", "liggghts"):
        x = np.array([[0.0, 0.0, R1 - DELTA]])
        v = np.zeros((1, 3))
        w = np.array([[omega_wall if spin_like_wall else 0.0, 0.0, 0.0]])
        hist = np.zeros((1, 6))
        li = R1 - 0.5 * DELTA
        # The wall turns about the contact point's x line, so the surface there is at rest.
        out = surface_contact(x, v, w, 0, R1, mass, 0.4 * mass * R1 ** 2, 0.0, 0.0, 1.0, DELTA, 0.0, 0.0, R1 - li,
                              (0.0, 0.0, 0.0), (omega_wall, 0.0, 0.0), sim.table, 0, 0, hist, 0, DT,
                              contact_model_bundle("hertz", "epsd2", False, convention, 0.3))
        force, torque = np.array(out[:3]), np.array(out[3:6])
        torques[convention] = torque + li * np.cross([0.0, 0.0, 1.0], force)  # rolling part: torque minus lever x F
    relative_spin = 0.0 if spin_like_wall else omega_wall
    own_spin = omega_wall if spin_like_wall else 0.0
    assert np.linalg.norm(torques["dembody"]) == pytest.approx(k_r * relative_spin * DT, rel=1e-9, abs=1e-30)
    assert np.linalg.norm(torques["liggghts"]) == pytest.approx(k_r * own_spin * DT, rel=1e-9, abs=1e-30)


def test_unknown_friction_convention_is_refused():
    with pytest.raises(ValueError, match=r"contact.friction_convention = 'edem' is unknown; allowed: dembody, liggghts"):
        ContactSettings(friction_convention="edem")
