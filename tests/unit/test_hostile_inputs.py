"""Hostile input, one representative case per defect class (issue 19): every one is refused with a
clear error naming the field, the value and the allowed range, before anything is written (the
output folder is not created), and `dembody check` reports every problem of a case, not only the
first, including the machine, its variable map and the coupling."""

from __future__ import annotations

import copy
import struct
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dembody.cli import app
from dembody.geometry.mesh import MeshError, box, load_stl
from dembody.io.case import load_case, parse_case
from dembody.io.check import CaseCheckError, check_case
from dembody.io.limits import MAX_MACHINE_SUBSTEPS, MAX_STEPS_PER_RUN, MEMORY_ENV, estimate_memory
from dembody.io.schema import MAX_DOCUMENT_DEPTH, CaseError, read_document
from tests.conftest import small_bed_case

BED = small_bed_case("bed", count=20, seed=3, step=2.5e-5, end=0.01,
                     output={"interval": 0.005})  # below the sticking limit of the 3 mm grains: no warning

PENDULUM = yaml.safe_load((Path(__file__).resolve().parents[2] / "cases" / "pendulum_impact.yaml").read_text())
FMU_MAP = {"bodies": {"bob": {"inputs": {"force_x": "force_x", "force_y": "force_y", "torque_z": "torque_z"},
                              "outputs": {"position_x": "x", "position_y": "y", "angle_z": "phi"}}}}


def changed(base: dict, change) -> dict:
    case = copy.deepcopy(base)
    change(case)
    return case


def refused_by_run(tmp_path: Path, case: dict, *fragments: str, args: tuple[str, ...] = ()) -> str:
    """`dembody run` on `case` exits 2 naming every fragment, and leaves no output folder."""
    path = tmp_path / "case.yaml"
    path.write_text(yaml.safe_dump(case))
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["run", str(path), "--out", str(out), "--quiet", *args])
    assert result.exit_code == 2, result.output
    for fragment in fragments:
        assert fragment in result.output, result.output
    assert not out.exists()
    return result.output


def refused(case: dict, *fragments: str) -> str:
    with pytest.raises(CaseError) as err:
        parse_case(case)
    for fragment in fragments:
        assert fragment in str(err.value), str(err.value)
    return str(err.value)


# ---------------------------------------------------------------- numbers: finite and physical
@pytest.mark.parametrize("change, fragments", [
    (lambda c: c["materials"]["pvc"].update(density=1e300),
     ("materials.pvc.density = 1e+300", "allowed: >= 1 and <= 100000")),
    (lambda c: c["particles"][0]["size"].update(max_diameter=float("inf")),
     ("particles.0.size.uniform.max_diameter = inf", "allowed: a finite number >= 1e-06 and <= 10")),
    (lambda c: c["particles"][0]["size"].update(min_diameter=1e-300),
     ("particles.0.size.uniform.min_diameter = 1e-300", "allowed: >= 1e-06 and <= 10 m")),
    (lambda c: c.update(gravity=[0.0, 0.0, float("nan")]), ("gravity.2 = nan", "finite number")),
    (lambda c: c["walls"][0].update(motion={"velocity": [float("nan"), 0, 0]}),
     ("walls.0.box.motion.velocity.0 = nan", "finite")),
    (lambda c: c["output"].update(interval=float("inf")), ("output.interval = inf", "allowed: a finite number")),
])
def test_infinite_huge_tiny_and_nan_numbers_are_refused(tmp_path, change, fragments):
    refused_by_run(tmp_path, changed(BED, change), *fragments)


def test_huge_pendulum_is_refused(tmp_path):
    case = changed(PENDULUM, lambda c: c["machine"].update(length=1e300))
    refused_by_run(tmp_path, case, "machine.pendulum.length = 1e+300", "allowed: > 0 and <= 10000")


def test_zero_directions_and_wrong_lengths_are_refused(tmp_path):
    case = changed(BED, lambda c: c["walls"].append({"type": "plane", "material": "steel", "point": [0, 0, 0],
                                                      "normal": [0.0, 0.0, 0.0]}))
    refused_by_run(tmp_path, case, "walls.1.plane.normal = [0.0, 0.0, 0.0]", "a direction must not be zero")
    refused(changed(PENDULUM, lambda c: c["machine"].update(axis=[0, 0, 0])), "machine.pendulum.axis",
            "must not be zero")
    refused(changed(BED, lambda c: c.update(gravity=[0.0, 0.0, -9.81, 1.0])), "gravity", "at most 3 items")


def test_booleans_are_not_numbers_and_numbers_not_booleans(tmp_path):
    refused_by_run(tmp_path, changed(BED, lambda c: c["time"].update(step=True)), "time.step = True",
                   "a boolean (True) is not a number")
    refused(changed(BED, lambda c: c["output"].update(vtk=1)), "output.vtk = 1", "a number (1) is not a boolean")
    refused(changed(BED, lambda c: c.update(gravity=[0, 0, False])), "gravity.2 = False: a boolean (False) is not a number")


# ---------------------------------------------------------------- what a case may allocate
def test_particle_counts_masses_and_fill_heights_that_ask_for_terabytes_are_refused(tmp_path):
    huge_count = changed(BED, lambda c: c["particles"][0].update(count=900_000_000))
    refused_by_run(tmp_path, huge_count, "the case would need about", "TB", "allowed: at most")
    huge_mass = changed(BED, lambda c: c["particles"][0].update(count=None, mass=1e9))
    refused(huge_mass, "particles", "allowed: at most")
    tall = changed(BED, lambda c: c.update(domain={"min": [0, 0, 0], "max": [1000, 1000, 1000]})
                   or c["particles"][0].update(count=None, fill_height=500.0,
                                               region={"type": "box", "min": [0, 0, 0], "max": [1000, 1000, 1000]}))
    refused(tall, "the case would need about")


def test_memory_cap_from_the_case_or_the_environment(monkeypatch):
    case = parse_case(BED)
    need = estimate_memory(case).total_bytes
    assert 20 * 1024 < need < 1e6  # 20 particles of about 2 kB, their pairs and the packing grid
    refused(changed(BED, lambda c: c.update(limits={"max_memory_bytes": int(need // 2)})),
            "the case would need about", "cap from limits.max_memory_bytes")
    monkeypatch.setenv(MEMORY_ENV, str(int(need // 2)))
    refused(BED, f"cap from {MEMORY_ENV}")
    assert parse_case(changed(BED, lambda c: c.update(limits={"max_memory_bytes": int(2 * need)})))
    monkeypatch.setenv(MEMORY_ENV, "lots")
    refused(BED, f"{MEMORY_ENV} = 'lots' is invalid")


def test_steps_per_run_output_interval_and_machine_step_are_bounded(tmp_path):
    refused_by_run(tmp_path, changed(BED, lambda c: c["time"].update(step=1e-300)),
                   "time.end = 0.01: time.end / time.step = 1e+298 steps", f"at most {MAX_STEPS_PER_RUN:.3g} steps")
    refused(changed(BED, lambda c: c["output"].update(checkpoint_interval=1e300)), "output.checkpoint_interval = 1e+300",
            "allowed: > 0 and <= 1e+09")
    refused(changed(PENDULUM, lambda c: c["machine"]["integrator"].update(step=1e-300)),
            "machine.pendulum.integrator.step = 1e-300", "allowed: >= 1e-12")
    refused(changed(PENDULUM, lambda c: c["machine"]["integrator"].update(step=1e-11)),
            "machine.integrator.step = 1e-11", "integrator steps per machine step",
            f"allowed: at most {MAX_MACHINE_SUBSTEPS:.3g}")


def test_until_inf_nan_and_empty_out_are_refused(tmp_path):
    refused_by_run(tmp_path, BED, "--until = inf is invalid; allowed: a finite time > 0 s", args=("--until", "inf"))
    refused_by_run(tmp_path, BED, "--until = nan", args=("--until", "nan"))
    refused_by_run(tmp_path, BED, "--until = 1e+300: --until / time.step", args=("--until", "1e300"))
    path = tmp_path / "case.yaml"
    result = CliRunner().invoke(app, ["run", str(path), "--out", "", "--quiet"])
    assert result.exit_code == 2 and "--out = '': an output folder is required" in result.output


def test_positions_and_regions_outside_the_domain_are_refused():
    refused(changed(BED, lambda c: c.update(spheres=[{"material": "pvc", "position": [0.5, 0.01, 0.01],
                                                      "diameter": 0.004}])),
            "spheres.0.position = [0.5, 0.01, 0.01]: outside the domain")
    refused(changed(BED, lambda c: c["particles"][0]["region"].update(max=[0.03, 0.03, 0.5])),
            "particles.0.region", "reach outside the domain")


# ---------------------------------------------------------------- documents
def test_deep_nesting_and_alias_bombs_are_refused_quickly(tmp_path):
    """A 5,000-level nesting and an alias bomb of 10^12 nodes are refused with the limit named; without
    the limits the bomb could not even be expanded (so no timer is needed to show that it was not)."""
    deep = tmp_path / "deep.yaml"
    deep.write_text("a: " + "[" * 5000 + "]" * 5000 + "\n")
    bomb = tmp_path / "bomb.yaml"
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 10) + "]" for k in range(1, 12)]
    bomb.write_text("\n".join(lines) + "\n")
    deep_toml = tmp_path / "deep.toml"
    deep_toml.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    for path, message in ((deep, f"nested deeper than {MAX_DOCUMENT_DEPTH} levels"),
                          (bomb, "aliases expand to more than"), (deep_toml, "nested")):
        with pytest.raises(CaseError, match=message):
            read_document(path)
    result = CliRunner().invoke(app, ["run", str(bomb), "--out", str(tmp_path / "out"), "--quiet"])
    assert result.exit_code == 2 and "alias bomb" in result.output and not (tmp_path / "out").exists()


# ---------------------------------------------------------------- meshes
def test_truncated_binary_stl_is_refused(tmp_path):
    good = tmp_path / "box.stl"
    box((0.1, 0.1, 0.1)).save_stl(good)
    assert load_stl(good).triangle_count == 12
    data = good.read_bytes()
    cut = tmp_path / "cut.stl"
    cut.write_bytes(data[:-30])
    with pytest.raises(MeshError, match=r"is truncated: its header gives 12 triangles \(684 bytes\), the file has 654"):
        load_stl(cut)
    lying = tmp_path / "lying.stl"
    lying.write_bytes(data[:80] + struct.pack("<I", 10**6) + data[84:])
    with pytest.raises(MeshError, match="header gives 1000000 triangles"):
        load_stl(lying)


# ---------------------------------------------------------------- dembody check
def write(tmp_path: Path, case: dict, name: str = "case.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(case))
    return path


def test_check_reports_every_problem_of_the_built_parts(tmp_path):
    """A rectangle whose u axis is its normal, a missing STL, a truncated STL and a missing FMU: the
    case is valid field by field, and `dembody check` names all four (exit code 2)."""
    good = tmp_path / "box.stl"
    box((0.02, 0.02, 0.02)).save_stl(good)
    (tmp_path / "cut.stl").write_bytes(good.read_bytes()[:-10])
    case = changed(PENDULUM, lambda c: c.update(
        walls=[{"type": "rectangle", "material": "steel", "center": [0, 0, 0], "normal": [0, 0, 1],
                "u_axis": [0, 0, 1], "size_u": 0.1, "size_v": 0.1}],
        machine={"type": "fmu", "fmu": "nowhere.fmu", "variables": FMU_MAP}))
    case["bodies"].append({"name": "lid", "material": "steel", "position": [0, 2, 0],
                           "meshes": [{"type": "stl", "path": "missing.stl"}, {"type": "stl", "path": "cut.stl"}]})
    path = write(tmp_path, case)
    with pytest.raises(CaseCheckError) as err:
        check_case(path)
    problems = err.value.problems
    assert len(problems) == 4, problems
    assert problems[0].startswith("walls.0 ('rectangle'): ")
    assert "bodies.1 ('lid').meshes.0: STL file" in problems[1] and "does not exist" in problems[1]
    assert "bodies.1 ('lid').meshes.1: " in problems[2] and "is truncated" in problems[2]
    assert problems[3].startswith("machine: FMU file") and "nowhere.fmu' does not exist" in problems[3]
    result = CliRunner().invoke(app, ["check", str(path)])
    assert result.exit_code == 2 and "4 problems" in result.output and "nowhere.fmu" in result.output


def test_check_reports_every_schema_problem(tmp_path):
    case = changed(BED, lambda c: c["materials"]["pvc"].update(density=1e300) or c["time"].update(step=True)
                   or c["walls"][0].update(max=[0.03, 0.03, float("inf")]))
    with pytest.raises(CaseCheckError) as err:
        check_case(write(tmp_path, case))
    text = "\n".join(err.value.problems)
    assert len(err.value.problems) == 3, text
    for fragment in ("materials.pvc.density = 1e+300", "time.step = True", "walls.0.box.max.2 = inf"):
        assert fragment in text


def test_check_builds_a_good_case_without_stepping(tmp_path):
    report = check_case(write(tmp_path, BED))
    assert report.particles == 20 and report.wall_primitives > 0 and report.machine is None
    result = CliRunner().invoke(app, ["check", str(write(tmp_path, PENDULUM, "pendulum.yaml"))])
    assert result.exit_code == 0, result.output
    assert "2 particles" in result.output and "machine MachinePendulum" in result.output


def test_check_builds_the_machine_the_fmu_and_the_coupling(tmp_path):
    """A zip that is not an FMU, and with a real FMU a variable map naming variables it lacks and a
    coupling naming a body the case lacks: each fails at check."""
    from dembody.fmi import build_fmu

    not_fmu = tmp_path / "notes.fmu"
    with zipfile.ZipFile(not_fmu, "w") as f:
        f.writestr("readme.txt", "hello")
    case = changed(PENDULUM, lambda c: c.update(machine={"type": "fmu", "fmu": "notes.fmu", "variables": FMU_MAP}))
    with pytest.raises(CaseCheckError, match="is not an FMU: the archive has no modelDescription.xml"):
        check_case(write(tmp_path, case))
    fmu = build_fmu("pendulum", tmp_path / "fmus")
    good = changed(PENDULUM, lambda c: c.update(machine={"type": "fmu", "fmu": str(fmu), "variables": FMU_MAP}))
    assert check_case(write(tmp_path, good)).machine == "MachineFmu"
    wrong_map = copy.deepcopy(good)
    wrong_map["machine"]["variables"]["bodies"]["bob"]["outputs"]["angle_z"] = "theta"
    with pytest.raises(CaseCheckError, match=r"variables.bodies.bob.outputs.angle_z = 'theta'"):
        check_case(write(tmp_path, wrong_map))
    wrong_body = changed(good, lambda c: c.update(coupling={"bodies": {"bob": "arm"}}))
    with pytest.raises(CaseCheckError, match="coupling: "):
        check_case(write(tmp_path, wrong_body))


def test_load_case_refuses_before_anything_is_built(tmp_path):
    """The memory estimate needs no allocation: a case asking for 1e9 particles (about 1.5 TB) is
    refused by the estimate's CaseError, not by a MemoryError of an attempt to build it."""
    with pytest.raises(CaseError, match="the case would need about"):
        load_case(write(tmp_path, changed(BED, lambda c: c["particles"][0].update(count=1_000_000_000))))
    assert np.isfinite(estimate_memory(parse_case(BED)).total_bytes)
