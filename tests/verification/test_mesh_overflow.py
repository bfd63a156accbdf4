"""Mesh meshes finer than the kernel's starting capacities: a particle that tests more candidate
triangles (512) or holds more mesh contacts (6) than the arrays hold makes the engine grow them and
redo that load evaluation for it. The run goes on, the capacity grew, the result is bit for bit that
of a simulation given the larger capacity from the start, and the physics holds."""

import math

import numpy as np
import pytest

from dembody.bodies import RigidBody
from dembody.engine import mesh_contact
from dembody.geometry.bucket import BucketGeometry, bucket_mesh
from dembody.geometry.mesh import TriangleMesh, plate
from dembody.particles.distributions import SizeFixed
from dembody.particles.insertion import RegionBox
from tests.conftest import single_material_sim

G = 9.81


def funnel(facets: int = 40, rim_radius: float = 0.02, height: float = 0.02) -> TriangleMesh:
    """A fan of `facets` thin triangles meeting at the apex (origin): a faceted cone opening upwards."""
    angles = 2.0 * math.pi * np.arange(facets) / facets
    rim = np.c_[rim_radius * np.cos(angles), rim_radius * np.sin(angles), np.full(facets, height)]
    vertices = np.vstack([np.zeros(3), rim])
    triangles = [(0, 1 + k, 1 + (k + 1) % facets) for k in range(facets)]
    return TriangleMesh(vertices, np.array(triangles), name="funnel")


def sphere_on_mesh(mesh: TriangleMesh, radius: float, centre, reserve=None):
    """One sphere resting under gravity on a fixed body carrying `mesh`; `reserve`: (candidates,
    slots) given to the simulation before the first step."""
    body = RigidBody("mesh", [mesh], material="m")
    sim = single_material_sim(dt=1e-5, gravity=(0, 0, -G), friction=0.9, rolling_friction=0.95,
                              restitution=0.5)
    sim.set_bodies([body])
    if reserve is not None:
        sim.reserve_mesh_capacity(*reserve)
    sim.insert_spheres([centre], [2.0 * radius], "m")
    return sim, body


def assert_same_run(a, b):
    """Particle state, loads, mesh slots and body loads of two simulations equal bit for bit."""
    pa, pb = a.particles, b.particles
    n = pa.count
    assert n == pb.count
    for name in ("position", "velocity", "angular_velocity", "force", "torque"):
        np.testing.assert_array_equal(getattr(pa, name)[:n], getattr(pb, name)[:n], err_msg=name)
    for name, arr in a.state.mesh_slots.arrays().items():
        other = b.state.mesh_slots.arrays()[name]
        k = min(arr.shape[1], other.shape[1])
        np.testing.assert_array_equal(arr[:n, :k], other[:n, :k], err_msg=name)
        assert np.all(arr[:n, k:] == (-1 if name == "body" else 0))  # the extra slots stay empty
        assert np.all(other[:n, k:] == (-1 if name == "body" else 0))
    fa, ta = a.body_load_arrays()
    fb, tb = b.body_load_arrays()
    np.testing.assert_array_equal(fa, fb)
    np.testing.assert_array_equal(ta, tb)


def test_large_sphere_on_a_12800_triangle_plate_grows_the_candidates_and_feels_its_weight():
    """A 30 mm sphere on a 0.1 m plate of 80 x 80 x 2 = 12,800 triangles sees more than 512
    triangles in its cells: the candidate capacity doubles until it fits, the run goes on, the loads
    equal those of a simulation reserved that large from the start (bit for bit), and at rest the
    plate carries m g within 0.5 %."""
    fine = plate(0.1, 0.1, (80, 80))
    assert fine.triangle_count == 12800
    r = 0.015
    centre = (0.0003, -0.0002, 0.999 * r)
    grown, body = sphere_on_mesh(fine, r, centre)
    grown.step(1)
    candidates, slots = grown.mesh_capacity
    assert candidates > mesh_contact.MAX_CANDIDATES and slots == mesh_contact.MESH_SLOTS
    reserved, _ = sphere_on_mesh(fine, r, centre, reserve=(candidates, slots))
    reserved.step(1)
    assert reserved.mesh_capacity == (candidates, slots)
    assert_same_run(grown, reserved)
    grown.step(399)
    reserved.step(399)
    assert_same_run(grown, reserved)
    grown.step(15000)
    m = grown.particles.mass[0]
    assert -body.force[2] == pytest.approx(m * G, rel=0.005)
    assert grown.total_wall_contacts() == 1


def test_sphere_in_a_fan_of_40_facets_grows_the_slots_and_rests():
    """A sphere in a funnel of 40 thin triangles meeting at the apex touches all 40 facets (40 face
    contacts > 6 slots): the slots double until they hold them, every contact keeps its history
    (the run equals one with the slots reserved from the start, bit for bit), and the funnel carries
    the sphere's weight within 0.5 %."""
    facets, rim, height, r = 40, 0.02, 0.02, 0.005
    apothem = rim * math.cos(math.pi / facets)
    z_touch = r * math.hypot(apothem, height) / apothem  # centre height touching every facet
    centre = (0.0, 0.0, 0.999 * z_touch)
    grown, body = sphere_on_mesh(funnel(facets, rim, height), r, centre)
    grown.step(1)
    candidates, slots = grown.mesh_capacity
    assert grown.total_wall_contacts() == facets
    assert slots >= facets > mesh_contact.MESH_SLOTS
    assert candidates >= slots * (4 + 6)  # the scratch holds the copy of the old slots
    reserved, _ = sphere_on_mesh(funnel(facets, rim, height), r, centre, reserve=(0, slots))
    reserved.step(1)
    assert_same_run(grown, reserved)
    grown.step(299)
    reserved.step(299)
    assert_same_run(grown, reserved)
    grown.step(10000)
    m = grown.particles.mass[0]
    assert grown.total_wall_contacts() == facets
    assert -body.force[2] == pytest.approx(m * G, rel=0.005)
    np.testing.assert_allclose(body.force[:2], 0.0, atol=1e-6 * m * G)


def test_checkpoint_carries_grown_slots_and_old_six_slot_checkpoints_load():
    """A state with grown slots restores with all of them (the run goes on bit for bit); a
    checkpoint whose slot arrays hold the old 6 slots restores into a fresh simulation too."""
    facets, rim, height, r = 40, 0.02, 0.02, 0.005
    apothem = rim * math.cos(math.pi / facets)
    centre = (0.0, 0.0, 0.999 * r * math.hypot(apothem, height) / apothem)
    sim, _ = sphere_on_mesh(funnel(facets, rim, height), r, centre)
    sim.step(50)
    saved = sim.state_dict()
    assert saved["mesh_slots/body"].shape[1] == sim.mesh_capacity[1] > 6
    sim.step(50)
    restored, _ = sphere_on_mesh(funnel(facets, rim, height), r, centre)
    restored.load_state_dict(saved)
    assert restored.mesh_capacity[1] == saved["mesh_slots/body"].shape[1]
    restored.step(50)
    assert_same_run(sim, restored)
    # An old checkpoint: 6 slots (here the plate case, which holds one contact).
    flat, _ = sphere_on_mesh(plate(0.05, 0.05, (10, 10)), 0.002, (0.001, 0.001, 0.001998))
    flat.step(20)
    old = {k: (v[:, :6].copy() if k.startswith("mesh_slots/") else v) for k, v in flat.state_dict().items()}
    assert old["mesh_slots/body"].shape[1] == 6
    flat.step(20)
    again, _ = sphere_on_mesh(plate(0.05, 0.05, (10, 10)), 0.002, (0.001, 0.001, 0.001998))
    again.load_state_dict(old)
    again.step(20)
    assert_same_run(flat, again)


@pytest.mark.parametrize("diameter, count", [(0.0025, 300), (0.020, 8)])
def test_default_bucket_holds_grains_of_any_size(diameter, count):
    """The default 2,372-triangle bucket with 2.5 mm or 20 mm grains dropped into it: 400 steps
    without error, grains in contact with the bucket, none lost."""
    mesh = bucket_mesh(BucketGeometry())
    assert mesh.triangle_count == 2372
    bucket = RigidBody("bucket", [mesh], material="m")
    sim = single_material_sim(dt=1e-5, gravity=(0, 0, -G), friction=0.5, restitution=0.5)
    sim.set_bodies([bucket])
    region = RegionBox((0.015, -0.05, -0.046 + 0.5 * diameter), (0.07, 0.05, 0.0))
    sim.insert_packed(region, SizeFixed(diameter), "m", count=count,
                      velocity=(0.0, 0.0, -0.5))
    touching = 0
    for _ in range(20):
        sim.step(20)
        touching = max(touching, int(np.count_nonzero(sim.state.mesh_contacts[:count])))
    assert sim.particles.count == count and sim.lost_count == 0
    assert touching > 0  # the grains reached the bucket
    assert np.all(np.isfinite(sim.particles.position[:count]))


@pytest.mark.parametrize("diameter, count", [(0.0025, 300), (0.020, 8)])
def test_fine_bucket_of_20000_triangles_holds_grains_of_any_size(diameter, count):
    """The parametric bucket meshed like a CAD export (3 mm elements, 24 segments per corner arc:
    20,408 triangles) with 2.5 mm or 20 mm grains dropped into it: 400 steps without error, none
    lost, grains in contact; the 20 mm grains need more than the starting 512 candidate triangles
    and 6 slots (finely faceted corners), so the capacities grew."""
    mesh = bucket_mesh(BucketGeometry(element_size_m=0.003, arc_segments=24))
    assert mesh.triangle_count > 20000
    sim = single_material_sim(dt=1e-5, gravity=(0, 0, -G), friction=0.5, restitution=0.5)
    sim.set_bodies([RigidBody("bucket", [mesh], material="m")])
    region = RegionBox((0.015, -0.05, -0.046 + 0.5 * diameter), (0.07, 0.05, 0.0))
    sim.insert_packed(region, SizeFixed(diameter), "m", count=count, velocity=(0.0, 0.0, -0.5))
    touching = 0
    for _ in range(20):
        sim.step(20)
        touching = max(touching, int(np.count_nonzero(sim.state.mesh_contacts[:count])))
    assert sim.particles.count == count and sim.lost_count == 0
    assert touching > 0
    candidates, slots = sim.mesh_capacity
    if diameter > 0.01:
        assert candidates > mesh_contact.MAX_CANDIDATES and slots > mesh_contact.MESH_SLOTS
