"""Static contact forces against closed forms: Hertz (Eq. 110-111) and SJKR cohesion (Eq. 123-124)."""

import math

import numpy as np
import pytest

from dembody.engine.walls import WallPlane
from dembody.materials import effective_young, preset
from tests.conftest import single_material_sim


@pytest.mark.parametrize("overlap_ratio", [0.001, 0.01, 0.05])
def test_hertz_normal_force_pair_matches_closed_form(overlap_ratio):
    """F = 4/3 Y* sqrt(R*) delta^1.5 for two resting spheres of unequal size (Eq. 110-111, 114, 116)."""
    r1, r2 = 0.002, 0.003
    delta = overlap_ratio * r1
    sim = single_material_sim()
    sim.insert_spheres([[0, 0, 0], [r1 + r2 - delta, 0, 0]], [2 * r1, 2 * r2], "m")
    sim.prepare()
    m = preset("pvc")
    y_eff = effective_young(m, m)
    r_eff = r1 * r2 / (r1 + r2)
    expected = 4.0 / 3.0 * y_eff * math.sqrt(r_eff) * delta ** 1.5
    f = sim.particles.force[np.argsort(sim.particles.ids)]
    assert f[0, 0] == pytest.approx(-expected, rel=1e-10)
    assert f[1, 0] == pytest.approx(expected, rel=1e-10)
    assert np.allclose(f[:, 1:], 0.0, atol=1e-15 * expected)


def test_hertz_normal_force_wall_uses_sphere_radius():
    """Sphere on a plane: R* = R, F = 4/3 Y* sqrt(R) delta^1.5 (Eq. 110-111, wall with R -> inf)."""
    r, delta = 0.002, 2e-5
    sim = single_material_sim(walls=[WallPlane((0, 0, 0), (0, 0, 1), "m")])
    sim.insert_spheres([[0, 0, r - delta]], [2 * r], "m")
    sim.prepare()
    m = preset("pvc")
    expected = 4.0 / 3.0 * effective_young(m, m) * math.sqrt(r) * delta ** 1.5
    assert sim.particles.force[0, 2] == pytest.approx(expected, rel=1e-10)


def test_sjkr_adds_attraction_2pi_delta_2rstar_kcoh():
    """SJKR: the cohesive pair differs from the cohesionless one by -k_coh 2 pi delta (2 R*) (Eq. 123-124)."""
    r1, r2, delta, k_coh = 0.002, 0.0025, 3e-5, 1.5e5
    forces = []
    for cohesion in (0.0, k_coh):
        sim = single_material_sim(cohesion_energy_density=cohesion)
        sim.insert_spheres([[0, 0, 0], [0, 0, r1 + r2 - delta]], [2 * r1, 2 * r2], "m")
        sim.prepare()
        forces.append(sim.particles.force[np.argsort(sim.particles.ids)][1, 2])
    r_eff = r1 * r2 / (r1 + r2)
    expected_attraction = k_coh * 2.0 * math.pi * delta * 2.0 * r_eff
    assert forces[0] - forces[1] == pytest.approx(expected_attraction, rel=1e-10)
    assert expected_attraction > 0.1 * forces[0]  # the check is not lost in round-off
