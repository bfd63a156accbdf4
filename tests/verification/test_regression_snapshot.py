"""Regression snapshot: a small fixed case must end where the reference engine put it (issue 7).

The case: 400 PVC spheres (2.5-6 mm, packed at random, then inserted 1.2x larger so that many start
in contact) with random velocities (0.3 m/s rms) and spins (50 rad/s per axis) in a closed steel box
(analytic walls, 50 x 50 x 40 mm), stirred by a steel paddle (box mesh, 12 triangles) turning at
20 rad/s about the vertical axis; Hertz-Mindlin with tangential history + EPSD2, gravity, dt 5e-5 s,
200 steps (39 neighbour rebuilds; particle-particle, wall and mesh contacts). The final state, taken
with the engine as it was before the performance work of issue 7, is tests/data/regression_snapshot.npz.

Tolerance: optimised kernels may reorder floating-point operations, which changes results by
round-off that the contacts then amplify. Measured when the snapshot was taken: a relative
perturbation of 1e-15 of one particle's x moves the final positions by at most 4.7e-15 m, the
velocities by 3.7e-12 m/s, the spins by 2.9e-9 rad/s and the paddle's loads by 4e-13 (relative);
a change of the PVC friction from 0.3 to 0.3001 moves positions by 6.4e-4 m, spins by 100 rad/s.
Required here: positions rtol 1e-9 + atol 1e-12 m, velocities and spins rtol 1e-9 + atol 1e-7
(m/s, rad/s), paddle force and torque rtol 1e-6 of the largest component; between the two by
several orders of magnitude, which `test_tolerance_separates_round_off_from_change` checks.
Regenerate only for a deliberate physics change: DEMBODY_WRITE_SNAPSHOT=1 pytest this file.
One such change so far (issue 17): the paddle now also takes the reaction of the spheres'
rolling-resistance couples at its mesh contacts (angular momentum of bed + paddle balances exactly);
only the three torque entries of `body_loads` were replaced then (by 14 %, 10 % and 5 %); positions,
velocities, spins and the paddle force are the original reference's.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from dembody.bodies import MotionRotation, RigidBody
from dembody.engine.simulation import ContactSettings, Simulation
from dembody.engine.walls import WallBox
from dembody.geometry.mesh import box
from dembody.materials import MaterialTable, preset
from dembody.particles.distributions import SizeUniform
from dembody.particles.insertion import RegionBox, pack_region

SNAPSHOT = Path(__file__).resolve().parents[1] / "data" / "regression_snapshot.npz"
SIDE = 0.05    # m, box side
HEIGHT = 0.04  # m, box height (closed box)
STEPS = 200
GROW = 1.2     # the packed spheres are inserted this much larger: many start in contact


def build_case(perturb: float = 0.0, friction: float | None = None, grow: float = GROW) -> Simulation:
    """The fixed case, not yet stepped; `perturb` shifts particle 0 by that fraction of its x."""
    table = MaterialTable()
    changes = {} if friction is None else {"friction": friction}
    table.add(preset("pvc", **changes), "pvc")
    table.add(preset("steel"), "steel")
    paddle = RigidBody("paddle", [box((0.03, 0.006, 0.02))], material="steel",
                       position=(SIDE / 2, SIDE / 2, 0.02),
                       motion=MotionRotation((0.0, 0.0, 1.0), (SIDE / 2, SIDE / 2, 0.0), 20.0))
    sim = Simulation(table, ContactSettings(rolling="epsd2"), dt=5e-5, gravity=(0.0, 0.0, -9.81),
                     domain=((-0.01, -0.01, -0.01), (SIDE + 0.01, SIDE + 0.01, 0.1)),
                     walls=[WallBox((0.0, 0.0, 0.0), (SIDE, SIDE, HEIGHT), "steel")],
                     bodies=[paddle])
    rng = np.random.default_rng(7)
    d = SizeUniform(0.0025, 0.006).sample(rng, 560)
    x = pack_region(RegionBox((0.0, 0.0, 0.0), (SIDE, SIDE, HEIGHT)), d, 3, np.zeros((0, 3)), np.zeros(0))
    # Keep the spheres clear of the paddle's swept cylinder (radius 15.3 mm, z 10-30 mm), 400 of them.
    rad = np.hypot(x[:, 0] - SIDE / 2, x[:, 1] - SIDE / 2)
    clear = (rad > 0.0153 + d / 2) | (x[:, 2] > 0.03 + d / 2) | (x[:, 2] < 0.01 - d / 2)
    keep = np.flatnonzero(clear)[:400]
    assert len(keep) == 400
    x, d = x[keep], d[keep]
    if perturb:
        x[0, 0] *= 1.0 + perturb
    v = rng.normal(0.0, 0.3 / np.sqrt(3.0), (400, 3))
    sim.insert_spheres(x, grow * d, "pvc", v)
    sim.particles.angular_velocity[:400] = rng.normal(0.0, 50.0, (400, 3))
    return sim


def run_case(**kw) -> dict[str, np.ndarray]:
    sim = build_case(**kw)
    sim.step(STEPS)
    p = sim.particles
    order = np.argsort(p.ids)
    b = sim.body("paddle")
    return {"ids": p.ids[order].copy(), "position": p.position[order].copy(),
            "velocity": p.velocity[order].copy(), "angular_velocity": p.angular_velocity[order].copy(),
            "body_loads": np.r_[b.force, b.torque], "rebuilds": np.array(sim.rebuilds),
            "contacts": np.array(sim.diagnostics().contacts)}


def compare(ref: dict, got: dict) -> None:
    np.testing.assert_array_equal(got["ids"], ref["ids"])
    np.testing.assert_allclose(got["position"], ref["position"], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(got["velocity"], ref["velocity"], rtol=1e-9, atol=1e-7)
    np.testing.assert_allclose(got["angular_velocity"], ref["angular_velocity"], rtol=1e-9, atol=1e-7)
    np.testing.assert_allclose(got["body_loads"], ref["body_loads"], rtol=1e-6,
                               atol=1e-6 * float(np.abs(ref["body_loads"]).max()))


@pytest.fixture(scope="module")
def result() -> dict[str, np.ndarray]:
    return run_case()


def test_snapshot_matches(result):
    """Final state of the fixed case equals the stored snapshot within round-off."""
    if os.environ.get("DEMBODY_WRITE_SNAPSHOT"):
        SNAPSHOT.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(SNAPSHOT, **result)
    ref = dict(np.load(SNAPSHOT))
    # The case exercises what the kernels do: rebuilds, many contacts, a loaded paddle.
    assert int(ref["rebuilds"]) >= 2 and int(ref["contacts"]) > 100
    assert np.abs(ref["body_loads"][:3]).max() > 0.0
    compare(ref, result)


def test_tolerance_separates_round_off_from_change(result):
    """A round-off-size perturbation stays inside the tolerance; a small change of the physics
    (friction +0.03 %) does not."""
    nudged = run_case(perturb=1e-15)
    compare(result, nudged)
    changed = run_case(friction=0.3001)
    with pytest.raises(AssertionError):
        compare(result, changed)
