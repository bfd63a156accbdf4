"""Parametric scooping bucket (dembody.geometry.bucket): topology, volumes, mass, bad input, CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from dembody.geometry.bucket import (
    STEEL_DENSITY,
    BucketGeometry,
    bucket_mass_properties,
    bucket_mesh,
    inner_section_area,
    sheet_mass,
    sheet_volume,
    water_fill_volume,
)
from dembody.geometry.mass_properties import mesh_mass_properties, signed_volume
from dembody.geometry.mesh import box, load_stl

SHAPES = [BucketGeometry(),
          BucketGeometry(front_angle_deg=0.0, bottom_radius_m=0.0),
          BucketGeometry(front_angle_deg=45.0, bottom_radius_m=0.0, wall_thickness_m=0.003, height_m=0.08),
          BucketGeometry(width_m=0.4, projection_m=0.2, height_m=0.25, front_angle_deg=20.0,
                         bottom_radius_m=0.05, wall_thickness_m=0.004, arc_segments=8)]
COARSE = BucketGeometry(arc_segments=1, element_size_m=0.2)


@pytest.mark.parametrize("g", SHAPES + [COARSE])
def test_mesh_is_watertight_oriented_genus_zero(g):
    m = bucket_mesh(g)
    uses = np.bincount(m.triangle_edges.ravel(), minlength=len(m.edges))
    assert uses.min() == 2 and uses.max() == 2               # every edge in exactly two triangles
    directed = np.concatenate([m.triangles[:, [0, 1]], m.triangles[:, [1, 2]], m.triangles[:, [2, 0]]])
    assert len(np.unique(directed, axis=0)) == len(directed)  # each directed edge once: consistent orientation
    assert len(m.vertices) - len(m.edges) + len(m.triangles) == 2   # Euler characteristic of a sphere
    assert signed_volume(m) > 0.0                             # outward normals


@pytest.mark.parametrize("g", SHAPES)
def test_mesh_volume_equals_analytic_sheet_volume(g):
    # Analytic: A_out b - A_in (b - 2t) with exact circular arcs; the mesh's arcs are chords, so
    # the mesh volume is a little smaller; 8 segments per quarter arc -> well below 0.5 %.
    v_mesh = signed_volume(bucket_mesh(g))
    assert v_mesh == pytest.approx(sheet_volume(g), rel=5e-3)
    if g.bottom_radius_m == 0.0 and g.front_angle_deg == 0.0:
        # Sharp inner corners: outer corners are quarter circles of radius t.
        b, e1, h, t = g.width_m, g.projection_m, g.height_m, g.wall_thickness_m
        section = e1 * h - 2 * (1 - math.pi / 4) * t * t
        cavity = (e1 - 2 * t) * (h - t)
        assert sheet_volume(g) == pytest.approx(section * b - cavity * (b - 2 * t), rel=1e-12)


def test_volume_converges_with_arc_segments():
    g = BucketGeometry()
    err = [abs(signed_volume(bucket_mesh(g.with_(arc_segments=n))) / sheet_volume(g) - 1) for n in (4, 16, 64)]
    assert err[0] > err[1] > err[2] and err[2] < 2e-5


def test_box_shaped_water_volume_closed_form():
    g = BucketGeometry(front_angle_deg=0.0, bottom_radius_m=0.0)
    b, e1, h, t = g.width_m, g.projection_m, g.height_m, g.wall_thickness_m
    expected = (b - 2 * t) * (e1 - 2 * t) * (h - t)       # inner box b_i x e1_i x h_i
    assert water_fill_volume(g) == pytest.approx(expected, rel=5e-3)
    assert water_fill_volume(g) == pytest.approx(expected, rel=1e-12)   # exact for a polygon
    # Half filled (level measured from the bottom's outer face).
    assert water_fill_volume(g, level=t + 0.5 * (h - t)) == pytest.approx(0.5 * expected, rel=1e-12)


def test_slanted_sharp_bucket_water_volume_closed_form():
    # Front wall at angle a, sharp inner corners: inner section is a trapezoid.
    g = BucketGeometry(front_angle_deg=30.0, bottom_radius_m=0.0)
    b, e1, h, t = g.width_m, g.projection_m, g.height_m, g.wall_thickness_m
    a = math.radians(30.0)
    top = e1 - t / math.cos(a) - t                      # inner width at the rim
    hi = h - t
    area = top * hi - 0.5 * hi * hi * math.tan(a)
    assert water_fill_volume(g) == pytest.approx(area * (b - 2 * t), rel=1e-12)


def test_default_is_125x106_with_0p9_dm3():
    g = BucketGeometry()
    assert (g.width_m, g.projection_m) == (0.125, 0.106)
    v = water_fill_volume(g)
    # docs/reference_dissertation.md section 7: F_H / eta = 5.96 N -> 5.96 / 9.81 / 675 = 0.900 dm^3.
    target = 5.96 / 9.81 / 675.0
    assert target == pytest.approx(0.9e-3, rel=3e-3)
    assert v == pytest.approx(target, rel=0.03)
    assert v == pytest.approx(inner_section_area(g) * g.inner_width, rel=1e-6)   # arcs: fine polygon
    lo, hi = bucket_mesh(g).bounds()
    assert hi[0] - lo[0] == pytest.approx(0.106, abs=1e-12)   # projection e1
    assert hi[1] - lo[1] == pytest.approx(0.125, abs=1e-12)   # width b
    assert hi[2] - lo[2] == pytest.approx(g.height_m, abs=1e-12)


def test_mass_centre_of_mass_and_inertia():
    g = BucketGeometry()
    m = bucket_mesh(g)
    mp = bucket_mass_properties(g, STEEL_DENSITY)
    # Mass against (analytic sheet volume = mid-surface area x thickness) x density.
    assert mp.mass == pytest.approx(sheet_volume(g) * STEEL_DENSITY, rel=5e-3)
    assert sheet_mass(g) == pytest.approx(mp.mass, rel=1e-12)
    lo, hi = m.bounds()
    assert np.all(mp.centre_of_mass > lo) and np.all(mp.centre_of_mass < hi)
    assert abs(mp.centre_of_mass[1]) < 1e-12          # symmetric in y
    assert abs(mp.centre_of_mass[2]) < 1e-12          # default mount at the height of the centre of mass
    ev = np.linalg.eigvalsh(mp.inertia_com)
    assert ev.min() > 0 and ev[0] + ev[1] >= ev[2]    # triangle inequality of principal moments
    # Mount at the bottom: centre of mass moves up by the old mount height.
    g0 = g.with_(mount_height_m=0.0)
    mp0 = bucket_mass_properties(g0)
    assert mp0.centre_of_mass[2] == pytest.approx(g.resolved_mount_height(), rel=1e-12)


def test_mass_properties_of_a_box_closed_form():
    a, b, c, rho = 0.3, 0.2, 0.1, 1000.0
    mp = mesh_mass_properties(box((a, b, c)).transformed(translation=(1.0, 2.0, 3.0)), rho)
    m = rho * a * b * c
    assert mp.volume == pytest.approx(a * b * c, rel=1e-12)
    assert np.allclose(mp.centre_of_mass, [1, 2, 3], atol=1e-12)
    assert np.allclose(mp.inertia_com, np.diag([m * (b * b + c * c), m * (a * a + c * c), m * (a * a + b * b)]) / 12,
                       rtol=1e-10, atol=1e-12)


def test_stl_round_trip(tmp_path):
    g = BucketGeometry()
    m = bucket_mesh(g)
    path = tmp_path / "bucket.stl"
    m.save_stl(path)
    back = load_stl(path)
    assert back.triangle_count == m.triangle_count
    assert signed_volume(back) == pytest.approx(signed_volume(m), rel=1e-6)   # float32 STL


@pytest.mark.parametrize("changes, field, fragment", [
    (dict(wall_thickness_m=-0.001), "wall_thickness_m", "> 0"),
    (dict(wall_thickness_m=0.07, width_m=0.125), "wall_thickness_m", "half of the smallest"),
    (dict(bottom_radius_m=0.05), "bottom_radius_m", "0 ... 0.0295"),
    (dict(bottom_radius_m=-0.01), "bottom_radius_m", ">= 0"),
    (dict(front_angle_deg=80.0), "front_angle_deg", "< 75"),
    (dict(front_angle_deg=-5.0), "front_angle_deg", "0 <= angle"),
    (dict(front_angle_deg=50.0, bottom_radius_m=0.0), "front_angle_deg", "would cross the back wall"),
    (dict(width_m=float("nan")), "width_m", "finite"),
    (dict(arc_segments=0), "arc_segments", "1 ... 1024"),
    (dict(mount_height_m=0.2), "mount_height_m", "0 ... height_m"),
])
def test_bad_input_names_field_value_and_range(changes, field, fragment):
    with pytest.raises(ValueError) as err:
        BucketGeometry(**changes)
    text = str(err.value)
    assert f"{field} = " in text and "allowed" in text and fragment in text


def test_water_level_above_rim_refused():
    with pytest.raises(ValueError, match="level = 0.2 .*allowed: 0 ... 0.1 m"):
        water_fill_volume(BucketGeometry(), level=0.2)


def test_cli_bucket_writes_stl_and_json(tmp_path):
    from dembody.cli import app

    out = tmp_path / "b.stl"
    res = CliRunner().invoke(app, ["bucket", "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    assert data["water_fill_volume_dm3"] == pytest.approx(water_fill_volume(BucketGeometry()) * 1e3, rel=1e-12)
    assert out.stat().st_size > 0
    bad = CliRunner().invoke(app, ["bucket", "--thickness", "-1"])
    assert bad.exit_code == 2 and "wall_thickness_m = -1.0" in bad.output
