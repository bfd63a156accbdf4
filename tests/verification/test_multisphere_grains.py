"""Multisphere grains in the engine (issue 20; dembody/engine/clumps.py): the balances a rigid-body
contact must keep exactly, the equivalence of a grain landing on one member with a sphere of the
grain's mass, whole-grain deletion and exact checkpoints."""

import numpy as np
import pytest

from dembody.engine.simulation import DeletionRegion, Simulation
from dembody.engine.walls import WallPlane
from dembody.materials import MaterialTable, preset
from dembody.particles.insertion import RegionBox
from dembody.particles.multisphere import WHEAT, Template, mass_properties
from dembody.physics.rigid_body import RigidBodies

BOX = ((-0.05, -0.05, -0.05), (0.05, 0.05, 0.05))


def _table(**changes) -> MaterialTable:
    t = MaterialTable()
    t.add(preset("wheat", **changes), "wheat")
    t.add(preset("steel"), "steel")
    return t


def _colliding_pair(friction: float) -> Simulation:
    """Two WHEAT grains in free space, turned against each other, spinning and flying head on with an
    offset (several member contacts, a glancing blow)."""
    sim = Simulation(_table(friction=friction, rolling_friction=0.0), dt=1e-6, gravity=(0, 0, 0), domain=BOX)
    sim.insert_clumps(WHEAT, [[-0.0045, 0.0, 0.0], [0.0045, 0.0012, 0.0006]], "wheat",
                      quaternions=[[1, 0, 0, 0], [np.cos(0.4), 0.0, 0.0, np.sin(0.4)]],
                      velocity=[[1.0, 0.0, 0.0], [-1.0, 0.2, 0.0]], angular_velocity=[[0, 0, 5.0], [3.0, 0, 0]])
    return sim


@pytest.mark.parametrize("friction", [0.0, 0.5])
def test_two_grains_colliding_keep_momentum_and_frictionless_angular_momentum(friction):
    """Pair forces are equal and opposite, so the grains' total momentum is kept to round-off (1e-12 of
    M |v|) with or without friction. Without friction every force is central on its member pair and
    the lever arms of the two members differ by the normal only: the total angular momentum about the
    origin (orbital + spin) is kept to round-off too (1e-9 of its value). Kinetic energy falls (a
    damped contact; wheat e = 0.5) but never rises."""
    sim = _colliding_pair(friction)
    c = sim.state.clumps
    p0, l0, e0 = c.momentum(), c.total_angular_momentum(), c.kinetic_energy()
    contacts = 0
    for _ in range(30):
        sim.step(200)
        contacts = max(contacts, sim.pair_contact_count())
    assert contacts >= 1
    scale = c.mass[0] * 1.0
    assert np.abs(c.momentum() - p0).max() < 1e-12 * scale
    assert c.kinetic_energy() < e0
    if friction == 0.0:
        assert np.abs(c.total_angular_momentum() - l0).max() < 1e-9 * np.linalg.norm(l0)
    assert np.all(c.velocity[0] != c.velocity[1])   # they did collide and separate


def test_members_of_one_grain_are_never_neighbours():
    """The Verlet list of two grains far apart is empty although each grain's five members overlap."""
    sim = Simulation(_table(), dt=1e-6, gravity=(0, 0, 0), domain=BOX)
    sim.insert_clumps(WHEAT, [[-0.02, 0, 0], [0.02, 0, 0]], "wheat")
    sim.prepare()
    assert len(sim.state.partners) == 0 and sim.pair_contact_count() == 0


def test_a_free_grain_turns_as_the_rigid_body_integrator_says():
    """Torque-free: the grain in the engine (members and all) follows `RigidBodies` with the same
    mass properties to 1e-12 in position and orientation over 2,000 steps, and keeps |L| exactly."""
    sim = Simulation(_table(), dt=2e-5, gravity=(0, 0, 0), domain=BOX)
    w0 = [40.0, 25.0, -60.0]
    sim.insert_clumps(WHEAT, [[0.0, 0.0, 0.0]], "wheat", velocity=[0.1, 0.0, 0.0], angular_velocity=w0)
    c = sim.state.clumps
    ref = RigidBodies(c.mass.copy(), c.inertia.copy(), c.position.copy(), c.quaternion.copy(), c.velocity.copy(),
                      w0)
    l0 = np.linalg.norm(c.angular_momentum)
    for _ in range(2000):
        sim.step()
        ref.step(2e-5, np.zeros((1, 3)), np.zeros((1, 3)))
    assert np.abs(c.position - ref.position).max() < 1e-12
    assert min(np.abs(c.quaternion - ref.quaternion).max(), np.abs(c.quaternion + ref.quaternion).max()) < 1e-12
    assert np.linalg.norm(c.angular_momentum) == pytest.approx(l0, rel=1e-13)
    # the members stay where the template puts them
    props = mass_properties(WHEAT, sim.materials.materials[0].density)
    p = sim.particles
    d = np.linalg.norm(p.position[:, None] - p.position[None], axis=2)
    ref_d = np.linalg.norm(WHEAT.offsets[:, None] - WHEAT.offsets[None], axis=2)
    order = np.argsort(p.clump_offset @ np.array([1.0, 0.0, 0.0]))   # members along the least-inertia axis
    assert np.abs(d[np.ix_(order, order)] - ref_d).max() < 1e-12
    assert c.mass[0] == pytest.approx(props.mass, rel=1e-12)


# Two touching spheres: mass properties exact (`multisphere._exact`), the axis exactly a principal one.
DUMBBELL = Template(np.array([[-1.2e-3, 0.0, 0.0], [1.2e-3, 0.0, 0.0]]), np.array([1.2e-3, 1.2e-3]), "dumbbell")


def test_a_grain_landing_on_end_rebounds_as_a_sphere_of_the_grain_mass():
    """A grain of two touching 1.2 mm spheres standing on its axis falls onto a steel floor and
    touches it with its lower member only. The contact law takes the grain's mass (the LIGGGHTS
    multisphere convention), so the grain's centre moves exactly as a single sphere of radius
    1.2 mm and the grain's mass: the rebound velocity agrees to 1e-9 over the contact (about 60
    steps); an end-on grain has no lever arm, so it does not turn. (The QMC mass properties of
    overlapping members such as WHEAT put the centre of mass within about 1e-4 of the grain's length
    of the exact one: such a grain would tip slightly.)"""
    def floor_sim():
        return Simulation(_table(), dt=2e-6, gravity=(0, 0, -9.81), domain=BOX,
                          walls=[WallPlane(point=(0, 0, 0), normal=(0, 0, 1), material="steel")])
    grain = floor_sim()
    half_turn = np.sqrt(0.5)
    gap = 1e-4
    grain.insert_clumps(DUMBBELL, [[0.0, 0.0, 2.4e-3 + gap]], "wheat",
                        quaternions=[[half_turn, 0.0, -half_turn, 0.0]], velocity=[0.0, 0.0, -0.5])
    c = grain.state.clumps
    assert mass_properties(DUMBBELL, 1000.0).method == "exact"
    sphere = floor_sim()
    sphere.insert_spheres([[0.0, 0.0, 1.2e-3 + gap]], [2.4e-3], "wheat", velocity=[[0.0, 0.0, -0.5]])
    ps = sphere.particles
    ps.mass[:] = c.mass[0]
    ps.contact_mass[:] = c.mass[0]
    ps.inertia[:] = 0.4 * c.mass[0] * 1.2e-3 ** 2
    for _ in range(200):
        grain.step(5)
        sphere.step(5)
    assert ps.velocity[0, 2] > 0.1                      # it has rebounded and left the floor
    assert c.velocity[0, 2] == pytest.approx(ps.velocity[0, 2], rel=1e-9)
    assert c.position[0, 2] - 1.2e-3 == pytest.approx(ps.position[0, 2], abs=1e-12)
    assert np.abs(c.angular_velocity()).max() < 1e-9


def _settling_bed(count: int = 40) -> Simulation:
    sim = Simulation(_table(), dt=2e-6, gravity=(0, 0, -9.81), domain=((-0.02, -0.02, -0.01), (0.02, 0.02, 0.1)),
                     walls=[WallPlane(point=(0, 0, 0), normal=(0, 0, 1), material="steel")])
    sim.insert_packed_clumps(RegionBox((-0.012, -0.012, 0.001), (0.012, 0.012, 0.06)), WHEAT, "wheat", count, seed=3)
    return sim


def test_a_checkpoint_of_settling_grains_resumes_bit_for_bit():
    """40 grains falling into a heap: state_dict after 300 steps, 300 more; a new simulation restored
    from it gives the same members, grains and loads bit for bit."""
    a = _settling_bed()
    a.step(300)
    saved = a.state_dict()
    a.step(300)
    b = _settling_bed()
    b.load_state_dict(saved)
    b.step(300)
    assert np.array_equal(a.particles.position, b.particles.position)
    assert np.array_equal(a.state.clumps.quaternion, b.state.clumps.quaternion)
    assert np.array_equal(a.state.clumps.angular_momentum, b.state.clumps.angular_momentum)


def test_grains_leave_a_deletion_region_whole_and_their_mass_is_counted():
    """Grains falling through a deletion region below the floor's opening are removed grain by grain
    (decided at the centre of mass): the removed mass is a whole number of grain masses and equals
    the mass gone from the members; no member of a removed grain stays behind."""
    sim = Simulation(_table(), dt=2e-6, gravity=(0, 0, -9.81), domain=((-0.03, -0.03, -0.05), (0.03, 0.03, 0.05)),
                     deletion_regions=[DeletionRegion(RegionBox((-0.03, -0.03, -0.05), (0.03, 0.03, -0.002)))])
    sim.insert_packed_clumps(RegionBox((-0.012, -0.012, 0.0), (0.012, 0.012, 0.03)), WHEAT, "wheat", 20, seed=5,
                             velocity=(0.0, 0.0, -1.0))
    c = sim.state.clumps
    m_grain = float(c.mass[0])
    m0 = float(sim.particles.mass.sum())
    assert m0 == pytest.approx(20 * m_grain, rel=1e-12)
    sim.step(6000)
    region = sim.deletion_regions[0]
    removed = round(region.deleted_mass / m_grain)
    assert removed >= 1
    assert region.deleted_mass == pytest.approx(removed * m_grain, rel=1e-9)
    assert float(sim.particles.mass.sum()) == pytest.approx(m0 - region.deleted_mass, rel=1e-12)
    assert c.count == 20 - removed and len(sim.particles.radius) == WHEAT.count * c.count
    assert set(np.unique(sim.particles.clump)) == set(c.ids.tolist())
