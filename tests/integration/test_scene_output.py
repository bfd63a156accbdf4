"""The ParaView scene of a run: analytic walls as triangle surfaces per frame (walls.pvd, moving with
their motion), meshes only where a case has meshes, particle arrays to colour and scale by, the
pvpython script, and the plots (side views with one range and one colour scale, body loads)."""

import csv
import py_compile
from pathlib import Path

import meshio
import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dembody.cli import app
from dembody.io import plots
from dembody.io.output import read_collection

CASES = Path(__file__).resolve().parents[2] / "cases"


def run(tmp_path: Path, case: dict, name: str) -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(case))
    out = tmp_path / name
    result = CliRunner().invoke(app, ["run", str(path), "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    return out


def small_settling_bed() -> dict:
    """The settling bed with 200 grains for 0.02 s, a lid moving up and a spinning cylinder around the box."""
    case = yaml.safe_load((CASES / "settling_bed.yaml").read_text())
    case["particles"][0].update(count=200)
    case["time"]["end"] = 0.02
    case["output"] = {"interval": 0.01, "vtk": True}
    case["walls"] += [
        {"type": "rectangle", "name": "lid", "material": "steel", "center": [0.035, 0.035, 0.23],
         "normal": [0.0, 0.0, 1.0], "u_axis": [1.0, 0.0, 0.0], "size_u": 0.06, "size_v": 0.06,
         "motion": {"velocity": [0.0, 0.0, 0.5]}},
        {"type": "cylinder", "name": "mantle", "material": "steel", "point": [0.035, 0.035, 0.0],
         "axis": [0.0, 0.0, 1.0], "radius": 0.06, "side": "inner", "motion": {"angular_velocity": 10.0}},
    ]
    return case


@pytest.fixture(scope="module")
def bed_run(tmp_path_factory) -> Path:
    return run(tmp_path_factory.mktemp("scene"), small_settling_bed(), "bed")


def frames(out: Path, collection: str) -> list[meshio.Mesh]:
    return [meshio.read(out / f) for _, f in read_collection(out / collection)]


def test_walls_are_written_as_triangles_that_enclose_the_bed_and_move(bed_run):
    walls = frames(bed_run, "walls.pvd")
    assert len(walls) == 3  # t = 0, 0.01, 0.02 s
    legend = (bed_run / "walls.pvd").read_text()
    assert "wall_id 0 = bin, 1 = lid, 2 = mantle" in legend
    first, last = walls[0], walls[-1]
    assert len(first.cells_dict["triangle"]) > 10
    wall_id = first.cell_data_dict["wall_id"]["triangle"]
    assert set(np.unique(wall_id)) == {0, 1, 2}
    assert set(np.unique(first.cell_data_dict["material"]["triangle"])) == {1}  # steel (pvc is 0)
    tri = first.cells_dict["triangle"]

    def points_of(mesh, k):
        ids = mesh.cells_dict["triangle"][mesh.cell_data_dict["wall_id"]["triangle"] == k]
        return mesh.points[np.unique(ids)]

    box = points_of(first, 0)
    assert len(tri[wall_id == 0]) == 10  # five faces of the open box, two triangles each
    particles = meshio.read(bed_run / read_collection(bed_run / "particles.pvd")[-1][1])
    r = particles.point_data["radius"]
    # Centres inside the box; the spheres too, up to a contact overlap (< 5 % of a radius).
    assert np.all(box.min(axis=0) < particles.points.min(axis=0))
    assert np.all(box.max(axis=0) > particles.points.max(axis=0))
    assert np.all(box.min(axis=0) <= (particles.points - 0.95 * r[:, None]).min(axis=0))
    assert np.all(box.max(axis=0) >= (particles.points + 0.95 * r[:, None]).max(axis=0))
    np.testing.assert_array_equal(points_of(last, 0), box)  # the box stands still
    # The lid moves up 0.5 m/s x 0.02 s; the cylinder's vertices turn with its spin, radius kept.
    np.testing.assert_allclose(points_of(last, 1)[:, 2] - points_of(first, 1)[:, 2], 0.01, atol=1e-12)
    mantle0, mantle1 = points_of(first, 2), points_of(last, 2)
    assert not np.allclose(mantle0, mantle1)
    np.testing.assert_allclose(np.hypot(mantle1[:, 0] - 0.035, mantle1[:, 1] - 0.035), 0.06, rtol=1e-12)
    assert mantle1[:, 2].min() == pytest.approx(0.0) and mantle1[:, 2].max() == pytest.approx(0.25)


def test_particles_carry_speed_and_radius_and_no_empty_mesh_series(bed_run):
    particles = frames(bed_run, "particles.pvd")[-1]
    speed = np.linalg.norm(particles.point_data["velocity"], axis=1)
    np.testing.assert_allclose(particles.point_data["speed"], speed)
    assert particles.point_data["radius"].min() >= 0.00125 - 1e-12
    assert not (bed_run / "meshes.pvd").exists()  # the case has no meshes


def test_paraview_script_opens_the_scene(bed_run):
    script = bed_run / "paraview_scene.py"
    py_compile.compile(str(script), doraise=True)
    text = script.read_text()
    for fragment in ('"particles.pvd"', '"walls.pvd"', '"meshes.pvd"', "Point Gaussian", '"radius"', '"speed"',
                     "Opacity"):
        assert fragment in text


def test_timeseries_splits_the_energy_and_has_unit_suffixes(bed_run):
    rows = list(csv.DictReader(open(bed_run / "timeseries.csv")))
    last = rows[-1]
    total = float(last["kinetic_energy_J"])
    assert total > 0.0
    assert float(last["translational_energy_J"]) + float(last["rotational_energy_J"]) == pytest.approx(total,
                                                                                                     rel=1e-12)
    assert "machine_energy_J" not in last  # no machine


def test_side_views_share_one_range_and_one_colour_scale(bed_run, monkeypatch):
    entries = read_collection(bed_run / "particles.pvd")
    saved = []
    monkeypatch.setattr(plots, "_save", lambda fig, path: saved.append(fig))
    plots.plot_side_views([bed_run / f for _, f in entries], [t for t, _ in entries], bed_run / "views.png",
                          projection="yz")
    axes = [ax for ax in saved[0].axes if ax.get_title()]  # the panels, not the colour bar
    assert len(axes) == 3
    assert len({ax.get_xlim() for ax in axes}) == 1 and len({ax.get_ylim() for ax in axes}) == 1
    assert len({ax.collections[0].get_clim() for ax in axes}) == 1
    assert axes[0].get_xlabel() == "y [m]" and axes[0].get_ylabel() == "z [m]"
    with pytest.raises(ValueError, match="projection = 'zx' is invalid"):
        plots.plot_side_views([bed_run / entries[0][1]], [0.0], bed_run / "bad.png", projection="zx")


def test_drum_writes_meshes_but_no_walls_and_plots_the_body_loads(tmp_path, monkeypatch):
    case = yaml.safe_load((CASES / "rotating_drum.yaml").read_text())
    case["particles"][0].update(count=200)
    case["bodies"][0]["motion"].update(start=0.0)
    case["time"]["end"] = 0.04
    case["output"] = {"interval": 0.02, "vtk": True}
    out = run(tmp_path, case, "drum")
    meshes = frames(out, "meshes.pvd")
    assert len(meshes) == 3 and len(meshes[0].cells_dict["triangle"]) > 100
    assert not np.allclose(meshes[0].points, meshes[-1].points)  # the drum turns
    assert not (out / "walls.pvd").exists()  # the case has no analytic walls
    header = (out / "bodies.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["time_s", "step", "body"] and "ty_N_m" in header and "ref_z_m" in header
    saved = []
    monkeypatch.setattr(plots, "_save", lambda fig, path: saved.append(fig))
    plots.plot_timeseries(out)
    labels = {ax.get_ylabel() for ax in saved[0].axes}
    assert "body force [N]" in labels and "body torque about its reference point [N m]" in labels
