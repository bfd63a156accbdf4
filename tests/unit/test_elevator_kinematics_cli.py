"""`dembody elevator kinematics` through typer's CliRunner: summary, JSON, plot, VTK, bad input."""

import json
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest
from typer.testing import CliRunner

from dembody.cli import app

runner = CliRunner()
V, R_T, R_B, G = 4.22, 0.205, 0.053, 9.81


@pytest.fixture(scope="module")
def summary_422():
    res = runner.invoke(app, ["elevator", "kinematics", "--speed", str(V), "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_json_fields_and_physics(summary_422):
    d = summary_422
    assert d["froude_squared"] == pytest.approx(V * V / (G * R_T), abs=1e-6)
    assert d["discharge"] == "centrifugal"
    assert d["max_com_speed_m_per_s"] == pytest.approx(V * (1 + R_B / R_T), rel=0.01)
    # on the straights the centre of mass moves with the belt; it dips just below v entering a drum
    assert V * 0.99 < d["min_com_speed_m_per_s"] <= V + 1e-9
    # lag entering a drum, lead leaving it, both small and of equal size (section 5.2.2.3)
    assert d["max_lag_entering_drum_deg"] < 0.0 < d["max_lead_leaving_drum_deg"]
    assert d["max_lead_leaving_drum_deg"] == pytest.approx(-d["max_lag_entering_drum_deg"], rel=0.05)
    # closed-form overdamped peak after theta'(0) = -v / r_T at J = 1.7705e-3 kg m^2 (default bucket):
    # 1.7221e-4 rad = 0.00987 deg (see test_elevator_bucket_belt.py); gravity adds a little
    assert d["max_abs_deviation_deg"] == pytest.approx(0.00987, rel=0.05)
    # belt direction on the drum: v / r_T; the bucket overshoots it only slightly
    assert d["max_belt_angular_velocity_rad_per_s"] == pytest.approx(V / R_T, rel=1e-9)
    assert d["belt_angular_velocity_jump_rad_per_s"] == pytest.approx(V / R_T, rel=1e-9)
    assert V / R_T <= d["max_bucket_angular_velocity_rad_per_s"] < 1.05 * V / R_T
    assert d["max_bucket_angular_acceleration_rad_per_s2"] > 1e5
    assert d["revolution_time_s"] == pytest.approx(12.288053 / V, rel=1e-4)


def test_text_summary_and_plot(tmp_path):
    png = tmp_path / "k.png"
    res = runner.invoke(app, ["elevator", "kinematics", "--speed", "1.19", "--stiffness", "1e5",
                              "--damping", "50", "--bucket-mass", "0.6", "--plot", str(png),
                              "--out", str(tmp_path / "out")])
    assert res.exit_code == 0, res.output
    for key in ("Fr^2", "deviation theta", "entering a drum", "leaving a drum", "angular velocity",
                "angular acceleration", "centre-of-mass speed", "k = 100000", "m_B = 0.6"):
        assert key in res.stdout
    assert f"{1.19 ** 2 / (G * R_T):.4f}" in res.stdout
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    data = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert data["belt_speed_m_per_s"] == 1.19 and data["bucket_mass_kg"] == 0.6
    ts = np.loadtxt(tmp_path / "out" / "timeseries.csv", delimiter=",", skiprows=1)
    assert ts.shape[1] == 10 and ts.shape[0] == data["samples"]     # with the logger's Y and Z


def test_logger_options_and_plot(tmp_path):
    """--logger-x/--logger-z place the accelerometer; on the drum Z reads -v^2 (r_T + z) / r_T^2 + g cos;
    --bucket-inertia overrides the geometry's own inertia; --logger-plot writes the figure."""
    png = tmp_path / "logger.png"
    res = runner.invoke(app, ["elevator", "kinematics", "--speed", "2.12", "--logger-z", "0.08",
                              "--bucket-inertia", "0", "--logger-plot", str(png), "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert d["logger_position_body_m"] == [0.0, 0.08]
    assert d["logger_z_drum_centripetal_m_per_s2"] == pytest.approx(-2.12 ** 2 * (R_T + 0.08) / R_T ** 2, rel=1e-12)
    # the most negative Z: on a drum, centripetal part minus at most g
    assert d["logger_z_drum_centripetal_m_per_s2"] - G - 0.5 < d["logger_z_min_m_per_s2"] < \
        d["logger_z_drum_centripetal_m_per_s2"]
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_vtk_export_reads_back(tmp_path):
    out = tmp_path / "vtk"
    res = runner.invoke(app, ["elevator", "kinematics", "--speed", str(V), "--vtk", str(out),
                              "--vtk-frames", "5", "--vtk-dt", "1e-3"])
    assert res.exit_code == 0, res.output
    belt = meshio.read(out / "belt.vtu")
    assert belt.cells_dict["line"].shape[0] == belt.points.shape[0]        # closed polyline
    assert np.allclose(np.abs(belt.points[:, 0]).max(), R_T, rtol=1e-3)
    entries = [(float(e.get("timestep")), e.get("file")) for e in ET.parse(out / "buckets.pvd").iter("DataSet")]
    assert len(entries) == 5
    times = [t for t, _ in entries]
    assert times[0] == 0.0 and all(np.diff(times) > 0) and times[-1] < 12.288053 / V
    for t, f in entries:
        m = meshio.read(out / f)
        assert m.points.shape == (89, 3)
        assert set(m.point_data) >= {"bucket_angle_deg", "deviation_angle_deg", "orientation", "com_speed"}
        assert np.allclose(np.linalg.norm(m.point_data["orientation"], axis=1), 1.0)
        assert np.all(m.point_data["com_speed"] >= 0.99 * V)
    glyph_files = [e.get("file") for e in ET.parse(out / "glyphs.pvd").iter("DataSet")]
    g = meshio.read(out / glyph_files[-1])
    seg = g.points[g.cells_dict["line"]]
    assert seg.shape == (89, 2, 3)
    assert np.allclose(np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1), R_B)
    # the buckets move: the joint positions of two frames differ
    a, b = (meshio.read(out / entries[i][1]).points for i in (0, 1))
    assert np.linalg.norm(a - b, axis=1).min() > 0.1
    # bucket meshes: 89 copies of the (coarse) parametric bucket, each touching the belt at its
    # joint (back plate on the belt) and reaching e1 = 0.106 m out from it
    mesh_files = [e.get("file") for e in ET.parse(out / "meshes.pvd").iter("DataSet")]
    assert len(mesh_files) == 5
    mm = meshio.read(out / mesh_files[-1])
    ids = mm.cell_data["bucket_id"][0]
    assert set(np.unique(ids)) == set(range(89))
    last = meshio.read(out / entries[-1][1])
    joints, normal = last.points, last.point_data["orientation"]   # joint -> centre of mass = belt normal
    tri = mm.cells_dict["triangle"]
    for k in (0, 30, 60):
        pts = mm.points[np.unique(tri[ids == k])]
        along = (pts - joints[k]) @ normal[k]
        assert along.min() == pytest.approx(0.0, abs=1e-9) and along.max() == pytest.approx(0.106, abs=1e-9)
        assert np.linalg.norm(pts - joints[k], axis=1).max() < 0.16


@pytest.mark.parametrize("args, option, value, allowed", [
    (["--speed", "0"], "--speed", "0.0", "0 < v"),
    (["--speed", "-1.5"], "--speed", "-1.5", "0 < v"),
    (["--speed", "60"], "--speed", "60.0", "<= 50"),
    (["--speed", "4.22", "--stiffness", "-5"], "--stiffness", "-5.0", "k > 0"),
    (["--speed", "4.22", "--damping", "-1"], "--damping", "-1.0", "d >= 0"),
    (["--speed", "4.22", "--bucket-mass", "0"], "--bucket-mass", "0.0", "m_B"),
    (["--speed", "4.22", "--vtk", "x", "--vtk-frames", "0"], "--vtk-frames", "0", ">= 1"),
    (["--speed", "4.22", "--bucket-inertia", "-1"], "--bucket-inertia", "-1.0", "I >= 0"),
    (["--speed", "4.22", "--logger-z", "10"], "--logger-z", "10.0", "|z| <= 5"),
])
def test_bad_input_exit_code_2(args, option, value, allowed):
    res = runner.invoke(app, ["elevator", "kinematics", *args])
    assert res.exit_code == 2
    assert option in res.output and value in res.output and allowed in res.output
    assert "not allowed" in res.output
