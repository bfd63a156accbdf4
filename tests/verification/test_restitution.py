"""Normal impacts: the rebound speed ratio equals the coefficient of restitution e.

Hertz damping by Eq. 118-121 (gamma = -2 sqrt(5/6) beta sqrt(S m*), beta = ln e / sqrt(ln^2 e + pi^2)),
and the linear spring-dashpot with gamma = -2 beta sqrt(k m*). The damped normal force may turn
slightly attractive at the end of the contact (the default); clamping it at zero raises the
effective restitution, which the last test documents.
"""

import numpy as np
import pytest

from dembody.engine.simulation import ContactSettings
from dembody.engine.walls import WallPlane
from tests.conftest import single_material_sim

R = 0.002  # m
DT = 2e-7  # s, about 1/800 of the contact time at 1 m/s


def rebound_from_plane(e, contact=None, speed=1.0):
    sim = single_material_sim(walls=[WallPlane((0, 0, 0), (0, 0, 1), "m")], dt=DT, contact=contact,
                              restitution=e)
    sim.insert_spheres([[0, 0, R + 1e-5]], [2 * R], "m", velocity=[[0, 0, -speed]])
    sim.step(6000)
    assert sim.total_wall_contacts() == 0, "contact not finished"
    return sim.particles.velocity[0, 2] / speed, sim


def rebound_head_on(e, contact=None, speed=0.5):
    sim = single_material_sim(dt=DT, contact=contact, restitution=e)
    sim.insert_spheres([[-R - 1e-5, 0, 0], [R + 1e-5, 0, 0]], [2 * R, 2 * R], "m",
                       velocity=[[speed, 0, 0], [-speed, 0, 0]])
    sim.step(6000)
    v = sim.particles.velocity[np.argsort(sim.particles.ids)]
    return (v[1, 0] - v[0, 0]) / (2 * speed), sim


@pytest.mark.parametrize("e", [0.2, 0.5, 0.9])
def test_rebound_on_plane_equals_restitution(e):
    """Sphere on a plane, Hertz-Mindlin (Eq. 118-121): v_out / v_in = e within 2 %."""
    ratio, _ = rebound_from_plane(e)
    assert ratio == pytest.approx(e, rel=0.02)


@pytest.mark.parametrize("e", [0.2, 0.5, 0.9])
def test_rebound_head_on_pair_equals_restitution(e):
    """Two equal spheres head-on, Hertz-Mindlin (Eq. 118-121): separation / approach speed = e within 2 %."""
    ratio, _ = rebound_head_on(e)
    assert ratio == pytest.approx(e, rel=0.02)


@pytest.mark.parametrize("e", [0.2, 0.9])
def test_rebound_linear_spring_dashpot_equals_restitution(e):
    """Hooke model: e = exp(-pi zeta / sqrt(1 - zeta^2)) for gamma = 2 zeta sqrt(k m*) (MFiX-DEM DEM-01)."""
    contact = ContactSettings(normal="hooke", hooke_normal_stiffness=2000.0)
    ratio, _ = rebound_from_plane(e, contact=contact)
    assert ratio == pytest.approx(e, rel=0.02)


def test_elastic_impact_conserves_kinetic_energy():
    """e = 1: kinetic energy after the head-on impact equals the energy before within 0.1 %."""
    speed = 0.5
    _, sim = rebound_head_on(1.0, speed=speed)
    mass = sim.particles.mass[0]
    before = 2 * 0.5 * mass * speed ** 2
    assert sim.particles.kinetic_energy() == pytest.approx(before, rel=1e-3)


def test_clamped_normal_force_raises_effective_restitution():
    """Clamping the damped normal force at zero (LIGGGHTS' limitForce) gives a larger rebound than e;
    docs/reference_dissertation.md section 5 saw e = 0.2 become about 0.32."""
    ratio, _ = rebound_from_plane(0.2, contact=ContactSettings(limit_normal_force=True))
    assert 0.28 < ratio < 0.36
