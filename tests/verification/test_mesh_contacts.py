"""Particle-triangle contacts on rigid bodies: forces, no double counting, loads on the body about its
moving reference point, moving meshes."""

import math

import numpy as np
import pytest

from dembody.bodies import MotionLinear, MotionRotation, RigidBody
from dembody.engine.simulation import ContactSettings
from dembody.engine.walls import WallPlane
from dembody.geometry.mesh import plate
from dembody.geometry.rotation import axis_angle_matrix, matrix_to_quaternion
from tests.conftest import single_material_sim

R = 0.002
G = 9.81


def sphere_on_tilted_floor(tilt_deg, local_xy, steps=30000):
    tilt = math.radians(tilt_deg)
    rot = axis_angle_matrix((0, 1, 0), tilt)
    floor = RigidBody("floor", [plate(0.05, 0.05, (10, 10))], material="m", quaternion=matrix_to_quaternion(rot),
                      reference_point=(0.01, -0.004, 0.0))
    # Friction and rolling resistance high enough that the sphere rests on the incline.
    sim = single_material_sim(dt=1e-5, gravity=(0, 0, -G), friction=0.9, rolling_friction=0.95, restitution=0.5)
    sim.set_bodies([floor])
    sim.insert_spheres([rot @ np.array([local_xy[0], local_xy[1], 0.999 * R])], [2 * R], "m")
    sim.step(steps)
    return sim, floor, rot @ np.array([0.0, 0.0, 1.0])


@pytest.mark.parametrize("feature, local_xy", [("face", (0.0013, 0.0004)), ("edge", (0.0, 0.0007)),
                                               ("vertex", (0.0, 0.0))])
def test_sphere_on_tilted_triangulated_floor_feels_one_plane(feature, local_xy):
    """On a floor of 200 triangles tilted 20 deg, a resting sphere on a face, an edge or a vertex of the
    triangulation gets the normal force m g cos(tilt) within 0.5 % from exactly one contact. The
    body's torque about its reference point is the moment of the contact force at the contact point
    plus the reaction of the rolling-resistance couple (angular momentum: what the sphere receives,
    the floor gives back), which equals r x F with r from the reference point to the sphere's CENTRE
    minus the sphere's net torque, to round-off; the sphere rests, so its net torque is negligible and
    the floor carries the weight along the vertical through the sphere's centre."""
    sim, floor, normal = sphere_on_tilted_floor(20.0, local_xy)
    m = sim.particles.mass[0]
    assert sim.total_wall_contacts() == 1
    f = floor.force
    assert -f @ normal == pytest.approx(m * G * math.cos(math.radians(20.0)), rel=0.005)
    assert np.linalg.norm(f) == pytest.approx(m * G, rel=0.005)  # it rests: the floor carries its weight
    centre, net_torque = sim.particles.position[0], sim.particles.torque[0]
    expected_torque = np.cross(centre - floor.reference_point_world(), f)
    np.testing.assert_allclose(floor.torque, expected_torque - net_torque, rtol=1e-9, atol=1e-15)
    assert np.linalg.norm(net_torque) < 1e-3 * np.linalg.norm(expected_torque)  # at rest
    assert np.linalg.norm(expected_torque) > 1e-7  # the reference point is off the contact line


def test_drop_on_mesh_plate_rebounds_like_analytic_plane():
    """Rebound ratio on a triangulated plate equals the analytic plane's and e = 0.5 within 2 %."""
    ratios = []
    for use_mesh in (False, True):
        walls = [] if use_mesh else [WallPlane((0, 0, 0), (0, 0, 1), "m")]
        sim = single_material_sim(walls=walls, dt=2e-7, restitution=0.5)
        if use_mesh:
            sim.set_bodies([RigidBody("plate", [plate(0.02, 0.02, (4, 4))], material="m")])
        # Drop onto a shared vertex of the triangulation (the hardest spot).
        sim.insert_spheres([[0.0, 0.0, R + 1e-5]], [2 * R], "m", velocity=[[0, 0, -1.0]])
        sim.step(6000)
        ratios.append(sim.particles.velocity[0, 2] / 1.0)
    assert ratios[1] == pytest.approx(ratios[0], rel=1e-6)
    assert ratios[1] == pytest.approx(0.5, rel=0.02)


def test_sphere_dragged_to_plate_speed_in_friction_time():
    """A sphere set on a plate moving at 0.1 m/s slides with a = mu g until it moves with the plate:
    t = v / (mu g) within 3 % (rolling resistance above mu keeps it from rolling)."""
    mu, speed = 0.3, 0.1
    belt = RigidBody("belt", [plate(0.4, 0.05, (40, 5))], material="m", motion=MotionLinear((speed, 0.0, 0.0)))
    sim = single_material_sim(dt=1e-5, gravity=(0, 0, -G), friction=mu, rolling_friction=0.6, restitution=0.5)
    sim.set_bodies([belt])
    sim.insert_spheres([[-0.1, 0.0, R - 1e-6]], [2 * R], "m")
    times, speeds = [], []
    for _ in range(60):
        sim.step(100)
        times.append(sim.time)
        speeds.append(sim.particles.velocity[0, 0])
    speeds = np.array(speeds)
    t_catch = times[int(np.argmax(speeds >= 0.99 * speed))]
    assert t_catch == pytest.approx(0.99 * speed / (mu * G), rel=0.03)
    assert speeds[-1] == pytest.approx(speed, rel=1e-3)


def test_rolling_over_triangle_edges_keeps_tangential_force():
    """A sphere rolling without slip down a finely triangulated incline (1 mm squares, no rolling
    resistance) crosses several triangles; static friction (2/7) m g sin(theta) is carried by the
    tangential spring throughout (within 2 % at every step) and the sphere accelerates at
    (5/7) g sin(theta) (within 1 %) without slipping - the history follows the contact from triangle
    to triangle."""
    tilt = math.radians(12.0)
    rot = axis_angle_matrix((0, 1, 0), tilt)
    floor = RigidBody("floor", [plate(0.05, 0.01, (50, 10))], material="m", quaternion=matrix_to_quaternion(rot))
    sim = single_material_sim(dt=1e-5, gravity=(0, 0, -G), friction=0.5, rolling_friction=0.0, restitution=0.9,
                              contact=ContactSettings(rolling="none"))
    sim.set_bodies([floor])
    down = rot @ np.array([1.0, 0, 0])
    normal = rot @ np.array([0, 0, 1.0])
    sim.insert_spheres([rot @ np.array([-0.015, 0.0005, 0.9999 * R])], [2 * R], "m")
    sim.step(3000)  # the lightly damped start-up oscillation of the contact dies out
    m = sim.particles.mass[0]
    friction, times, speeds, positions, slips = [], [], [], [], []
    for _ in range(7000):
        sim.step(1)
        p = sim.particles
        slips.append(np.linalg.norm(p.velocity[0] + np.cross(p.angular_velocity[0], -R * normal)))
        f = floor.force
        friction.append(np.linalg.norm(f - (f @ normal) * normal))
        times.append(sim.time)
        speeds.append(sim.particles.velocity[0] @ down)
        positions.append(sim.particles.position[0] @ down)
    assert abs(positions[-1] - positions[0]) > 3 * 0.001  # crossed at least three 1 mm squares
    np.testing.assert_allclose(friction, 2.0 / 7.0 * m * G * math.sin(tilt), rtol=0.02)
    # The contact sticks: slip below 0.2 % of the rolling speed. Losing the history at each triangle
    # (checked by hand by disabling the slot matching) lets damping carry the friction instead, with a
    # steady slip of about 2 mm/s.
    assert max(slips) < 2e-4
    slope = np.polyfit(times, speeds, 1)[0]
    assert slope == pytest.approx(5.0 / 7.0 * G * math.sin(tilt), rel=0.01)


def test_torque_about_reference_point_that_rotates_with_paddle():
    """A paddle turning about z carries its reference point along; after a quarter turn the torque is
    r x F about the point's current position, not its initial one (plus the reaction of the sphere's
    rolling-resistance couple, which the spinning paddle's contact starts at once)."""
    omega = math.pi / 2 / 0.1  # quarter turn in 0.1 s
    paddle_mesh = plate(0.06, 0.04, (6, 4)).transformed(axis_angle_matrix((1, 0, 0), math.pi / 2))  # in x-z
    paddle = RigidBody("paddle", [paddle_mesh], material="m", position=(0.05, 0.0, 0.0), reference_point=(0.02, 0, 0.01),
                       motion=MotionRotation(axis=(0, 0, 1), point=(0, 0, 0), angular_speed=omega))
    sim = single_material_sim(dt=1e-4)
    sim.set_bodies([paddle])
    sim.step(1000)  # 0.1 s: the paddle now lies along y at x = 0, normal -x... (rotated by 90 deg)
    ref_now = paddle.reference_point_world()
    np.testing.assert_allclose(ref_now, [0.0, 0.07, 0.01], atol=1e-9)
    # A sphere ahead of the turning paddle at y = 0.05 (zero gravity, initial overlap 1e-5 m).
    sim.insert_spheres([[-(R - 1e-5), 0.05, 0.0]], [2 * R], "m")
    sim.prepare()
    f = paddle.force
    assert f[0] > 0 and np.linalg.norm(f) > 1e-4
    contact_point = np.array([-0.5e-5, 0.05, 0.0])
    p = sim.particles
    rolling = p.torque[0] - np.cross(contact_point - p.position[0], p.force[0])  # the couple on the sphere
    assert np.linalg.norm(rolling) > 0.0
    np.testing.assert_allclose(paddle.torque, np.cross(contact_point - ref_now, f) - rolling, rtol=1e-6, atol=1e-12)
    ref_initial = np.array([0.07, 0.0, 0.01])
    assert not np.allclose(paddle.torque, np.cross(contact_point - ref_initial, f), rtol=1e-3)
