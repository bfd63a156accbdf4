"""FMI 3.0: the example FMUs built as FMI 3 from the same C sources (`dembody fmu build --fmi 3`),
valid as FMPy checks them, driven by `MachineFmu3` behind the same protocol and variable map as the
FMI 2.0 `MachineFmu`, and giving the same numbers as the FMI 2.0 builds.

Tolerance of the FMI 2 / FMI 3 comparisons: bit-identical. Both builds compile the same model
equations and the same RK4 sub-step code with the same flags, and model exchange runs the same
integrator of ours on the same derivatives, so not even round-off may differ."""

from __future__ import annotations

import json
import logging
import subprocess
import sys
import zipfile

import fmpy
import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from dembody.cli.fmu import app as fmu_app
from dembody.fmi import (
    FmuError,
    FmuVariableMapError,
    MachineFmu,
    MachineFmu3,
    build_fmu,
    open_fmu_machine,
)
from dembody.fmi.build import FmuBuildError, model_guid
from dembody.fmi.models import MODELS
from dembody.io.build import build_machine
from dembody.mbs import BodyLoad
from dembody.mbs.integrators import IntegratorRK4

PENDULUM_MAP = {"bodies": {"bob": {
    "inputs": {"force_x": "force_x", "force_y": "force_y", "torque_z": "torque_z"},
    "outputs": {"position_x": "x", "position_y": "y", "angle_z": "phi", "velocity_x": "vx", "velocity_y": "vy",
                "angular_velocity_z": "omega"}}}}
MOTOR_MAP = {"bodies": {"rotor": {"inputs": {"torque_z": "torque_z"},
                                  "outputs": {"angle_z": "theta", "angular_velocity_z": "omega"}}},
             "signals": ["motor_torque", "motor_speed", "power", "frequency"]}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """{(model, fmi_version): path} of both example FMUs in both FMI versions."""
    out = tmp_path_factory.mktemp("fmus3")
    return {(m, v): build_fmu(m, out, fmi_version=v) for m in MODELS for v in (2, 3)}


def cli():
    root = typer.Typer()
    root.add_typer(fmu_app, name="fmu")  # as dembody/cli/main.py registers it

    @root.command()
    def version() -> None:
        pass

    return root


# ------------------------------------------------------------------------------------ the builds
def test_fmi3_archives_are_valid_fmi3_with_the_fmi2_value_references(fmus):
    """FMPy reads and validates the FMI 3 description (schema, names, model structure) and finds no
    problem; both interfaces; the build's instantiation token; Float64 variables with the FMI 2
    value references, plus the independent `time`; binary in binaries/x86_64-linux; sources with
    buildDescription.xml."""
    from fmpy.validation import validate_fmu

    for name, spec in MODELS.items():
        path = fmus[(name, 3)]
        assert path.name == f"{spec.identifier}_fmi3.fmu"
        md = fmpy.read_model_description(str(path), validate=True, validate_variable_names=True,
                                         validate_model_structure=True)
        assert validate_fmu(str(path)) == []
        assert md.fmiVersion == "3.0" and md.coSimulation and md.modelExchange
        assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
        assert md.guid == model_guid(spec, 3) != model_guid(spec, 2)
        md2 = fmpy.read_model_description(str(fmus[(name, 2)]))
        vr2 = {v.name: (v.valueReference, v.causality) for v in md2.modelVariables}
        vr3 = {v.name: (v.valueReference, v.causality) for v in md.modelVariables if v.name != "time"}
        assert vr3 == vr2
        assert {v.type for v in md.modelVariables} == {"Float64"}
        time = [v for v in md.modelVariables if v.causality == "independent"]
        assert [v.name for v in time] == ["time"] and time[0].valueReference == len(spec.variables)
        assert [d.variable.name for d in md.derivatives] == [f"der_{s.name}" for s in spec.states()]
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
        assert {"modelDescription.xml", f"binaries/{fmpy.platform_tuple}/{spec.identifier}.so",
                "sources/buildDescription.xml", "sources/fmi3_framework.c", f"sources/{spec.source}"} <= names
        build = fmpy.read_model_description(str(path)).buildConfigurations
        assert build[0].modelIdentifier == spec.identifier


def test_build_command_writes_fmi3_and_both(tmp_path):
    r = CliRunner().invoke(cli(), ["fmu", "build", "--out", str(tmp_path / "three"), "--fmi", "3"])
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in (tmp_path / "three").glob("*.fmu")) == ["dembody_motor_rotor_fmi3.fmu",
                                                                          "dembody_pendulum_fmi3.fmu"]
    r = CliRunner().invoke(cli(), ["fmu", "build", "--out", str(tmp_path / "both"), "--fmi", "both", "-m", "pendulum"])
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in (tmp_path / "both").glob("*.fmu")) == ["dembody_pendulum.fmu",
                                                                         "dembody_pendulum_fmi3.fmu"]
    r = CliRunner().invoke(cli(), ["fmu", "build", "--out", str(tmp_path), "--fmi", "4"])
    assert r.exit_code == 2 and "--fmi = '4' is not known; allowed: 2, 3, both" in r.output
    with pytest.raises(FmuBuildError, match="fmi_version = 1 is not supported; allowed: 2, 3"):
        build_fmu("pendulum", tmp_path, fmi_version=1)


# ------------------------------------------------------------------------- FMI 3 = FMI 2, bitwise
def _run(machine, body, load, n, dt):
    """All body-state arrays (n+1, 13) and the final signals, exchanging the load every step."""
    with machine:
        machine.initialize(0.0)
        out = []
        for k in range(n + 1):
            s = machine.body_states()[body]
            out.append(np.concatenate([s.position, s.quaternion, s.velocity, s.angular_velocity]))
            if k < n:
                machine.apply_loads({body: load})
                machine.step(k * dt, dt)
        return np.array(out), machine.signals()


@pytest.mark.parametrize("interface", ["co-simulation", "model-exchange"])
def test_pendulum_fmi3_equals_fmi2_to_the_bit(fmus, interface):
    """Pendulum FMU, force (5, -3, 0) N and torque 0.4 N m at the bob, m = 2 kg, 2 s at dt = 1e-3 s
    (co-simulation: RK4 sub-steps of 1e-4 s inside; model exchange: our RK4 with 1e-4 s): the FMI 3
    build gives the FMI 2 build's body states and signals bit for bit, and really swings."""
    load = BodyLoad(force=[5.0, -3.0, 0.0], torque=[0.0, 0.0, 0.4])
    runs = []
    for version, cls in ((2, MachineFmu), (3, MachineFmu3)):
        integ = IntegratorRK4(step=1e-4) if interface == "model-exchange" else None
        m = open_fmu_machine(fmus[("pendulum", version)], PENDULUM_MAP, interface, parameters={"m": 2.0},
                             integrator=integ)
        assert type(m) is cls and m.interface == interface
        runs.append(_run(m, "bob", load, 2000, 1e-3))
    (s2, sig2), (s3, sig3) = runs
    assert np.ptp(s2[:, 0]) > 1.0
    assert np.array_equal(s2, s3)
    assert sig3 == sig2 and set(sig3) == {"phi", "omega", "x", "y", "vx", "vy", "energy"}


@pytest.mark.parametrize("interface", ["co-simulation", "model-exchange"])
def test_motor_fmi3_equals_fmi2_to_the_bit(fmus, interface):
    """Motor FMU, ramp 0 -> 50 Hz in 1 s, load torque -1.5 N m, 1.5 s at dt = 1e-3 s: rotor states and
    the motor signals of the FMI 3 build equal the FMI 2 build's bit for bit."""
    load = BodyLoad(torque=[0.0, 0.0, -1.5])
    runs = [_run(open_fmu_machine(fmus[("motor_rotor", v)], MOTOR_MAP, interface,
                                  integrator=IntegratorRK4(step=1e-4) if interface == "model-exchange" else None),
                 "rotor", load, 1500, 1e-3) for v in (2, 3)]
    (s2, sig2), (s3, sig3) = runs
    assert s2[-1, 12] > 20.0  # the rotor runs up
    assert np.array_equal(s2, s3) and sig3 == sig2


def test_fmpy_simulator_runs_the_fmi3_builds_like_the_fmi2_ones(fmus):
    """FMPy's own importer (independent of ours) on the FMI 3 pendulum: co-simulation gives the FMI 2
    build's result bit for bit; model exchange (FMPy's CVode) agrees within 1e-6 rad over 2 s."""
    kw = dict(stop_time=2.0, output_interval=0.01, output=["phi"], relative_tolerance=1e-10)
    cs2 = fmpy.simulate_fmu(str(fmus[("pendulum", 2)]), fmi_type="CoSimulation", **kw)
    cs3 = fmpy.simulate_fmu(str(fmus[("pendulum", 3)]), fmi_type="CoSimulation", **kw)
    me3 = fmpy.simulate_fmu(str(fmus[("pendulum", 3)]), fmi_type="ModelExchange", **kw)
    assert len(cs3) == len(cs2) == 201
    assert np.array_equal(cs3["phi"], cs2["phi"])
    assert np.max(np.abs(me3["phi"] - cs2["phi"])) < 1e-6


# ------------------------------------------------------------------------------ machine behaviour
def test_case_section_picks_fmi3_by_the_model_description(fmus):
    """A `machine: {type: fmu}` section with an FMI 3 archive builds a MachineFmu3; the FMI 2 archive a
    MachineFmu; each class refuses the other version with a message naming both."""
    for version, cls in ((2, MachineFmu), (3, MachineFmu3)):
        spec = {"type": "fmu", "fmu": fmus[("pendulum", version)].name, "interface": "model-exchange",
                "parameters": {"L": 0.5}, "integrator": {"method": "rk4", "step": 1e-4}, "variables": PENDULUM_MAP}
        with build_machine(spec, fmus[("pendulum", version)].parent) as m:
            assert type(m) is cls
            m.initialize(0.0)
            assert m.body_states()["bob"].position == pytest.approx([0.5, 0.0, 0.0], abs=1e-15)
    with pytest.raises(FmuError, match=r"is FMI 3\.0; MachineFmu takes FMI 2\.0 FMUs"):
        MachineFmu(fmus[("pendulum", 3)], PENDULUM_MAP)
    with pytest.raises(FmuError, match=r"is FMI 2\.0; MachineFmu3 takes FMI 3\.0 FMUs"):
        MachineFmu3(fmus[("pendulum", 2)], PENDULUM_MAP)


def test_missing_and_wrong_variables_of_an_fmi3_fmu_are_named(fmus):
    """The checked variable map on an FMI 3 FMU: a name it lacks (with a suggestion and the inputs
    there), the independent `time` as an output, and a parameter name it lacks; every problem listed."""
    bad = {"bodies": {"bob": {"inputs": {"force_x": "Fx"}, "outputs": {"angle_z": "theta", "position_x": "time"}}}}
    with pytest.raises(FmuVariableMapError) as err:
        MachineFmu3(fmus[("pendulum", 3)], bad)
    msg = str(err.value)
    assert "variable map does not fit FMU 'dembody_pendulum' (dembody_pendulum_fmi3.fmu)" in msg
    assert ("variables.bodies.bob.inputs.force_x = 'Fx': FMU 'dembody_pendulum' (dembody_pendulum_fmi3.fmu) has no "
            "variable of that name") in msg
    assert "(inputs there: force_x, force_y, torque_z)" in msg
    assert "variables.bodies.bob.outputs.angle_z = 'theta'" in msg
    assert ("variables.bodies.bob.outputs.position_x = 'time': that variable has causality 'independent'; body "
            "states come from variables of causality 'output' or 'local'") in msg
    with pytest.raises(FmuError, match=r"parameters\.mass: FMU 'dembody_pendulum' \(dembody_pendulum_fmi3\.fmu\) "
                                       r"has no variable of that name"):
        MachineFmu3(fmus[("pendulum", 3)], PENDULUM_MAP, parameters={"mass": 2.0})


def test_fmi3_fmu_failing_in_do_step_is_named_and_logged(fmus, caplog):
    """fail_at_time = 0.05 s: fmi3DoStep returns fmi3Error; the error names the call, the step and quotes
    the FMU's message, which reaches python logging with the instance name; the machine refuses to go
    on; model exchange fails in fmi3GetContinuousStateDerivatives the same way."""
    caplog.set_level(logging.INFO, logger="dembody.fmi")
    with MachineFmu3(fmus[("pendulum", 3)], PENDULUM_MAP, parameters={"fail_at_time": 0.05}, logging_on=True,
                     instance_name="pend3") as m:
        m.initialize(0.0)
        for k in range(49):
            m.step(k * 1e-3, 1e-3)
        with pytest.raises(FmuError) as err:
            m.step(0.049, 1e-3)
        msg = str(err.value)
        assert "FMU 'dembody_pendulum' (dembody_pendulum_fmi3.fmu): fmi3DoStep from t = 0.049 s by dt = 0.001 s" in msg
        assert "returned fmi3Error" in msg and "reaches fail_at_time = 0.05 s" in msg
        with pytest.raises(FmuError, match="failed earlier"):
            m.step(0.05, 1e-3)
    texts = [r.getMessage() for r in caplog.records if r.name == "dembody.fmi"]
    assert any("pend3" in t and "fmi3InstantiateCoSimulation" in t for t in texts)
    assert any("pend3" in t and "fail_at_time" in t for t in texts)
    with MachineFmu3(fmus[("pendulum", 3)], PENDULUM_MAP, "model-exchange", parameters={"fail_at_time": 0.01}) as m:
        m.initialize(0.0)
        with pytest.raises(FmuError, match=r"fmi3GetContinuousStateDerivatives at t = 0.01 s returned fmi3Error"):
            for k in range(20):
                m.step(k * 1e-3, 1e-3)


def test_fmi3_token_mismatch_fails_instantiation_and_cleans_up(fmus, tmp_path):
    bad = tmp_path / "bad_token.fmu"
    with zipfile.ZipFile(fmus[("pendulum", 3)]) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                start = text.index('instantiationToken="') + 20
                end = text.index('"', start)
                data = (text[:start] + "{00000000-0000-0000-0000-000000000000}" + text[end:]).encode()
            dst.writestr(item, data)
    m = MachineFmu3(bad, PENDULUM_MAP)
    with pytest.raises(FmuError, match="fmi3InstantiateCoSimulation failed.*instantiationToken .* does not match"):
        m.initialize(0.0)
    assert not m.instantiated and m.extracted_folder is None


_RESTORE = """
import sys, fmpy
from fmpy.fmi3 import FMU3Slave
path, unzip, blob = sys.argv[1], sys.argv[2], bytes.fromhex(sys.stdin.read())
md = fmpy.read_model_description(path)
fmpy.extract(path, unzipdir=unzip)
fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier)
fmu.instantiate()
fmu.enterInitializationMode()
fmu.exitInitializationMode()
fmu.setFMUState(fmu.deserializeFMUState(blob))
for k in range(500, 1000):
    fmu.doStep(k * 1e-3, 1e-3)
print(repr(fmu.getFloat64([{vr}])[0]))
"""


def test_fmi3_state_serializes_without_pointers_and_restores_in_a_fresh_process(fmus, tmp_path):
    """fmi3GetFMUState + fmi3SerializeFMUState after 0.5 s, restored with fmi3DeserializeFMUState in a new
    python process and stepped on for 0.5 s: the angle equals an uninterrupted run's to the bit."""
    from fmpy.fmi3 import FMU3Slave

    path = fmus[("pendulum", 3)]
    md = fmpy.read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}["phi"]
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(path), unzipdir=str(tmp_path / "a")),
                    modelIdentifier="dembody_pendulum")
    fmu.instantiate()
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for k in range(500):
        fmu.doStep(k * 1e-3, 1e-3)
    state = fmu.getFMUState()
    blob = fmu.serializeFMUState(state)
    fmu.freeFMUState(state)
    for k in range(500, 1000):
        fmu.doStep(k * 1e-3, 1e-3)
    phi = fmu.getFloat64([vr])[0]
    fmu.terminate()
    fmu.freeInstance()
    proc = subprocess.run([sys.executable, "-c", _RESTORE.replace("{vr}", str(vr)), str(path), str(tmp_path / "b")],
                          input=bytes(blob).hex(), capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert float(proc.stdout.strip()) == phi and abs(phi) > 0.1


def test_machine_fmu3_saves_and_restores_the_fmu_state(fmus):
    """MachineFmu3.fmu_state_bytes after 0.3 s, 0.3 s more, then set_fmu_state_bytes and the same 0.3 s
    again (co-simulation): the body state equals the first continuation's bit for bit; a restored
    state in a second instance gives the same; garbage is refused with the FMU's message."""
    load = BodyLoad(force=[2.0, -1.0, 0.0])
    with MachineFmu3(fmus[("pendulum", 3)], PENDULUM_MAP) as a, MachineFmu3(fmus[("pendulum", 3)], PENDULUM_MAP) as b:
        a.initialize(0.0)
        b.initialize(0.0)
        a.apply_loads({"bob": load})
        b.apply_loads({"bob": load})
        for k in range(300):
            a.step(k * 1e-3, 1e-3)
        blob = a.fmu_state_bytes()
        for k in range(300, 600):
            a.step(k * 1e-3, 1e-3)
        first = a.body_states()["bob"].position.copy()
        for m in (a, b):
            m.set_fmu_state_bytes(blob)
            for k in range(300, 600):
                m.step(k * 1e-3, 1e-3)
            assert np.array_equal(m.body_states()["bob"].position, first)
        with pytest.raises(FmuError, match="fmi3DeserializeFMUState.*not a serialized state of dembody_pendulum"):
            b.set_fmu_state_bytes(b"x" * len(blob))


# ------------------------------------------------------------------------------ pendulum impact
@pytest.fixture(scope="module")
def impacts(tmp_path_factory):
    """The pendulum impact (section 4.4.2; 1e7 Pa, dt = 5e-5 s, 0.65 s) with the FMI 2 and the FMI 3
    pendulum FMU, co-simulation and model exchange."""
    from dembody.studies.pendulum_impact import run_impact

    work = tmp_path_factory.mktemp("impact3")
    return {m: run_impact(m, youngs_modulus=1e7, dt=5e-5, end=0.65, work_dir=work)
            for m in ("fmu-cs", "fmu-me", "fmu3-cs", "fmu3-me")}


@pytest.mark.parametrize("fmi2, fmi3", [("fmu-cs", "fmu3-cs"), ("fmu-me", "fmu3-me")])
def test_pendulum_impact_with_fmi3_equals_fmi2_to_the_bit(impacts, fmi2, fmi3):
    """The coupled DEM-MBS impact with the FMI 3 FMU: every recorded energy and speed equals the FMI 2
    run's bit for bit, and the impact checks (630.1 J to the struck sphere, 4.43 m/s) pass."""
    from dembody.studies.pendulum_impact import impact_checks

    a, b = impacts[fmi2], impacts[fmi3]
    assert b.machine == fmi3
    for key in ("time", "pendulum_energy", "struck_energy", "pendulum_speed", "struck_speed"):
        assert np.array_equal(np.asarray(a.series[key]), np.asarray(b.series[key])), key
    assert (b.struck_energy, b.kinetic_energy_after, b.impact_time) == (a.struck_energy, a.kinetic_energy_after,
                                                                        a.impact_time)
    assert all(impact_checks([b]).values())


def test_verify_pendulum_impact_command_takes_the_fmi3_machines(impacts):
    """`dembody verify pendulum-impact --machine fmu3-me` runs and passes its checks, with the numbers of
    the FMI 2 model-exchange run; an unknown machine is refused with the list that includes fmu3-cs."""
    from dembody.cli.verify import app as verify_app

    root = typer.Typer()
    root.add_typer(verify_app, name="verify")

    @root.command()
    def version() -> None:
        pass

    r = CliRunner().invoke(root, ["verify", "pendulum-impact", "--machine", "fmu3-me", "--t-end", "0.65", "--json"])
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout[r.stdout.index("{"):])
    (res,) = data["results"]
    assert res["machine"] == "fmu3-me" and all(data["checks"].values())
    assert res["struck_energy"] == impacts["fmu-me"].struck_energy
    r = CliRunner().invoke(root, ["verify", "pendulum-impact", "--machine", "fmu4"])
    assert r.exit_code != 0 and "allowed: builtin, fmu-cs, fmu-me, fmu3-cs, fmu3-me, all" in r.output
