"""A free mesh body moved by the bulk alone (issue 20; case-file machine `type: free_body`): a steel
block dropped onto nine PVC spheres lying on a floor comes to rest on them, carried by contact loads
that balance its weight."""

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
