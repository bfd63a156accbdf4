"""The command line from case file to outputs: runs, exact restarts, and clear errors on bad input."""

import os
import subprocess
import sys
from pathlib import Path

import meshio
import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dembody.cli import app
from dembody.io.output import read_checkpoint, read_collection
from tests.conftest import small_bed_case

SMALL_CASE = small_bed_case("small_bed", count=300, seed=3, step=5e-5, end=0.04,
                            output={"interval": 0.01, "vtk": True, "checkpoint_interval": 0.02})


def write_case(tmp_path: Path, case: dict, name: str = "case.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(case))
    return path


def dembody(*args: str) -> subprocess.CompletedProcess:
    """Run the CLI in a new process, with every thread used even for this small case."""
    env = {**os.environ, "DEMBODY_SERIAL_BELOW": "0"}
    return subprocess.run([sys.executable, "-m", "dembody.cli", *args], capture_output=True, text=True, timeout=600,
                          env=env)


def final_state(out: Path) -> dict:
    ckpts = sorted((out / "checkpoints").glob("checkpoint_*.npz"))
    return read_checkpoint(ckpts[-1])


def test_run_writes_vtk_series_timeseries_and_checkpoints(tmp_path):
    """`dembody run` writes a ParaView collection of .vtu files readable by a VTK reader, the CSV and
    checkpoints; the particle count in the files matches the case."""
    case = write_case(tmp_path, SMALL_CASE)
    result = CliRunner().invoke(app, ["run", str(case), "--out", str(tmp_path / "out"), "--quiet"])
    assert result.exit_code == 0, result.output
    out = tmp_path / "out"
    entries = read_collection(out / "particles.pvd")
    assert [round(t, 6) for t, _ in entries] == [0.0, 0.01, 0.02, 0.03, 0.04]
    mesh = meshio.read(out / entries[-1][1])
    assert len(mesh.points) == 300
    assert np.all(mesh.point_data["radius"] >= 0.0015 - 1e-12)
    rows = (out / "timeseries.csv").read_text().strip().splitlines()
    assert rows[0].startswith("time_s,step,particles,kinetic_energy_J,translational_energy_J,rotational_energy_J,"
                              "max_overlap_ratio,contacts,neighbour_rebuilds,deleted_mass_kg,inserted_mass_kg")
    assert len(rows) == 1 + 5
    assert len(list((out / "checkpoints").glob("*.npz"))) == 2  # t = 0.02 and the end


def test_restart_in_new_process_resumes_exactly(tmp_path):
    """2N steps in one go equal N steps + checkpoint + N steps in a new process, bit for bit."""
    case = write_case(tmp_path, SMALL_CASE)
    full = dembody("run", str(case), "--out", str(tmp_path / "full"), "--quiet", "--threads", "2")
    assert full.returncode == 0, full.stderr
    half = dembody("run", str(case), "--out", str(tmp_path / "split"), "--quiet", "--until", "0.015", "--threads", "2")
    assert half.returncode == 0, half.stderr
    rest = dembody("run", str(case), "--out", str(tmp_path / "split"), "--quiet", "--restart", "--threads", "2")
    assert rest.returncode == 0, rest.stderr
    assert "resumed from checkpoint_000000300" in rest.stdout
    a, b = final_state(tmp_path / "full"), final_state(tmp_path / "split")
    assert int(a["step_count"]) == int(b["step_count"]) == 800
    for key in ("particles/position", "particles/velocity", "particles/angular_velocity", "lists/pair_hist"):
        np.testing.assert_array_equal(a[key], b[key])
    assert np.abs(a["particles/velocity"]).max() > 0.0  # the bed is still moving: a real comparison
    # The split run's time series continues without gaps or repeats.
    times = [float(r.split(",")[0]) for r in (tmp_path / "split" / "timeseries.csv").read_text().splitlines()[1:]]
    assert times == pytest.approx([0.0, 0.01, 0.015, 0.02, 0.03, 0.04])


def test_same_input_same_result_for_one_and_two_threads(tmp_path):
    """Each particle's loads are summed in a fixed order, so the thread count does not change the result."""
    case = write_case(tmp_path, {**SMALL_CASE, "time": {"step": 5e-5, "end": 0.01}})
    for threads in ("1", "2"):
        r = dembody("run", str(case), "--out", str(tmp_path / threads), "--quiet", "--threads", threads)
        assert r.returncode == 0, r.stderr
    a, b = final_state(tmp_path / "1"), final_state(tmp_path / "2")
    np.testing.assert_array_equal(a["particles/position"], b["particles/position"])


def bad(tmp_path, change, *expected_fragments, out_name="out"):
    """Apply `change` to a copy of the small case, run it, and check the error and that nothing was written."""
    case = yaml.safe_load(yaml.safe_dump(SMALL_CASE))
    change(case)
    path = write_case(tmp_path, case)
    out = tmp_path / out_name
    result = CliRunner().invoke(app, ["run", str(path), "--out", str(out), "--quiet"])
    assert result.exit_code == 2, result.output
    for fragment in expected_fragments:
        assert fragment in result.output, result.output
    assert not out.exists()
    return result.output


def test_unknown_field_is_named(tmp_path):
    bad(tmp_path, lambda c: c["time"].update(stepp=1e-5), "time.stepp", "unknown field")


def test_negative_diameter_is_refused(tmp_path):
    bad(tmp_path, lambda c: c["particles"][0]["size"].update(min_diameter=-0.001),
        "particles.0.size.uniform.min_diameter", "-0.001", "greater than 0")


def test_friction_out_of_range_is_refused(tmp_path):
    bad(tmp_path, lambda c: c["materials"]["pvc"].update(friction=12.0), "materials.pvc.friction", "12.0",
        "less than or equal to 10")


def test_missing_material_is_named(tmp_path):
    bad(tmp_path, lambda c: c["walls"][0].update(material="glass"), "'glass' is not defined", "pvc, steel")


def test_step_above_critical_estimate_is_refused(tmp_path):
    bad(tmp_path, lambda c: c["time"].update(step=5e-4), "above the critical estimate", "suggested dt")


def test_unwritable_output_folder_is_refused(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    case = write_case(tmp_path, SMALL_CASE)
    result = CliRunner().invoke(app, ["run", str(case), "--out", str(blocker / "out"), "--quiet"])
    assert result.exit_code == 2
    assert "cannot be written" in result.output
    assert blocker.read_text() == "not a folder"


def test_existing_run_is_not_overwritten_without_asking(tmp_path):
    case = write_case(tmp_path, {**SMALL_CASE, "time": {"step": 5e-5, "end": 0.005}})
    out = tmp_path / "out"
    assert CliRunner().invoke(app, ["run", str(case), "--out", str(out), "--quiet"]).exit_code == 0
    before = (out / "timeseries.csv").read_text()
    result = CliRunner().invoke(app, ["run", str(case), "--out", str(out), "--quiet"])
    assert result.exit_code == 2 and "already holds a run" in result.output
    assert (out / "timeseries.csv").read_text() == before


def test_toml_case_is_accepted(tmp_path):
    """The same case as TOML validates to the same model."""
    from dembody.io.case import load_case, parse_case

    toml_text = """
name = "toml_case"
[domain]
min = [0.0, 0.0, 0.0]
max = [0.03, 0.03, 0.1]
[materials.pvc]
preset = "pvc"
[time]
step = 5e-5
end = 0.01
"""
    path = tmp_path / "case.toml"
    path.write_text(toml_text)
    case = load_case(path)
    assert case.name == "toml_case" and case.time.step == 5e-5
    assert parse_case(case.model_dump()) == case


def test_friction_convention_reaches_the_engine(tmp_path):
    """contact.friction_convention in a case file sets the engine's convention; a bad one is named."""
    from dembody.io.build import build_simulation
    from dembody.io.case import parse_case

    case = parse_case({**SMALL_CASE, "contact": {"rolling": "epsd2", "friction_convention": "liggghts"}})
    sim = build_simulation(case, insert=False)
    assert sim.contact.friction_convention == "liggghts"
    assert sim.friction_convention != build_simulation(parse_case(SMALL_CASE), insert=False).friction_convention
    bad(tmp_path, lambda c: c.update(contact={"friction_convention": "edem"}), "contact.friction_convention",
        "'edem' is unknown; allowed: dembody, liggghts")
