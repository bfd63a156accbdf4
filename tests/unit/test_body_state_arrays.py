"""The vectorised body-state door: `Simulation.set_body_states` and the coupling's array path."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from dembody.bodies import MotionLinear, MotionRotation, MotionSinusoid, MotionSuperposition, RigidBody
from dembody.engine.simulation import ContactSettings, Simulation
from dembody.geometry.mesh import box
from dembody.geometry.rotation import matrices_to_quaternions, matrix_to_quaternion, quaternion_to_matrix
from dembody.materials import MaterialTable, preset


def _sim(n_bodies=4):
    table = MaterialTable()
    table.add(preset("steel"), "steel")
    table.add(preset("pvc"), "pvc")
    bodies = [RigidBody(f"b{k}", meshes=[box((0.1, 0.05, 0.02))], reference_point=[0.01 * k, 0.02, -0.03])
              for k in range(n_bodies)]
    return Simulation(table, ContactSettings(), domain=((-2, -2, -2), (2, 2, 2)), bodies=bodies)


def _random_states(n, seed=1):
    rng = np.random.default_rng(seed)
    return (rng.normal(size=(n, 3)), rng.normal(size=(n, 4)), rng.normal(size=(n, 3)), rng.normal(size=(n, 3)))


@pytest.mark.parametrize("at_ref", [False, True])
def test_set_body_states_matches_the_per_body_door(at_ref):
    """Same poses, twists, reference points and world triangles as RigidBody.set_state /
    set_reference_state body by body (to round-off, 1e-14 m)."""
    a, b = _sim(), _sim()
    x, q, v, w = _random_states(4)
    a.set_body_states(x, q, v, w, at_reference_point=at_ref)
    for k, body in enumerate(b.bodies):
        (body.set_reference_state if at_ref else body.set_state)(x[k], q[k], v[k], w[k])
    b.update_meshes()
    for ba, bb in zip(a.bodies, b.bodies):
        for attr in ("position", "quaternion", "velocity", "angular_velocity"):
            assert np.allclose(getattr(ba, attr), getattr(bb, attr), rtol=0, atol=1e-14), attr
        assert np.allclose(ba.reference_point_world(), bb.reference_point_world(), atol=1e-14)
    assert np.allclose(a.meshes.tri_world, b.meshes.tri_world, rtol=0, atol=1e-14)
    assert np.allclose(a.meshes.body_arrays, b.meshes.body_arrays, rtol=0, atol=1e-14)
    k = 2
    expected = a.bodies[k].meshes[0].vertices[a.bodies[k].meshes[0].triangles] @ quaternion_to_matrix(q[k]).T
    assert np.allclose(a.meshes.tri_world[a.meshes.body_rows[k]], expected + a.bodies[k].position, atol=1e-14)


def test_set_body_states_subset_keeps_the_others():
    s = _sim()
    before = s.meshes.tri_world.copy()
    x, q, v, w = _random_states(2, seed=3)
    s.set_body_states(x, q, v, w, indices=[3, 1])
    assert np.allclose(s.bodies[3].position, x[0]) and np.allclose(s.bodies[1].position, x[1])
    for k in (0, 2):
        assert np.array_equal(s.meshes.tri_world[s.meshes.body_rows[k]], before[s.meshes.body_rows[k]])
        assert np.array_equal(s.bodies[k].position, np.zeros(3))


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(indices=[0, 0, 1, 2]), "distinct rows 0 ... 3"),
    (dict(indices=[0, 1, 2, 7]), "distinct rows 0 ... 3"),
])
def test_set_body_states_bad_indices(kwargs, fragment):
    x, q, v, w = _random_states(4)
    with pytest.raises(ValueError, match=fragment):
        _sim().set_body_states(x, q, v, w, **kwargs)


def test_set_body_states_bad_arrays():
    s = _sim()
    x, q, v, w = _random_states(4)
    with pytest.raises(ValueError, match=r"positions has shape \(3, 3\); allowed: \(4, 3\)"):
        s.set_body_states(x[:3], q, v, w)
    q0 = q.copy()
    q0[2] = 0.0
    with pytest.raises(ValueError, match="quaternion of body 2 is zero"):
        s.set_body_states(x, q0, v, w)
    x[1, 1] = np.nan
    with pytest.raises(ValueError, match="positions holds non-finite values"):
        s.set_body_states(x, q, v, w)


def test_coupled_elevator_array_path_equals_dict_path():
    """89 bucket bodies on MachineBucketBelt with PVC spheres in ten buckets: the array path
    (body_state_arrays / set_body_states / apply_load_arrays) and the dict path give the same
    particles, bucket angles and body loads (to round-off) over 150 steps with bucket contacts."""
    from dembody.elevator.coupled_belt import belt_simulation

    warnings.simplefilter("ignore")
    runs = []
    for arrays in (True, False):
        cs, machine = belt_simulation(loaded_buckets=range(10, 14), use_arrays=arrays)
        assert cs.use_arrays == arrays
        cs.step(150)
        runs.append((cs.sim.particles.position.copy(), machine.theta.copy(), cs.sim.take_mean_body_loads(),
                     cs.sim.meshes.tri_world.copy()))
    (xa, ta, fa, tra), (xd, td, fd, trd) = runs
    assert np.abs(fa[10:14, :3]).max() > 1e-3          # the spheres pushed their buckets (mean force, N)
    assert np.allclose(xa, xd, rtol=0, atol=1e-12)
    assert np.allclose(ta, td, rtol=0, atol=1e-15)
    assert np.allclose(fa, fd, rtol=1e-9, atol=1e-12)
    assert np.allclose(tra, trd, rtol=0, atol=1e-13)


def _plate_sim(moving: bool):
    from dembody.bodies import MotionLinear
    from dembody.geometry.mesh import plate

    table = MaterialTable()
    table.add(preset("steel"), "steel")
    table.add(preset("pvc"), "pvc")
    motion = MotionLinear(velocity=(0.05, 0.0, 0.0)) if moving else None
    body = RigidBody("floor", meshes=[plate(1.0, 1.0, (60, 60))], motion=motion)
    sim = Simulation(table, ContactSettings(), domain=((-1, -1, -0.5), (1, 1, 1)), bodies=[body])
    sim.insert_spheres([[-0.40, -0.40, 0.0045], [-0.39, -0.40, 0.0049], [-0.40, -0.39, 0.006]],
                       [0.01, 0.01, 0.012], "pvc", velocity=[[0.0, 0.0, -0.2], [3.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    return sim


@pytest.mark.parametrize("moving", [False, True])
def test_subset_triangle_grid_gives_the_full_grid_contacts(moving, monkeypatch):
    """Particles in one corner of a 7,200-triangle plate: the grid of only the triangles near them
    gives the same particle motion and body load as the full grid (to round-off), also when a
    particle rolls away and forces a rebuild of the subset grid."""
    import dembody.engine.body_meshes as simmod

    runs, builds = [], []
    real_bin = simmod.mesh_contact.bin_triangles

    def counting_bin(*args):
        builds[-1] += 1
        return real_bin(*args)

    monkeypatch.setattr(simmod.mesh_contact, "bin_triangles", counting_bin)
    for fraction in (0.5, 0.0):
        monkeypatch.setattr(simmod, "SUBSET_GRID_FRACTION", fraction)
        builds.append(0)
        sim = _plate_sim(moving)
        sim.step(400)
        used_subset = sim.meshes.grid_box is not None
        order = np.argsort(sim.particles.ids)
        runs.append((sim.particles.position[order].copy(), sim.take_mean_body_loads()[0], used_subset,
                     len(sim.meshes.grid[4])))
    (xa, fa, sub_a, items_a), (xb, fb, sub_b, items_b) = runs
    assert sub_a and not sub_b and items_a < items_b / 10
    assert np.allclose(xa, xb, rtol=0, atol=1e-12)
    assert np.allclose(fa, fb, rtol=1e-9, atol=1e-12)
    assert fa[2] < -1e-4                             # mean load: the spheres press on the plate
    assert xa[1, 0] > -0.39 + 0.03    # the fast sphere left the first box (margin 0.024 m): a rebuild
    if not moving:                    # static plate: the full grid is built once, the subset grid again
        assert builds[1] == 1 and builds[0] > 1


def test_matrices_to_quaternions_matches_the_single_conversion():
    """The vectorised conversion gives `matrix_to_quaternion`'s unit quaternion with w >= 0 (1e-15),
    also next to half turns, where the trace formula is ill-conditioned and another is used."""
    rng = np.random.default_rng(7)
    q = rng.normal(size=(500, 4))
    axes = np.eye(3).tolist() + [[1.0, 1.0, 0.0], [0.0, -1.0, 1.0]]
    half_turns = [np.r_[1e-9, np.asarray(a) / np.linalg.norm(a)] for a in axes]   # angle pi - 2e-9 rad
    mats = np.array([quaternion_to_matrix(x) for x in list(q) + half_turns + [[1.0, 0.0, 0.0, 0.0]]])
    got = matrices_to_quaternions(mats)
    want = np.array([matrix_to_quaternion(m) for m in mats])
    np.testing.assert_allclose(got, want, atol=1e-15)
    assert np.all(got[:, 0] >= 0.0)


def test_engine_motion_path_equals_each_bodys_apply_motion():
    """`Simulation.apply_motions` (all prescribed motions at once, through `set_body_states`) puts
    every body and its triangles where `RigidBody.apply_motion` does, body by body (1e-15)."""
    def sim():
        table = MaterialTable()
        table.add(preset("steel"), "steel")
        table.add(preset("pvc"), "pvc")
        bodies = [RigidBody("turning", meshes=[box((0.1, 0.05, 0.02))], reference_point=[0.01, 0.02, -0.03],
                            motion=MotionRotation((0.2, 1.0, 0.3), (0.05, 0.0, 0.1), 12.0)),
                  RigidBody("shaking", meshes=[box((0.05, 0.05, 0.02))],
                            motion=MotionSinusoid((0.002, 0.0, 0.001), 4.0, 0.3)),
                  RigidBody("free", meshes=[box((0.04, 0.04, 0.04))]),
                  RigidBody("both", meshes=[box((0.03, 0.06, 0.02))],
                            motion=MotionSuperposition([MotionRotation((0, 0, 1), (0, 0, 0), 3.0),
                                                        MotionLinear((0.1, 0.0, 0.0), start=0.01)]))]
        return Simulation(table, ContactSettings(), domain=((-2, -2, -2), (2, 2, 2)), bodies=bodies)
    a, b = sim(), sim()
    a.bodies[2].set_state([0.3, 0.1, 0.0], [0.9, 0.1, 0.0, 0.4], [0.0, 0.2, 0.0], [1.0, 0.0, 0.0])
    b.bodies[2].set_state([0.3, 0.1, 0.0], [0.9, 0.1, 0.0, 0.4], [0.0, 0.2, 0.0], [1.0, 0.0, 0.0])
    a.time = b.time = 0.137
    a.apply_motions()
    for body in b.bodies:
        body.apply_motion(b.time)
    b.update_meshes()
    for ba, bb in zip(a.bodies, b.bodies):
        for name in ("position", "quaternion", "velocity", "angular_velocity"):
            np.testing.assert_allclose(getattr(ba, name), getattr(bb, name), atol=1e-15, err_msg=f"{ba.name} {name}")
    assert np.linalg.norm(a.bodies[0].angular_velocity) == pytest.approx(12.0)   # the motion did act
    np.testing.assert_allclose(a.meshes.tri_world, b.meshes.tri_world, atol=1e-15)


def test_motion_with_non_finite_transform_is_refused_with_the_body_named():
    """A motion whose transform is not finite (a user's MotionFunction) stops the step with an
    error naming the time and the body, instead of moving a mesh to NaN."""
    from dembody.bodies import MotionFunction
    sim = _sim(2)
    sim.bodies[1].motion = MotionFunction(lambda t: (np.eye(3), [np.nan, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]))
    with pytest.raises(ValueError, match=r"non-finite body states for the bodies \['b1'\]"):
        sim.apply_motions()
