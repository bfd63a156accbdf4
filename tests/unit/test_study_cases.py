"""The studies' cases: generated meshes kept exactly, body poses, case files that read back the same."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dembody.calibration.common import BulkParameters
from dembody.calibration.cylinder_lift import config_for, cylinder_lift_case
from dembody.geometry.mesh import cylinder
from dembody.io.case import CaseError, load_case, parse_case
from dembody.studies.common import mesh_entry, write_case_yaml
from dembody.studies.settled_bed import settling_bed_case


def body_case(body: dict) -> dict:
    return {"domain": {"min": (-1, -1, -1), "max": (1, 1, 1)}, "materials": {"steel": {"preset": "steel"}},
            "bodies": [{"name": "b", "material": "steel", **body}], "time": {"step": 1e-5, "end": 1.0}}


def test_triangles_mesh_keeps_vertices_exactly():
    """A generated mesh (rotated by an exact matrix) comes out of the case bit for bit."""
    mesh = cylinder(0.1, 0.3, segments=12, caps=True, name="drum").transformed(
        np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]))
    built = parse_case(body_case({"meshes": [mesh_entry(mesh)]})).bodies[0].meshes[0].build()
    assert built.name == "drum"
    assert np.array_equal(built.vertices, mesh.vertices)
    assert np.array_equal(built.triangles, mesh.triangles)


def test_triangle_with_a_vertex_index_out_of_range_is_refused():
    entry = {"type": "triangles", "vertices": [(0, 0, 0), (1, 0, 0), (0, 1, 0)], "triangles": [(0, 1, 3)]}
    with pytest.raises(CaseError, match=r"bodies\.0\.meshes\.0.*vertex index outside 0 \.\.\. 2"):
        parse_case(body_case({"meshes": [entry]}))


def test_body_quaternion_and_velocities_are_used():
    q = (math.cos(0.5 * math.pi), 0.0, math.sin(0.5 * math.pi), 0.0)
    body = parse_case(body_case({"meshes": [{"type": "box", "size": (0.1, 0.1, 0.1)}], "quaternion": q,
                                 "velocity": (0.0, 0.5, 0.0), "angular_velocity": (0.0, 0.0, 2.0)})).bodies[0].build()
    assert np.array_equal(body.quaternion, np.array(q) / np.linalg.norm(q))
    assert body.velocity.tolist() == [0.0, 0.5, 0.0]
    assert body.angular_velocity.tolist() == [0.0, 0.0, 2.0]


def test_body_quaternion_and_angle_are_exclusive():
    with pytest.raises(CaseError, match="either angle .* or quaternion"):
        parse_case(body_case({"meshes": [{"type": "box", "size": (0.1, 0.1, 0.1)}], "angle": 90.0,
                              "quaternion": (1.0, 0.0, 0.0, 0.0)}))


@pytest.mark.parametrize("make", [lambda: settling_bed_case(count=50, youngs_modulus=2e7),
                                  lambda: cylinder_lift_case(BulkParameters(wall_rolling_friction=0.2),
                                                             config_for("quick"))])
def test_study_case_file_reads_back_the_same_case(tmp_path, make):
    """`case.yaml` of a study (a wall motion starting at infinity included) loads as the same case."""
    case = make()
    path = write_case_yaml(case, tmp_path)
    assert path.name == "case.yaml"
    assert load_case(path) == case
