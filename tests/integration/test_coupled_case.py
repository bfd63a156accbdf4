"""Coupled runs from case files: the pendulum impact with the built-in machine and with the pendulum
FMU, and an FMU that fails in doStep (the run stops cleanly, outputs so far kept)."""

import csv
import json
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from dembody.cli import app
from dembody.fmi.build import build_fmu

CASES = Path(__file__).resolve().parents[2] / "cases"


@pytest.fixture(scope="module")
def pendulum_fmu(tmp_path_factory):
    """The example pendulum FMU compiled from its C sources."""
    return build_fmu("pendulum", tmp_path_factory.mktemp("fmu"))


def fmu_case(fmu: Path, **parameters) -> dict:
    case = yaml.safe_load((CASES / "pendulum_impact.yaml").read_text())
    case["machine"] = {
        "type": "fmu", "fmu": str(fmu), "interface": "co-simulation",
        "parameters": {"L": 1.0, "m": 64.2236, "g": 9.81, "phi0": 1.5707963267948966, "cs_step": 1e-5, **parameters},
        "variables": {"bodies": {"bob": {
            "inputs": {"force_x": "force_x", "force_y": "force_y", "torque_z": "torque_z"},
            "outputs": {"position_x": "x", "position_y": "y", "position_z": {"offset": 0.0},
                        "velocity_x": "vx", "velocity_y": "vy", "angular_velocity_z": "omega"}}}},
    }
    return case


def run(tmp_path, case: dict, name: str):
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(case))
    return CliRunner().invoke(app, ["run", str(path), "--out", str(tmp_path / name), "--quiet"])


def final_kinetic_energy(out: Path) -> float:
    rows = list(csv.DictReader(open(out / "timeseries.csv")))
    return float(rows[-1]["kinetic_energy_J"])


def test_pendulum_impact_case_with_builtin_and_fmu_machine(tmp_path, pendulum_fmu):
    """`dembody run cases/pendulum_impact.yaml` and the same case with the co-simulation FMU: after
    the impact the particles carry m g L = 630.1 J within 0.5 % (Eq. 130), the same with both."""
    builtin = yaml.safe_load((CASES / "pendulum_impact.yaml").read_text())
    r1 = run(tmp_path, builtin, "builtin")
    assert r1.exit_code == 0, r1.output
    r2 = run(tmp_path, fmu_case(pendulum_fmu), "fmu")
    assert r2.exit_code == 0, r2.output
    e1, e2 = final_kinetic_energy(tmp_path / "builtin"), final_kinetic_energy(tmp_path / "fmu")
    assert e1 == pytest.approx(630.1, rel=5e-3)
    assert e2 == pytest.approx(e1, rel=1e-3)
    # The energy columns say what they hold: the machine's energy is m g L until the impact; the bob's
    # spin is in rotational_energy_J (2/5 r^2 / L^2 of its translational energy), not in the translation.
    rows = list(csv.DictReader(open(tmp_path / "builtin" / "timeseries.csv")))
    assert float(rows[0]["machine_energy_J"]) == pytest.approx(64.2236 * 9.81 * 1.0, rel=1e-9)
    fmu_rows = list(csv.DictReader(open(tmp_path / "fmu" / "timeseries.csv")))  # the FMU's output `energy`
    assert float(fmu_rows[0]["machine_energy_J"]) == pytest.approx(64.2236 * 9.81 * 1.0, rel=1e-9)
    before = next(r for r in rows if float(r["time_s"]) >= 0.5 - 1e-9)
    assert float(before["rotational_energy_J"]) == pytest.approx(0.4 * 0.125**2 * float(before["translational_energy_J"]),
                                                                 rel=1e-3)
    assert max(float(r["translational_energy_J"]) for r in rows) < 64.2236 * 9.81 * 1.0
    for r in rows:
        assert float(r["kinetic_energy_J"]) == float(r["translational_energy_J"]) + float(r["rotational_energy_J"])


def test_fmu_failing_in_do_step_stops_run_and_keeps_outputs(tmp_path, pendulum_fmu):
    """The FMU returns fmi2Error from doStep at t = 0.2 s: the run stops with a clear error naming
    the FMU and doStep, the time series up to then is kept and run.json says why."""
    result = run(tmp_path, fmu_case(pendulum_fmu, fail_at_time=0.2), "failing")
    assert result.exit_code == 2
    assert "fmi2DoStep" in result.output and "stopped at t = 0.2" in result.output
    out = tmp_path / "failing"
    rows = list(csv.DictReader(open(out / "timeseries.csv")))
    assert 0.15 <= float(rows[-1]["time_s"]) <= 0.2
    assert json.loads((out / "run.json").read_text())["status"].startswith("failed at t = 0.2")


def test_missing_fmu_file_is_a_clear_case_error(tmp_path):
    case = fmu_case(tmp_path / "nowhere.fmu")
    result = run(tmp_path, case, "missing")
    assert result.exit_code == 2
    assert "nowhere.fmu" in result.output
    assert not (tmp_path / "missing").exists()
