"""A wall with a surface velocity (a conveyor belt; the elevator's belt band in the boot).

A sphere set down at rest on a surface moving at u slides: Coulomb friction mu m g accelerates its
centre (a = mu g) and spins it up (alpha = 5 mu g / (2 R)) until the contact point moves with the
surface. The slip u - v - omega R closes at the rate mu g (1 + 5/2), so it ends at
t_s = 2 u / (7 mu g) with the centre at v = 2 u / 7 and omega R = 5 u / 7 (rolling with slipping,
the textbook bowling-ball result), after which it rolls at the belt speed of its contact point.
"""

import math

import numpy as np
import pytest

from dembody.engine.simulation import ContactSettings
from dembody.engine.walls import WallCylinder, WallMotion, WallPlane, WallRectangle, build_wall_arrays
from tests.conftest import single_material_sim

G, MU, R, U = 9.81, 0.3, 0.002, 0.5


def _run(wall, duration=0.12, dt=2e-6):
    sim = single_material_sim(walls=[wall], dt=dt, gravity=(0.0, 0.0, -G),
                              contact=ContactSettings(rolling="none"), friction=MU)
    sim.insert_spheres([[0, 0, R * (1 - 1e-4)]], [2 * R], "m")
    times, v, w = [], [], []
    for _ in range(int(duration / dt) // 200):
        sim.step(200)
        times.append(sim.time)
        v.append(sim.particles.velocity[0, 0])
        w.append(sim.particles.angular_velocity[0, 1])
    return np.array(times), np.array(v), np.array(w), sim


@pytest.mark.parametrize("kind", ["plane", "rectangle"])
def test_sphere_on_a_belt_reaches_two_sevenths(kind):
    """Centre speed 2u/7 and contact point at u after t_s = 2u / (7 mu g) (module doc); before t_s the
    centre accelerates at mu g. Tolerance 2 %: the spring-dashpot tangential law creeps at the start."""
    motion = WallMotion(surface_velocity=(U, 0.0, 0.0))
    wall = (WallPlane((0, 0, 0), (0, 0, 1), "m", motion=motion) if kind == "plane" else
            WallRectangle((0, 0, 0), (0, 0, 1), (1, 0, 0), 0.2, 0.2, "m", motion=motion))
    t, v, w, sim = _run(wall)
    t_slip = 2 * U / (7 * MU * G)
    early = (t > 0.2 * t_slip) & (t < 0.8 * t_slip)
    slope = np.polyfit(t[early], v[early], 1)[0]
    assert slope == pytest.approx(MU * G, rel=0.02)
    late = t > 1.3 * t_slip
    assert v[late][-1] == pytest.approx(2 * U / 7, rel=0.02)
    # contact point velocity v - omega_y R (a spin about -y moves the bottom point along +x)
    assert v[late][-1] - w[late][-1] * R == pytest.approx(U, rel=0.02)
    # the wall stays where it is
    assert sim.walls.geometry[0, 0:3] == pytest.approx([0.0, 0.0, 0.0], abs=0.0)
    assert sim.particles.position[0, 2] == pytest.approx(R, rel=1e-3)


def test_surface_velocity_must_lie_in_the_plane_and_only_on_flat_walls():
    with pytest.raises(ValueError, match="surface_velocity.*along the normal"):
        build_wall_arrays([WallPlane((0, 0, 0), (0, 0, 1), "m", motion=WallMotion(surface_velocity=(1.0, 0, 0.1)))],
                          lambda name: 0)
    with pytest.raises(ValueError, match="surface_velocity.*WallCylinder"):
        build_wall_arrays([WallCylinder((0, 0, 0), (0, 1, 0), 0.1, "m", motion=WallMotion(surface_velocity=(1.0, 0, 0)))],
                          lambda name: 0)
    ok = build_wall_arrays([WallPlane((0, 0, 0), (0, 0, 1), "m", motion=WallMotion(surface_velocity=(0, math.pi, 0)))],
                           lambda name: 0)
    assert ok.motion[0, 0:3].tolist() == [0.0, math.pi, 0.0]
    assert ok.translating().tolist() == [0]


def test_sphere_on_a_conveyor_mesh_reaches_two_sevenths():
    """The same closed form on a static mesh body whose triangles carry a surface velocity u along x
    (`TriangleMesh.surface_velocity`, case key `surface_velocity` of a 'triangles' mesh: the belt band
    of a clothoid boot): centre speed 2u/7, contact point at u, within 2 %; the mesh stays in place."""
    from dembody.io.build import build_simulation
    from dembody.io.case import parse_case

    plate = {"type": "triangles", "name": "belt", "vertices": [[-0.1, -0.1, 0], [0.1, -0.1, 0], [0.1, 0.1, 0],
                                                              [-0.1, 0.1, 0]],
             "triangles": [[0, 1, 2], [0, 2, 3]], "surface_velocity": [[U, 0, 0], [U, 0, 0]]}
    case = parse_case({
        "domain": {"min": (-1, -1, -1), "max": (1, 1, 1)}, "gravity": (0.0, 0.0, -G),
        "materials": {"m": {"preset": "pvc", "friction": MU}},
        "contact": ContactSettings(rolling="none").model_dump(),
        "bodies": [{"name": "band", "material": "m", "meshes": [plate]}],
        "time": {"step": 2e-6, "end": 1.0}}, "conveyor mesh test")
    sim = build_simulation(case)
    sim.insert_spheres([[0.01, -0.03, R * (1 - 1e-4)]], [2 * R], "m")
    dt, t_slip = 2e-6, 2 * U / (7 * MU * G)
    sim.step(int(1.3 * t_slip / dt) + 1000)
    v, w = sim.particles.velocity[0, 0], sim.particles.angular_velocity[0, 1]
    assert v == pytest.approx(2 * U / 7, rel=0.02)
    assert v - w * R == pytest.approx(U, rel=0.02)
    assert sim.particles.position[0, 2] == pytest.approx(R, rel=1e-3)
    assert np.allclose(sim.meshes.tri_world[:, :, 2], 0.0)


def test_conveyor_mesh_surface_velocity_needs_one_vector_per_triangle():
    from dembody.geometry.mesh import TriangleMesh
    with pytest.raises(ValueError, match=r"surface_velocity has shape \(1, 3\).*shape \(2, 3\)"):
        TriangleMesh(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.0]]), np.array([[0, 1, 2], [0, 2, 3]]),
                     "belt", surface_velocity=np.zeros((1, 3)))
