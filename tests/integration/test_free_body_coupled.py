"""A free mesh body moved by the bulk alone (issue 20; case-file machine `type: free_body`): a steel
block dropped onto nine PVC spheres lying on a floor comes to rest on them, carried by contact loads
that balance its weight."""

import math

import numpy as np
import pytest

from dembody.io.build import build_coupled, build_simulation
from dembody.io.case import parse_case
from dembody.io.schema import CaseError

SIDE, HEIGHT, RHO = 0.04, 0.02, 7850.0
D = 0.01


def _case(machine_body: dict) -> dict:
    grid = [(x, y) for x in (-0.012, 0.0, 0.012) for y in (-0.012, 0.0, 0.012)]
    return {
        "domain": {"min": [-0.1, -0.1, -0.01], "max": [0.1, 0.1, 0.2]},
        "materials": {"pvc": {"preset": "pvc"}, "steel": {"preset": "steel"}},
        "walls": [{"type": "plane", "material": "steel", "point": [0, 0, 0], "normal": [0, 0, 1]}],
        "spheres": [{"material": "pvc", "position": [x, y, 0.5 * D * (1 - 1e-5)], "diameter": D} for x, y in grid],
        "bodies": [{"name": "block", "material": "steel", "position": [0.0, 0.0, D + 0.5 * HEIGHT + 5e-4],
                    "meshes": [{"type": "box", "size": [SIDE, SIDE, HEIGHT]}]}],
        "machine": {"type": "free_body", "bodies": [machine_body]},
        "time": {"step": 5e-6, "end": 1.0},
    }


def test_a_free_block_comes_to_rest_on_spheres_carried_by_its_contact_loads():
    """0.251 kg of steel (mass from its closed mesh at 7850 kg/m^3) falls 0.5 mm onto the spheres and
    rocks on them (a weakly damped two-mass spring: 20 ms, decaying). Over 40 ms after 0.25 s,
    Newton holds for the contact loads the engine reports: their mean less m dv/dt balances m g
    within 1 % (the mean sampled every 5 steps); the block is nearly at rest (|v| < 5 mm/s), on the
    spheres (its bottom at their top within 0.2 mm: the Hertz overlaps), not turned (|omega| < 0.01
    rad/s) nor drifted sideways (< 0.1 mm)."""
    case = parse_case(_case({"name": "block", "density": RHO}), "free block")
    sim = build_simulation(case)
    coupled = build_coupled(case, sim)
    coupled.initialize()
    mass = RHO * SIDE * SIDE * HEIGHT
    assert coupled.machine.bodies[0].mass == pytest.approx(mass, rel=1e-12)
    coupled.step(50000)
    v1, t1 = coupled.machine.body_states()["block"].velocity[2], sim.time
    fz = []
    for _ in range(1600):
        coupled.step(5)
        fz.append(sim.body("block").force[2])
    st = coupled.machine.body_states()["block"]
    rate = mass * (st.velocity[2] - v1) / (sim.time - t1)
    assert np.mean(fz) - rate == pytest.approx(mass * 9.81, rel=0.01)
    assert np.linalg.norm(st.velocity) < 5e-3 and np.linalg.norm(st.angular_velocity) < 0.01
    assert st.position[2] - 0.5 * HEIGHT == pytest.approx(D, abs=2e-4)
    assert np.linalg.norm(st.position[:2]) < 1e-4


def test_free_body_case_errors_name_the_field():
    with pytest.raises(CaseError, match="either density .* or mass and inertia"):
        parse_case(_case({"name": "block"}), "free block")
    case = parse_case(_case({"name": "lid", "density": RHO}), "free block")
    with pytest.raises(CaseError, match=r"machine.bodies.0.name = 'lid' is not a case body \(allowed: block\)"):
        build_coupled(case, build_simulation(case))


def _drop(spheres_case: dict, steps: int) -> dict:
    case = parse_case(spheres_case, "two-sphere grain")
    sim = build_simulation(case)
    coupled = build_coupled(case, sim)
    if coupled is None:
        sim.step(steps)
        return {"vz": float(sim.particles.velocity[0, 2]), "omega": np.zeros(3)}
    coupled.initialize()
    coupled.step(steps)
    st = coupled.machine.body_states()["grain"]
    return {"vz": float(st.velocity[2]), "omega": st.angular_velocity.copy()}


def _grain_case(axis: str, rho: float, e: float) -> dict:
    """A grain of two touching PVC spheres (d = 10 mm) carried by a free body, falling at 1 m/s onto a
    floor (no gravity), its axis along x (flat) or z (on end); the lower sphere 1 um above the floor."""
    r = 0.5 * D
    m_s = rho * math.pi / 6 * D ** 3
    i_axis, i_across = 2 * 0.4 * m_s * r * r, 2 * (0.4 * m_s * r * r + m_s * r * r)
    offsets = [[-r, 0, 0], [r, 0, 0]] if axis == "x" else [[0, 0, -r], [0, 0, r]]
    z = r + 1e-6 + (r if axis == "z" else 0.0)
    inertia = [i_axis, i_across, i_across] if axis == "x" else [i_across, i_across, i_axis]
    return {
        "domain": {"min": [-0.1, -0.1, -0.01], "max": [0.1, 0.1, 0.2]}, "gravity": [0, 0, 0],
        "materials": {"pvc": {"preset": "pvc", "density": rho, "restitution": e}, "steel": {"preset": "steel"}},
        "interactions": [{"materials": ["pvc", "steel"], "restitution": e}],
        "walls": [{"type": "plane", "material": "steel", "point": [0, 0, 0], "normal": [0, 0, 1]}],
        "bodies": [{"name": "grain", "material": "pvc", "position": [0, 0, z], "velocity": [0, 0, -1.0],
                    "spheres": [{"offset": o, "diameter": D} for o in offsets]}],
        "machine": {"type": "free_body", "bodies": [{"name": "grain", "mass": 2 * m_s, "inertia": inertia,
                                                     "gravity": [0, 0, 0]}]},
        "time": {"step": 2e-7, "end": 1.0}}


def _sphere_case(rho: float, e: float) -> dict:
    return {
        "domain": {"min": [-0.1, -0.1, -0.01], "max": [0.1, 0.1, 0.2]}, "gravity": [0, 0, 0],
        "materials": {"pvc": {"preset": "pvc", "density": rho, "restitution": e}, "steel": {"preset": "steel"}},
        "interactions": [{"materials": ["pvc", "steel"], "restitution": e}],
        "walls": [{"type": "plane", "material": "steel", "point": [0, 0, 0], "normal": [0, 0, 1]}],
        "spheres": [{"material": "pvc", "position": [0, 0, 0.5 * D + 1e-6], "diameter": D, "velocity": [0, 0, -1.0]}],
        "time": {"step": 2e-7, "end": 1.0}}


def test_a_two_sphere_grain_lands_flat_and_on_end_as_the_closed_form_says():
    """A rigid grain of two touching spheres (a free body carrying both; its mass and inertia those
    of the two spheres) hits a floor at 1 m/s. Flat, each contact carries one sphere's mass, so the
    grain rebounds as one sphere does (the same law, the same mass per contact) and does not turn.
    On end, the lower contact carries the whole grain, twice the mass its damping was set for: the
    grain rebounds as a single sphere of twice the density whose restitution has beta / sqrt(2)
    (the same damping coefficient, Eq. 119-121): e = 0.6 -> 0.698. Both within 1 % (measured 7e-4
    and 6e-4: the coupling holds the loads for a step; the contact lasts 0.75 ms, 3,750 steps)."""
    from dembody.physics.contact import damping_beta

    rho, e = 1400.0, 0.6
    steps = 5000
    sphere = _drop(_sphere_case(rho, e), steps)["vz"]
    assert sphere == pytest.approx(e, rel=0.01)         # the law gives e for a sphere on a wall
    flat = _drop(_grain_case("x", rho, e), steps)
    assert flat["vz"] == pytest.approx(sphere, rel=0.01)
    assert np.linalg.norm(flat["omega"]) < 1e-6
    b = damping_beta(e) / math.sqrt(2.0)
    e_end = math.exp(b * math.pi / math.sqrt(1.0 - b * b))   # inverts beta = ln e / sqrt(ln^2 e + pi^2)
    assert damping_beta(e_end) == pytest.approx(b, rel=1e-12)
    heavy = _drop(_sphere_case(2 * rho, e_end), steps)["vz"]
    on_end = _drop(_grain_case("z", rho, e), steps)
    assert on_end["vz"] == pytest.approx(heavy, rel=0.01)
    assert on_end["vz"] > flat["vz"] * 1.02           # the lighter damping shows
