"""Contact history is keyed by partner and survives neighbour rebuilds (Eq. 112-113 need the
accumulated tangential displacement)."""

import numpy as np

from dembody.engine.walls import WallPlane
from tests.conftest import single_material_sim

R = 0.002


def sliding_pair():
    """Sphere B pressed against sphere A (which leans on a side wall) by a sideways gravity component
    and pulled along y by another, so it slides slowly past A on the floor while A sticks."""
    walls = [WallPlane((0, 0, 0), (0, 0, 1), "m"), WallPlane((0, 0, 0), (1, 0, 0), "m")]
    sim = single_material_sim(walls=walls, dt=1e-5, gravity=(-5.0, 4.0, -9.81), friction=0.3, rolling_friction=0.0,
                              restitution=0.9)  # little damping: the spring carries the tangential load
    sim.insert_spheres([[R, 0, R], [3 * R, 0, R]], [2 * R, 2 * R], "m", velocity=[[0, 0, 0], [0, 0.0, 0]])
    sim.keep_pair_forces = True  # for pair_tangential_force
    sim.step(300)
    return sim


def pair_tangential_force(sim):
    forces = sim.pair_contact_forces()
    assert len(forces) == 1, "the two spheres must touch"
    f = forces[0]
    return np.array([0.0, f[1], f[2]])  # the normal is x


def test_sliding_contact_keeps_tangential_force_across_forced_rebuild():
    """A forced rebuild (with re-sorting) in the middle of a sliding contact changes nothing: the
    pair's tangential force and the whole state afterwards equal the run without the rebuild."""
    reference = sliding_pair()
    rebuilt = sliding_pair()
    rebuilt.force_rebuild()
    reference.step(50)
    rebuilt.step(50)
    ft = pair_tangential_force(reference)
    assert np.linalg.norm(ft) > 1e-6  # N: the contact carries a real tangential load
    np.testing.assert_allclose(pair_tangential_force(rebuilt), ft, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(rebuilt.particles.position, reference.particles.position)


def test_losing_history_would_be_detected():
    """Control: clearing the pair history at the rebuild changes the tangential force, so the test
    above can fail."""
    reference = sliding_pair()
    broken = sliding_pair()
    broken.force_rebuild()
    broken.state.pair_hist[:] = 0.0
    reference.step(1)
    broken.step(1)
    assert not np.allclose(pair_tangential_force(broken), pair_tangential_force(reference), rtol=1e-3)
