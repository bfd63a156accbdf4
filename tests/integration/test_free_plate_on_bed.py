"""A free steel plate sliding on a settled PVC bed slows down and stops (issue 20): a 6-DOF free body
(case machine `type: free_body`) moved by its weight and the bed's contact loads alone."""

import numpy as np
import pytest

from dembody.io.build import build_coupled, build_simulation
from dembody.io.case import parse_case

BOX = {"min": [-0.07, -0.04, 0.0], "max": [0.07, 0.04, 0.1]}
MU = 0.377          # PVC-steel sliding friction (the preset pair)
SIDE, THICK, RHO_STEEL = 0.05, 0.004, 7850.0


def _bed() -> np.ndarray:
    """Centres [m] of about 700 PVC spheres of 4 mm settled 0.25 s in the open steel box."""
    case = parse_case({
        "domain": {"min": [-0.08, -0.05, -0.01], "max": [0.08, 0.05, 0.12]},
        "materials": {"pvc": {"preset": "pvc"}, "steel": {"preset": "steel"}},
        "walls": [{"type": "box", "material": "steel", **BOX, "open_top": True}],
        "particles": [{"material": "pvc", "size": {"distribution": "fixed", "diameter": 0.004},
                       "region": {"type": "box", "min": [-0.068, -0.038, 0.001], "max": [0.068, 0.038, 0.04]},
                       "count": 700, "seed": 2}],
        "time": {"step": 5e-5, "end": 1.0}}, "bed")
    sim = build_simulation(case)
    sim.step(5000)
    assert sim.diagnostics().kinetic_energy < 1e-6
    return sim.particles.position.copy()


def test_a_free_plate_sliding_on_a_bed_slows_down_and_stops():
    """The plate (50 x 50 x 4 mm, 78.5 g) is set on the bed's top at 0.4 m/s along x. A Coulomb slider
    on a rigid floor would stop after v0 / (mu g) = 0.108 s and v0^2 / (2 mu g) = 21.6 mm at
    mu = 0.377. On the bed it must: slow down all the way (speed falling, < 1 % of v0 after 0.4 s),
    stop after a slide of the same order (0.5 ... 2 x the Coulomb distance: grains dragged along
    under it shorten the slip, grains pushed ahead and ploughing add to the resistance), stay on the
    bed (its bottom between the median grain centre and the highest grains' tops: it settles into
    the top layer, not through it), and its momentum change along x equal the x impulse
    of the contact loads the engine reports to 1e-4 (Newton for the coupling). Measured: a slide of
    27.1 mm (1.25 x Coulomb's), at rest after 0.124 s, the momentum balance to 6e-6."""
    x = _bed()
    top = float(np.percentile(x[:, 2], 99)) + 0.002
    z0 = top + 0.5 * THICK + 2e-4
    v0 = 0.4
    case = parse_case({
        "domain": {"min": [-0.08, -0.05, -0.01], "max": [0.08, 0.05, 0.12]},
        "materials": {"pvc": {"preset": "pvc"}, "steel": {"preset": "steel"}},
        "walls": [{"type": "box", "material": "steel", **BOX, "open_top": True}],
        "spheres": [{"material": "pvc", "position": p.tolist(), "diameter": 0.004} for p in x],
        "bodies": [{"name": "plate", "material": "steel", "position": [-0.035, 0.0, z0], "velocity": [v0, 0, 0],
                    "meshes": [{"type": "box", "size": [SIDE, SIDE, THICK]}]}],
        "machine": {"type": "free_body", "bodies": [{"name": "plate", "density": RHO_STEEL}]},
        "time": {"step": 5e-5, "end": 1.0}}, "plate")
    sim = build_simulation(case)
    coupled = build_coupled(case, sim)
    coupled.initialize()
    mass = RHO_STEEL * SIDE * SIDE * THICK
    speeds, xs, impulse = [], [], 0.0
    sim.take_mean_body_loads()
    p0 = mass * coupled.machine.body_states()["plate"].velocity[0]
    for _ in range(800):
        coupled.step(10)
        impulse += float(sim.take_mean_body_loads()[0, 0]) * 10 * sim.dt
        st = coupled.machine.body_states()["plate"]
        speeds.append(float(st.velocity[0]))
        xs.append(float(st.position[0]))
    speeds = np.array(speeds)
    assert speeds[-1] < 0.01 * v0 and speeds[0] < v0
    moving = speeds > 0.05 * v0
    assert np.all(np.diff(speeds[moving]) < 0.02 * v0)     # slowing down while it slides (grain knocks aside)
    assert np.all(np.diff(speeds[moving][::10]) < 0)        # and over every 100 steps
    slide = xs[-1] + 0.035
    coulomb = v0 ** 2 / (2 * MU * 9.81)
    assert 0.5 * coulomb < slide < 2.0 * coulomb
    st = coupled.machine.body_states()["plate"]
    bottom = st.position[2] - 0.5 * THICK
    assert float(np.median(x[:, 2])) < bottom < top        # on the bed's top layer, not through it
    assert mass == pytest.approx(coupled.machine.bodies[0].mass, rel=1e-12)
    assert mass * st.velocity[0] - p0 == pytest.approx(impulse, rel=1e-4)
