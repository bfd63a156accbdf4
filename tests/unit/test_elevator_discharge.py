"""Discharge at the head (issue 24): destinations, pole height (Eq. 8-9), free flight, discharge
angles, the head housing's checks, bad input."""

import math

import numpy as np
import pytest

from dembody.elevator import discharge as dg
from dembody.elevator.bucket_belt import MachineBucketBelt


def test_destinations_are_counted_once_each_with_their_mass_fractions():
    dest = ["chute", "chute", "return strand", "carried over", "in flight"]
    m = [1.0, 2.0, 3.0, 0.5, 0.5]
    c = dg.count_destinations(dest, m)
    assert c["chute"] == {"mass_kg": 3.0, "count": 2, "fraction": pytest.approx(3.0 / 7.0)}
    assert sum(v["count"] for v in c.values()) == 5
    assert sum(v["fraction"] for v in c.values()) == pytest.approx(1.0, abs=1e-15)
    with pytest.raises(ValueError, match=r"\['roof'\] are not known"):
        dg.count_destinations(["roof"], [1.0])


def test_head_housing_sorts_removed_grains_to_their_destination():
    """At the legs' bottom: inside a bucket -> carried over; else x > 0 (the return side) -> return
    strand, x < 0 -> loaded strand; below the lip beyond it -> chute. The lip stands beyond the
    bucket envelope and below the drum centre; the chute and hood are where the table says."""
    head = dg.Head(None, MachineBucketBelt())
    assert head.x_lip > head.envelope_radius_m and head.z_lip < head.centre[1]
    pts = np.array([[0.2, head.bottom_z], [-0.2, head.bottom_z], [0.2, head.bottom_z]])
    assert head.destination_of(pts, np.array([False, False, True]), "legs") == [
        "return strand", "loaded strand", "carried over"]
    assert head.destination_of(pts[:1], np.array([False]), "chute") == ["chute"]
    assert head.top_z >= head.centre[1] + head.envelope_radius_m + head.params.hood_clearance_m - 1e-12
    assert head.drum_angle(head.centre + [0.0, 0.3]) == pytest.approx(0.0)
    assert head.drum_angle(head.centre + [0.3, 0.0]) == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("v, expected", [(0.27, "gravity"), (4.22, "centrifugal")])
def test_pole_height_and_class_of_eq_8_9(v, expected):
    """h_p = g / omega^2, omega = v / r_T; Fr^2 = v^2 / (g r_T); the class against r_i = r_T and
    r_a = r_T + e1 (0.205, 0.311 m): 0.27 m/s (Table 5-1: gravity) and 4.22 m/s (Fr^2 8.86:
    centrifugal)."""
    r = dg.pole_height_class(v, 0.205, 0.205, 0.311)
    assert r["pole_height_m"] == pytest.approx(9.81 * 0.205 ** 2 / v ** 2, rel=1e-12)
    assert r["froude_squared"] == pytest.approx(v ** 2 / (9.81 * 0.205), rel=1e-12)
    assert r["class"] == expected


def test_free_flight_is_the_parabola_the_engine_integrates():
    """A sphere thrown at (4, 0, 1.5) m/s in the engine (no contacts) stays on x0 + v0 t + g t^2 / 2
    within 1 um over 0.3 m of flight (velocity Verlet is exact for a constant force)."""
    from tests.conftest import single_material_sim
    sim = single_material_sim(dt=1e-5, gravity=(0.0, 0.0, -9.81))
    sim.insert_spheres([[0.0, 0.0, 0.0]], [0.004], "m", velocity=[[4.0, 0.0, 1.5]])
    sim.step(7500)                                   # 0.075 s: 0.3 m along x
    expect = dg.free_flight((0.0, 0.0), (4.0, 1.5), sim.time)
    assert np.abs(sim.particles.position[0, [0, 2]] - expect).max() < 1e-6


def test_release_angles_are_the_shares_of_the_releases():
    a = np.radians(np.arange(0.0, 100.0))            # 100 releases at 0 ... 99 deg
    start, end = dg.release_angles(a)
    assert math.degrees(start) == pytest.approx(4.95) and math.degrees(end) == pytest.approx(94.05)
    assert dg.release_angles([]) == (None, None)


def test_bad_head_dimensions_are_refused():
    with pytest.raises(ValueError, match=r"head.chute_angle_deg = 85.*10 < value <= 80"):
        dg.HeadParams(chute_angle_deg=85.0)


def test_flight_check_and_last_contact_on_a_synthetic_track():
    """A track sampled every 1 ms: pushed along (a contact) until sample 10, then a free parabola
    (x0 + v0 t - g t^2 / 2 in z). `last_contact` finds sample 10 as the first free one from any
    release after it; `flight_check` from sample 10 is on the parabola (round-off), reaches 0.3 m
    of path and sees no push; from sample 5 it sees the pushes and the track leaves the parabola."""
    import numpy as np

    from dembody.elevator.discharge import GRAVITY, flight_check, last_contact

    t = np.arange(80) * 1e-3
    x, z, vx, vz = np.zeros(80), np.zeros(80), np.zeros(80), np.zeros(80)
    vx[:11], vz[:11] = np.linspace(0.0, 6.0, 11), 0.0            # pushed: the velocity grows, z fixed
    x[:11] = np.cumsum(np.r_[0.0, 0.5 * (vx[1:11] + vx[:10]) * 1e-3])
    dt = t[10:] - t[10]
    x[10:], z[10:] = x[10] + 6.0 * dt, -0.5 * GRAVITY * dt ** 2
    vx[10:], vz[10:] = 6.0, -GRAVITY * dt
    track = np.c_[t, x, z, vx, vz]
    assert last_contact(track, 30) == 10 and last_contact(track, 10) == 10
    free = flight_check(track, 10)
    assert free["max_deviation_m"] < 1e-12 and free["path_m"] >= 0.3
    assert free["pushed_steps"] == 0
    pushed = flight_check(track, 5)
    assert pushed["pushed_steps"] == 5 and pushed["max_deviation_m"] > 1e-3


def test_bead_on_turning_wall_solves_its_equation():
    """`bead_on_turning_wall` against a numerical solution (scipy's DOP853, rtol 1e-11) of
    s'' = omega^2 (offset + s) + g sin(psi0 + omega t - wall_angle) over 0.1 s at 4.22 m/s on
    r_T = 0.205 m: s within 1e-9 m, ds/dt within 1e-8 m/s."""
    import math

    import numpy as np
    from scipy.integrate import solve_ivp

    from dembody.elevator.discharge import GRAVITY, bead_on_turning_wall

    omega, psi0, beta, offset = 4.22 / 0.205, math.radians(-60.0), math.radians(30.0), 0.12

    def rhs(t, y):
        return [y[1], omega ** 2 * (offset + y[0]) + GRAVITY * math.sin(psi0 + omega * t - beta)]
    t = np.linspace(0.0, 0.1, 41)
    ref = solve_ivp(rhs, (0.0, 0.1), [0.02, 1.5], method="DOP853", t_eval=t, rtol=1e-11, atol=1e-13)
    s, v = bead_on_turning_wall(0.02, 1.5, offset, omega, psi0, beta, t)
    assert np.abs(s - ref.y[0]).max() < 1e-9 and np.abs(v - ref.y[1]).max() < 1e-8
