"""Why the calibration blows up at particle friction >= 0.5 and dt = 5e-5 s: the sticking tangential mode.

A contact that sticks (|F_t| < mu F_n) is a spring k_t = 8 G* sqrt(R* d) between the contact points,
and the contact point moves with both the centre and the spin: the mode's inverse mass is
1/m + r^2/I = 3.5/m for a sphere on a wall, so omega_t = sqrt(3.5 k_t / m) (about 1.7 x the normal
mode's). Its damping gamma_t = -2 sqrt(5/6) beta sqrt(k_t m*) (Eq. 119-120, m* = m at a wall) acts on
that smaller mass: zeta_t = gamma_t / (2 sqrt(k_t m / 3.5)) = 0.78 at e = 0.2. An explicit scheme with
velocity damping is stable for omega dt < 2 (sqrt(1 + zeta^2) - zeta) (Belytschko, Liu, Moran,
Nonlinear Finite Elements, section 6.3), 0.98 here. For the smallest PVC grains (2.5 mm) at an overlap
of 2 % of the radius, omega_t dt = 1.34 at 5e-5 s and 0.67 at 2.5e-5 s (docs/calibration.md). Only
sticking contacts carry the mode, so low friction, where contacts slide, hides it.

The test: a 2.5 mm PVC sphere pressed onto a wall to 2 % of its radius, friction 10 (it sticks),
sliding at 0.1 mm/s at the start. Below the limit it settles into rolling (kinetic energy 5/7 x 1.4 of
the start, i.e. 0.714); above it the energy grows without bound.
"""

import math

import pytest

from dembody.engine.simulation import ContactSettings
from dembody.engine.walls import WallPlane
from dembody.materials import effective_shear, effective_young, preset
from dembody.physics.timestep import sticking_mode_critical_step
from tests.conftest import single_material_sim

RADIUS = 1.25e-3       # m
OVERLAP_RATIO = 0.02
SPEED = 1e-4           # m/s


def mode() -> tuple[float, float]:
    """(omega_t [rad/s], critical omega_t dt) of the sticking sphere-wall contact (module doc)."""
    m = preset("pvc")
    mass = m.density * 4.0 / 3.0 * math.pi * RADIUS ** 3
    k_t = 8.0 * effective_shear(m, m) * math.sqrt(RADIUS * OVERLAP_RATIO * RADIUS)
    beta = math.log(m.restitution) / math.sqrt(math.log(m.restitution) ** 2 + math.pi ** 2)
    gamma_t = -2.0 * math.sqrt(5.0 / 6.0) * beta * math.sqrt(k_t * mass)
    zeta = gamma_t / (2.0 * math.sqrt(k_t * mass / 3.5))
    return math.sqrt(3.5 * k_t / mass), 2.0 * (math.sqrt(1.0 + zeta * zeta) - zeta)


def energy_ratio(omega_dt: float, steps: int = 2000) -> float:
    """Kinetic energy after `steps` over the starting one, at the step giving omega_t dt = omega_dt."""
    m = preset("pvc")
    mass = m.density * 4.0 / 3.0 * math.pi * RADIUS ** 3
    delta = OVERLAP_RATIO * RADIUS
    press = 4.0 / 3.0 * effective_young(m, m) * math.sqrt(RADIUS) * delta ** 1.5 / mass  # m/s^2 holding delta
    omega, _ = mode()
    sim = single_material_sim(walls=[WallPlane((0, 0, 0), (0, 0, 1), "m")], dt=omega_dt / omega,
                              gravity=(0.0, 0.0, -press), contact=ContactSettings(rolling="none"), friction=10.0)
    sim.allow_unsafe_time_step = True
    sim.insert_spheres([[0.0, 0.0, RADIUS - delta]], [2 * RADIUS], "m", velocity=[[SPEED, 0.0, 0.0]])
    sim.step(steps)
    v, w = sim.particles.velocity[0], sim.particles.angular_velocity[0]
    energy = 0.5 * mass * (v[0] ** 2 + v[1] ** 2) + 0.5 * 0.4 * mass * RADIUS ** 2 * float(w @ w)
    return energy / (0.5 * mass * SPEED ** 2)


def test_sticking_contact_stable_below_and_unstable_above_the_limit():
    _, limit = mode()
    assert limit == pytest.approx(0.98, abs=0.01)   # zeta_t = sqrt(5/6) |beta| sqrt(3.5) = 0.78 at e = 0.2
    below = energy_ratio(0.85 * limit)
    above = energy_ratio(1.15 * limit)
    assert below == pytest.approx(0.714, rel=0.01)   # rolling without slip: (5/7)^2 x 1.4
    assert above > 1e3


def test_engine_estimate_is_the_sticking_limit_and_warns_at_the_calibration_step():
    """`Simulation.sticking_critical_step` is the limit above for the sphere-wall contact at the Hertz
    impact overlap of its impact speed, and the time-step check warns at the calibration's 5e-5 s for
    2.5 mm PVC grains at 1 m/s (where mu >= 0.5 blew up) but not at 2.5e-5 s (where they ran)."""
    m = preset("pvc")
    mass = m.density * 4.0 / 3.0 * math.pi * RADIUS ** 3
    beta = math.log(m.restitution) / math.sqrt(math.log(m.restitution) ** 2 + math.pi ** 2)

    def closed_form(m_eff, r_eff):
        delta = (15.0 * m_eff / (16.0 * effective_young(m, m) * math.sqrt(r_eff))) ** 0.4   # 1 m/s impact
        k_t = 8.0 * effective_shear(m, m) * math.sqrt(r_eff * delta)
        gamma_t = -2.0 * math.sqrt(5.0 / 6.0) * beta * math.sqrt(k_t * m_eff)
        return sticking_mode_critical_step(m_eff, k_t, gamma_t)

    def sim_at(dt, friction=0.3):
        sim = single_material_sim(walls=[WallPlane((0, 0, 0), (0, 0, 1), "m")], dt=dt, friction=friction)
        sim.max_impact_speed = 1.0
        sim.insert_spheres([[0.0, 0.0, 0.1]], [2 * RADIUS], "m")
        return sim

    # Of the sphere-wall (m* = m, R* = R) and sphere-sphere (m/2, R/2) contacts the latter is stiffer.
    assert closed_form(mass / 2, RADIUS / 2) < closed_form(mass, RADIUS)
    assert sim_at(5e-5).sticking_critical_step() == pytest.approx(closed_form(mass / 2, RADIUS / 2), rel=1e-12)
    assert 2.5e-5 < closed_form(mass / 2, RADIUS / 2) < 5e-5
    with pytest.warns(UserWarning, match="sticking tangential mode"):
        sim_at(5e-5).check_time_step()
    assert "above the sticking" not in sim_at(2.5e-5).check_time_step()
    assert math.isinf(sim_at(5e-5, friction=0.0).sticking_critical_step())   # no friction, nothing sticks
