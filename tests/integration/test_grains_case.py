"""Multisphere grains from a case file (issue 20): the `grains` section packs WHEAT grains in a box,
the run writes VTK frames with each member's grain id and orientation, resumes from its checkpoint
bit for bit, and a template that falls apart is refused naming the field."""

import meshio
import numpy as np
import pytest

from dembody.io import runner
from dembody.io.build import build_simulation
from dembody.io.case import parse_case
from dembody.io.output import read_checkpoint
from dembody.io.schema import CaseError
from dembody.particles.multisphere import WHEAT

CASE = {
    "domain": {"min": [-0.03, -0.03, -0.01], "max": [0.03, 0.03, 0.08]},
    "materials": {"wheat": {"preset": "wheat"}, "steel": {"preset": "steel"}},
    "walls": [{"type": "box", "material": "steel", "min": [-0.015, -0.015, 0.0], "max": [0.015, 0.015, 0.07]}],
    "grains": [{"material": "wheat", "template": "wheat", "count": 30, "seed": 4,
                "region": {"type": "box", "min": [-0.013, -0.013, 0.002], "max": [0.013, 0.013, 0.06]}}],
    "time": {"step": 4e-6, "end": 0.002},
    "output": {"interval": 0.001, "vtk": True, "checkpoint_interval": 0.001},
}


def test_a_case_with_grains_runs_writes_grain_ids_and_resumes_exactly(tmp_path):
    case = parse_case(CASE)
    sim = build_simulation(case)
    assert sim.state.clumps.count == 30 and sim.particles.count == 30 * WHEAT.count
    runner.run_case(case, tmp_path / "a", progress=False, threads=1)
    frames = sorted((tmp_path / "a").rglob("particles_*.vtu"))
    assert frames
    mesh = meshio.read(frames[-1])
    grain = mesh.point_data["grain"]
    assert len(grain) == 150 and set(np.bincount(grain)) == {WHEAT.count}
    q = mesh.point_data["grain_orientation"]
    assert q.shape == (150, 4) and np.allclose(np.linalg.norm(q, axis=1), 1.0)
    # every member of one grain carries the same orientation
    assert all(np.ptp(q[grain == g], axis=0).max() == 0.0 for g in range(30))
    # stop half-way and resume: the end state is the same bit for bit
    runner.run_case(case, tmp_path / "b", progress=False, threads=1, until=0.001)
    runner.run_case(case, tmp_path / "b", progress=False, threads=1, restart=True)
    end_a = read_checkpoint(sorted((tmp_path / "a").rglob("checkpoint_*.npz"))[-1])
    end_b = read_checkpoint(sorted((tmp_path / "b").rglob("checkpoint_*.npz"))[-1])
    assert int(end_a["step_count"]) == int(end_b["step_count"]) == 500
    for key in ("particles/position", "clumps/quaternion", "clumps/angular_momentum"):
        assert np.array_equal(end_a[key], end_b[key]), key


def test_a_grain_template_that_falls_apart_is_refused_naming_the_field():
    bad = {**CASE, "grains": [{**CASE["grains"][0], "template": {"name": "apart", "spheres": [
        {"offset": [0, 0, 0], "diameter": 0.002}, {"offset": [0.005, 0, 0], "diameter": 0.002}]}}]}
    with pytest.raises(CaseError, match=r"grains\.0\.template.*touch no other sphere"):
        parse_case(bad)
