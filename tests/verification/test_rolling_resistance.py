"""Rolling resistance (section 3.2.3.2, Eq. 125-126): a sphere rolling on a plane under EPSD2 stops
after the distance a constant resisting torque mu_r R* F_n predicts; CDT oscillates at rest."""


import numpy as np
import pytest

from dembody.engine.simulation import ContactSettings
from dembody.engine.walls import WallPlane
from tests.conftest import single_material_sim

G = 9.81
R = 0.002
MU_R = 0.1
V0 = 0.1


def rolling_sphere(model, duration, dt=1e-5):
    sim = single_material_sim(walls=[WallPlane((0, 0, 0), (0, 0, 1), "m")], dt=dt, gravity=(0, 0, -G),
                              contact=ContactSettings(rolling=model), friction=0.5, rolling_friction=MU_R)
    sim.insert_spheres([[0, 0, R]], [2 * R], "m")
    sim.step(2000)  # settle on the plane
    sim.particles.velocity[0] = (V0, 0.0, 0.0)
    sim.particles.angular_velocity[0] = (0.0, V0 / R, 0.0)  # rolling without slip
    x0 = sim.particles.position[0, 0]
    omegas = []
    for _ in range(int(duration / dt)):
        sim.step(1)
        omegas.append(sim.particles.angular_velocity[0, 1])
    return sim.particles.position[0, 0] - x0, np.array(omegas), sim


def test_epsd2_stopping_distance_matches_constant_torque():
    """Constant torque M = mu_r R N on a rolling sphere: a = -(5/7) mu_r g, so the stopping distance is
    d = 7 v0^2 / (10 mu_r g) (energy 7/10 m v0^2 spent as mu_r m g d); within 5 %."""
    distance, omegas, sim = rolling_sphere("epsd2", duration=0.25)
    expected = 7.0 * V0 ** 2 / (10.0 * MU_R * G)
    assert distance == pytest.approx(expected, rel=0.05)
    assert abs(sim.particles.velocity[0, 0]) < 1e-4  # it has stopped


def test_cdt_oscillates_at_rest_while_epsd2_settles():
    """CDT applies -mu_r R N w/|w| whatever |w| is, so at rest the torque on the sphere flips sign every
    step at full magnitude M = mu_r R N and the sphere never comes to rest; EPSD2's spring lets the
    torque and the spin die out."""
    tails = {}
    for model in ("cdt", "epsd2"):
        _, _, sim = rolling_sphere(model, duration=0.2)
        torques, omegas = [], []
        for _ in range(200):
            sim.step(1)
            torques.append(sim.particles.torque[0, 1])
            omegas.append(sim.particles.angular_velocity[0, 1])
        tails[model] = (np.array(torques), np.array(omegas))
    m = sim.particles.mass[0]
    resisting = MU_R * R * m * G
    torque_cdt, omega_cdt = tails["cdt"]
    torque_epsd2, omega_epsd2 = tails["epsd2"]
    assert np.count_nonzero(np.diff(np.sign(torque_cdt)) != 0) >= 190
    assert np.median(np.abs(torque_cdt)) > 0.5 * resisting
    assert np.max(np.abs(torque_epsd2)) < 1e-3 * resisting
    assert np.min(np.abs(omega_cdt)) > 100 * np.max(np.abs(omega_epsd2))
