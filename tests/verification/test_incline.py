"""A sphere on an incline with rolling resistance above its friction (mu_r > mu, so it cannot roll):
it sticks below tan(theta) = mu and slides above with a = g (sin theta - mu cos theta)."""

import math

import numpy as np
import pytest

from dembody.engine.simulation import ContactSettings
from dembody.engine.walls import WallPlane
from tests.conftest import single_material_sim

G = 9.81
MU = 0.3
R = 0.002


def run_on_incline(theta_deg, duration=0.25, dt=1e-5):
    theta = math.radians(theta_deg)
    # The floor stays horizontal and gravity tilts: the same physics as a tilted plane.
    gravity = (G * math.sin(theta), 0.0, -G * math.cos(theta))
    sim = single_material_sim(walls=[WallPlane((0, 0, 0), (0, 0, 1), "m")], dt=dt, gravity=gravity,
                              contact=ContactSettings(rolling="epsd2"), friction=MU, rolling_friction=0.6)
    sim.insert_spheres([[0, 0, R]], [2 * R], "m")
    times, speeds, xs = [], [], []
    steps = int(duration / dt)
    for k in range(steps // 100):
        sim.step(100)
        times.append(sim.time)
        speeds.append(sim.particles.velocity[0, 0])
        xs.append(sim.particles.position[0, 0])
    return np.array(times), np.array(speeds), np.array(xs), sim


@pytest.mark.parametrize("theta_deg", [10.0, 15.0])
def test_sticks_below_friction_angle(theta_deg):
    """tan(theta) < mu = 0.3 (16.7 deg): the sphere stays put (creep below 1 micrometre in 0.2 s)."""
    t, v, x, _ = run_on_incline(theta_deg)
    late = t > 0.05
    assert abs(x[late][-1] - x[late][0]) < 1e-6
    assert np.max(np.abs(v[late])) < 1e-4


@pytest.mark.parametrize("theta_deg", [25.0, 35.0])
def test_slides_above_friction_angle_with_coulomb_acceleration(theta_deg):
    """tan(theta) > mu: a = g (sin theta - mu cos theta) within 2 % (Coulomb limit, Eq. 113)."""
    t, v, _, sim = run_on_incline(theta_deg)
    late = t > 0.05
    slope = np.polyfit(t[late], v[late], 1)[0]
    theta = math.radians(theta_deg)
    expected = G * (math.sin(theta) - MU * math.cos(theta))
    assert slope == pytest.approx(expected, rel=0.02)
    # Rolling resistance holds the spin: the sphere slides rather than rolls.
    assert abs(sim.particles.angular_velocity[0, 1]) * R < 0.05 * abs(v[-1])
