"""Example FMUs built from the C sources in dembody/fmi/sources (`dembody fmu build`): archive layout,
FMI 2.0 validity as FMPy checks it, and FMPy's own simulator (an importer independent of ours)
against the built-in models."""

from __future__ import annotations

import zipfile

import fmpy
import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from dembody.cli.fmu import app as fmu_app
from dembody.fmi.build import FmuBuildError, build_fmu, model_guid
from dembody.fmi.models import MODELS
from dembody.mbs import BodyLoad, FrequencyRamp, MachineMotorRotor, MachinePendulum
from dembody.mbs.integrators import IntegratorRK4


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmus_build")
    return {name: build_fmu(name, out) for name in MODELS}


def cli():
    root = typer.Typer()
    root.add_typer(fmu_app, name="fmu")  # as dembody/cli/main.py registers it

    @root.command()
    def version() -> None:
        pass

    return root


def test_fmu_build_command_writes_both_fmus(tmp_path):
    r = CliRunner().invoke(cli(), ["fmu", "build", "--out", str(tmp_path / "out")])
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in (tmp_path / "out").glob("*.fmu")) == ["dembody_motor_rotor.fmu",
                                                                        "dembody_pendulum.fmu"]
    assert not list((tmp_path / "out").glob(".*partial"))


def test_archive_layout_and_interfaces(fmus):
    """A standard FMU: modelDescription.xml + binaries/<platform>/<id>.so (+ sources/), FMI 2.0 with
    both co-simulation and model exchange, the GUID of the build."""
    for name, path in fmus.items():
        ident = MODELS[name].identifier
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
        assert {"modelDescription.xml", f"binaries/{fmpy.platform}/{ident}{fmpy.sharedLibraryExtension}"} <= names
        md = fmpy.read_model_description(str(path), validate=True, validate_variable_names=True,
                                         validate_model_structure=True)
        assert md.fmiVersion == "2.0" and md.coSimulation and md.modelExchange
        assert md.guid == model_guid(MODELS[name])
        assert len(md.derivatives) == 2


def test_fmpy_validation_finds_no_problem(fmus):
    from fmpy.validation import validate_fmu

    for path in fmus.values():
        assert validate_fmu(str(path)) == []


def test_bad_compiler_is_named(tmp_path):
    with pytest.raises(FmuBuildError, match="C compiler 'no-such-cc' not found"):
        build_fmu("pendulum", tmp_path, cc="no-such-cc")
    with pytest.raises(FmuBuildError, match="unknown example FMU 'crane'; allowed: pendulum, motor_rotor"):
        build_fmu("crane", tmp_path)
    r = CliRunner().invoke(cli(), ["fmu", "build", "--out", str(tmp_path), "--cc", "no-such-cc"])
    assert r.exit_code == 2 and "not found" in r.output


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_fmpy_simulator_matches_builtin_pendulum(fmus, fmi_type):
    """FMPy's simulate_fmu (its CVode for model exchange; our RK4 sub-steps for co-simulation) with a
    constant input force (force_x = 2 N, force_y = -1 N) gives the built-in MachinePendulum's angle within
    1e-4 rad over 3 s."""
    inputs = np.array([(0.0, 2.0, -1.0), (3.0, 2.0, -1.0)],
                      dtype=[("time", np.float64), ("force_x", np.float64), ("force_y", np.float64)])
    res = fmpy.simulate_fmu(str(fmus["pendulum"]), fmi_type=fmi_type, stop_time=3.0, output_interval=0.01,
                            relative_tolerance=1e-8, input=inputs, output=["phi"])
    ref = MachinePendulum(integrator=IntegratorRK4(step=1e-4))
    ref.initialize(0.0)
    ref.apply_loads({"bob": BodyLoad(force=[2.0, -1.0, 0.0])})
    phis = [ref.angle]
    for k in range(300):
        ref.step(k * 0.01, 0.01)
        phis.append(ref.angle)
    assert len(res) == 301
    assert np.max(np.abs(res["phi"] - np.array(phis))) < 1e-4


def test_fmpy_cosimulation_matches_builtin_motor(fmus):
    """FMPy's co-simulation of the motor FMU (ramp 0 -> 50 Hz in 1 s) gives MachineMotorRotor's speed curve
    within 1e-6 relative to the final speed (both RK4 with 1e-4 s steps)."""
    res = fmpy.simulate_fmu(str(fmus["motor_rotor"]), fmi_type="CoSimulation", stop_time=2.0, output_interval=0.01,
                            output=["omega"])
    ref = MachineMotorRotor(ramp=FrequencyRamp(50.0, 1.0), integrator=IntegratorRK4(step=1e-4))
    ref.initialize(0.0)
    w = [0.0]
    for k in range(200):
        ref.step(k * 0.01, 0.01)
        w.append(ref.signals()["rotor_speed_rad_per_s"])
    assert np.max(np.abs(res["omega"] - np.array(w))) < 1e-6 * w[-1]
