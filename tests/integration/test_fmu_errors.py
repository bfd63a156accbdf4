"""Bad input to `MachineFmu`, each refused with a message naming what is wrong: missing or non-FMU
files, variable names the FMU lacks, an output mapped as an input, wrong parameters, an FMU whose
doStep (or getDerivatives) fails, a GUID mismatch."""

from __future__ import annotations

import logging
import os
import zipfile

import pytest

from dembody.fmi import FmuError, FmuVariableMapError, MachineFmu, build_fmu
from dembody.mbs import BodyLoad

MAP = {"bodies": {"bob": {"inputs": {"force_x": "force_x"}, "outputs": {"position_x": "x", "angle_z": "phi"}}}}


@pytest.fixture(scope="session")
def pendulum_fmu(tmp_path_factory):
    return build_fmu("pendulum", tmp_path_factory.mktemp("fmus_errors"))


def test_missing_fmu_file(tmp_path):
    with pytest.raises(FmuError, match=r"FMU file '.*nowhere\.fmu' does not exist"):
        MachineFmu(tmp_path / "nowhere.fmu", MAP)


def test_file_that_is_not_an_fmu(tmp_path):
    p = tmp_path / "notes.fmu"
    p.write_text("not a zip")
    with pytest.raises(FmuError, match="is not an FMU: not a zip archive"):
        MachineFmu(p, MAP)
    z = tmp_path / "empty.fmu"
    with zipfile.ZipFile(z, "w") as f:
        f.writestr("readme.txt", "hello")
    with pytest.raises(FmuError, match="is not an FMU: the archive has no modelDescription.xml"):
        MachineFmu(z, MAP)
    with pytest.raises(FmuError, match="is a folder"):
        MachineFmu(tmp_path, MAP)


def test_broken_model_description(tmp_path):
    z = tmp_path / "broken.fmu"
    with zipfile.ZipFile(z, "w") as f:
        f.writestr("modelDescription.xml", "<fmiModelDescription fmiVersion='2.0'>")
    with pytest.raises(FmuError, match="modelDescription.xml is not valid"):
        MachineFmu(z, MAP)


def test_variable_name_the_fmu_lacks(pendulum_fmu):
    bad = {"bodies": {"bob": {"inputs": {"force_x": "Fx"}, "outputs": {"angle_z": "theta"}}}}
    with pytest.raises(FmuVariableMapError) as err:
        MachineFmu(pendulum_fmu, bad)
    msg = str(err.value)
    assert "variables.bodies.bob.inputs.force_x = 'Fx': FMU 'dembody_pendulum'" in msg
    assert "has no variable of that name" in msg and "inputs there: force_x, force_y, torque_z" in msg
    assert "variables.bodies.bob.outputs.angle_z = 'theta'" in msg  # every problem is listed


def test_output_mapped_as_input(pendulum_fmu):
    bad = {"bodies": {"bob": {"inputs": {"force_x": "x"}, "outputs": {"position_x": "force_y"}}}}
    with pytest.raises(FmuVariableMapError) as err:
        MachineFmu(pendulum_fmu, bad)
    msg = str(err.value)
    assert ("variables.bodies.bob.inputs.force_x = 'x': that variable has causality 'output'; body loads go "
            "to variables of causality 'input'") in msg
    assert "variables.bodies.bob.outputs.position_x = 'force_y': that variable has causality 'input'" in msg


def test_malformed_maps(pendulum_fmu):
    cases = [
        ({"bodies": {"bob": {"inputs": {"force_w": "force_x"}}}}, "inputs.force_w' = 'force_x': unknown field; allowed: force_x"),
        ({"bodies": {"bob": {"outputs": {"angle_x": "phi", "angle_z": "phi"}}}}, "at most one of angle_x"),
        ({"bodies": {"bob": {"outputs": {"quaternion_w": "phi"}}}}, "needs all of quaternion_w"),
        ({"bodies": {}}, "variables.bodies"),
        ({"bodies": {"bob": {"inputs": {"force_x": "force_x", "force_y": "force_x"}}}}, "already mapped"),
        ({"bodies": {"bob": {}}, "signals": ["nope"]}, "variables.signals[0] = 'nope'"),
    ]
    for data, message in cases:
        with pytest.raises(FmuVariableMapError) as err:
            MachineFmu(pendulum_fmu, data)
        assert message in str(err.value), str(err.value)


def test_bad_parameters_and_interface(pendulum_fmu):
    with pytest.raises(FmuError) as err:
        MachineFmu(pendulum_fmu, MAP, parameters={"mass": 2.0, "x": 1.0, "L": "long"})
    msg = str(err.value)
    assert "parameters.mass: FMU 'dembody_pendulum' (dembody_pendulum.fmu) has no variable of that name" in msg
    assert "parameters.x: that variable has causality 'output', not 'parameter'" in msg
    assert "parameters.L = 'long': the FMU variable is of type Real" in msg
    with pytest.raises(FmuError, match="interface 'cs' is not known; allowed: co-simulation, model-exchange"):
        MachineFmu(pendulum_fmu, MAP, interface="cs")


def test_fmu_that_fails_in_do_step(pendulum_fmu, caplog):
    """fail_at_time = 0.05 s: fmi2DoStep returns fmi2Error for the step that reaches it; the error names
    the call, the step, the status and quotes the FMU's log message, which also reaches python logging;
    the machine refuses to go on."""
    caplog.set_level(logging.ERROR, logger="dembody.fmi")
    with MachineFmu(pendulum_fmu, MAP, parameters={"fail_at_time": 0.05}) as m:
        m.initialize(0.0)
        for k in range(49):
            m.step(k * 1e-3, 1e-3)
        with pytest.raises(FmuError) as err:
            m.step(0.049, 1e-3)
        msg = str(err.value)
        assert "FMU 'dembody_pendulum' (dembody_pendulum.fmu): fmi2DoStep from t = 0.049 s by dt = 0.001 s" in msg
        assert "returned fmi2Error" in msg and "reaches fail_at_time = 0.05 s" in msg
        with pytest.raises(FmuError, match="failed earlier"):
            m.step(0.05, 1e-3)
    assert any("fail_at_time" in r.getMessage() for r in caplog.records if r.name == "dembody.fmi")


def test_model_exchange_fmu_that_fails_in_get_derivatives(pendulum_fmu):
    with MachineFmu(pendulum_fmu, MAP, interface="model-exchange", parameters={"fail_at_time": 0.01}) as m:
        m.initialize(0.0)
        with pytest.raises(FmuError, match=r"fmi2GetDerivatives at t = 0.01 s returned fmi2Error.*fail_at_time"):
            for k in range(20):
                m.step(k * 1e-3, 1e-3)


def test_do_step_with_a_drifting_time_is_refused(pendulum_fmu):
    """A communication point that is not the FMU's time (e.g. a running sum gone wrong) is an error."""
    with MachineFmu(pendulum_fmu, MAP) as m:
        m.initialize(0.0)
        m.step(0.0, 1e-3)
        with pytest.raises(FmuError, match="currentCommunicationPoint = 0.002"):
            m.step(0.002, 1e-3)


def test_guid_mismatch_fails_instantiation_and_cleans_up(pendulum_fmu, tmp_path):
    """An archive whose modelDescription GUID does not match the binary: fmi2Instantiate fails, the
    error quotes the FMU's message, and the extracted files are removed."""
    bad = tmp_path / "bad_guid.fmu"
    with zipfile.ZipFile(pendulum_fmu) as src, zipfile.ZipFile(bad, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                start = text.index('guid="') + 6
                data = (text[:start] + "{00000000-0000-0000-0000-000000000000}" + text[text.index('"', start):]).encode()
            dst.writestr(item, data)
    m = MachineFmu(bad, MAP)
    with pytest.raises(FmuError, match="fmi2Instantiate failed.*GUID .* does not match this binary"):
        m.initialize(0.0)
    assert not m.instantiated and m.extracted_folder is None


def test_loads_for_unknown_bodies_are_refused(pendulum_fmu):
    with MachineFmu(pendulum_fmu, MAP) as m:
        m.initialize(0.0)
        with pytest.raises(KeyError, match="no body named 'arm'"):
            m.apply_loads({"arm": BodyLoad()})


def test_dropped_machine_frees_itself(pendulum_fmu):
    """A MachineFmu dropped without terminate() frees its instance and extracted files when collected."""
    import gc

    m = MachineFmu(pendulum_fmu, MAP)
    m.initialize(0.0)
    path = m.extracted_folder
    del m
    gc.collect()
    assert not os.path.exists(path)
