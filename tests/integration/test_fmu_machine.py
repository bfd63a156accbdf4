"""`MachineFmu` with the real example FMUs (built from C with gcc): co-simulation and model exchange
against the built-in models, logging, and freeing of instances on every exit path."""

from __future__ import annotations

import logging
import math
import os

import numpy as np
import pytest

from dembody.fmi import FmuError, MachineFmu, build_fmus
from dembody.io.build import build_machine
from dembody.io.machine_spec import parse_machine
from dembody.mbs import BodyLoad, FrequencyRamp, MachineMotorRotor, MachinePendulum
from dembody.mbs.integrators import IntegratorRK4, IntegratorRK45
from dembody.mbs.protocol import MachineModel

PENDULUM_MAP = {"bodies": {"bob": {
    "inputs": {"force_x": "force_x", "force_y": "force_y", "torque_z": "torque_z"},
    "outputs": {"position_x": "x", "position_y": "y", "angle_z": "phi", "velocity_x": "vx", "velocity_y": "vy",
                "angular_velocity_z": "omega"}}}}
MOTOR_MAP = {"bodies": {"rotor": {"inputs": {"torque_z": "torque_z"},
                                  "outputs": {"angle_z": "theta", "angular_velocity_z": "omega"}}},
             "signals": ["motor_torque", "motor_speed", "power", "frequency"]}


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    return build_fmus(tmp_path_factory.mktemp("fmus_machine"))


def trajectory(machine, load, n, dt):
    """Bob positions [m] (n+1, 3) exchanging the load and states every step, t = n dt."""
    machine.initialize(0.0)
    out = [machine.body_states()["bob"].position.copy()]
    for k in range(n):
        machine.apply_loads({"bob": load})
        machine.step(k * dt, dt)
        out.append(machine.body_states()["bob"].position.copy())
    machine.terminate()
    return np.array(out)


def test_builtin_cs_and_me_pendulum_give_the_same_bob_trajectory(fmus):
    """Constant force (5, -3, 0) N and torque 0.4 N m at the bob, m = 2 kg, 4 s, coupling dt = 1e-3 s:
    the built-in MachinePendulum (RK4 1e-4 s), the co-simulation FMU (internal RK4 1e-4 s) and the
    model-exchange FMU (our RK45) give the same bob positions within 0.1 % of L (measured ~1e-9)."""
    load = BodyLoad(force=[5.0, -3.0, 0.0], torque=[0.0, 0.0, 0.4])
    ref = trajectory(MachinePendulum(mass=2.0, integrator=IntegratorRK4(step=1e-4)), load, 4000, 1e-3)
    cs = trajectory(MachineFmu(fmus["pendulum"], PENDULUM_MAP, "co-simulation", {"m": 2.0}), load, 4000, 1e-3)
    me = trajectory(MachineFmu(fmus["pendulum"], PENDULUM_MAP, "model-exchange", {"m": 2.0},
                               integrator=IntegratorRK45(rtol=1e-10, atol=1e-12)), load, 4000, 1e-3)
    assert np.ptp(ref[:, 0]) > 1.0  # it really swings
    for other in (cs, me):
        assert np.max(np.linalg.norm(other - ref, axis=1)) < 1e-3 * 1.0
    assert np.max(np.linalg.norm(cs - ref, axis=1)) < 1e-8  # same scheme and steps: to rounding


def test_fmu_body_state_is_complete_and_consistent(fmus):
    """State from FMU outputs: position, quaternion about z from `phi`, velocity, angular velocity match
    the built-in model at the same time (1e-10)."""
    ref = MachinePendulum(integrator=IntegratorRK4(step=1e-4))
    with MachineFmu(fmus["pendulum"], PENDULUM_MAP) as m:
        assert isinstance(m, MachineModel) and m.body_names() == ["bob"]
        for x in (ref, m):
            x.initialize(0.0)
            for k in range(10):
                x.step(k * 0.01, 0.01)
        a, b = ref.body_states()["bob"], m.body_states()["bob"]
        for f in ("position", "quaternion", "velocity", "angular_velocity"):
            assert getattr(b, f) == pytest.approx(getattr(a, f), abs=1e-10)
        assert m.signals()["energy"] == pytest.approx(ref.energy(), rel=1e-10)


@pytest.mark.parametrize("interface", ["co-simulation", "model-exchange"])
def test_motor_fmu_gives_the_builtin_speed_curve(fmus, interface):
    """Frequency ramp 0 -> 50 Hz in 1 s (Eq. 131-133), load torque -1.5 N m on the rotor from t = 0, 2 s,
    dt = 1e-3 s: the motor FMU and MachineMotorRotor give the same rotor speed curve within 1e-6 of the
    final speed, and the same motor torque and power signals."""
    load = BodyLoad(torque=[0.0, 0.0, -1.5])
    ref = MachineMotorRotor(ramp=FrequencyRamp(50.0, 1.0), integrator=IntegratorRK4(step=1e-4))
    fmu = MachineFmu(fmus["motor_rotor"], MOTOR_MAP, interface,
                     integrator=IntegratorRK4(step=1e-4) if interface == "model-exchange" else None)
    w_ref, w_fmu = [], []
    with fmu:
        for m in (ref, fmu):
            m.initialize(0.0)
        for k in range(2000):
            for m in (ref, fmu):
                m.apply_loads({"rotor": load})
                m.step(k * 1e-3, 1e-3)
            w_ref.append(ref.body_states()["rotor"].angular_velocity[2])
            w_fmu.append(fmu.body_states()["rotor"].angular_velocity[2])
        s_ref, s_fmu = ref.signals(), fmu.signals()
    w_ref, w_fmu = np.array(w_ref), np.array(w_fmu)
    assert w_ref[-1] > 30.0
    assert np.max(np.abs(w_fmu - w_ref)) < 1e-6 * w_ref[-1]
    assert s_fmu["motor_torque"] == pytest.approx(s_ref["motor_torque_N_m"], rel=1e-6)
    assert s_fmu["power"] == pytest.approx(s_ref["power_W"], rel=1e-6)
    assert s_fmu["frequency"] == 50.0


def test_fmu_log_messages_go_to_python_logging(fmus, caplog):
    """With logging_on the FMU's messages (instantiation) reach the 'dembody.fmi' logger; errors always do."""
    caplog.set_level(logging.DEBUG, logger="dembody.fmi")
    with MachineFmu(fmus["pendulum"], PENDULUM_MAP, logging_on=True, instance_name="pend1") as m:
        m.initialize(0.0)
    assert any("pend1" in r.getMessage() and "fmi2Instantiate" in r.getMessage()
               for r in caplog.records if r.name == "dembody.fmi")


def test_instance_and_files_are_freed_on_every_exit_path(fmus):
    """terminate() frees the instance and removes the extracted files; it is idempotent; leaving a `with`
    block by an exception frees too, and so does a failed initialize."""
    m = MachineFmu(fmus["pendulum"], PENDULUM_MAP)
    m.initialize(0.0)
    unzip = m.extracted_folder
    assert os.path.isdir(unzip)
    m.terminate()
    m.terminate()
    assert not m.instantiated and not os.path.exists(unzip)
    with pytest.raises(FmuError, match="after terminate"):
        m.step(0.0, 1e-3)
    with pytest.raises(ZeroDivisionError):
        with MachineFmu(fmus["pendulum"], PENDULUM_MAP) as m2:
            m2.initialize(0.0)
            unzip2 = m2.extracted_folder
            1 / 0
    assert not m2.instantiated and not os.path.exists(unzip2)
    m3 = MachineFmu(fmus["pendulum"], PENDULUM_MAP, parameters={"fail_at_time": 0.0})
    m3.initialize(0.0)  # the failure comes at the first doStep
    with pytest.raises(FmuError):
        m3.step(0.0, 1e-3)
    m3.terminate()
    assert not m3.instantiated
    m3.initialize(0.0)  # a new instance after a failure
    assert m3.body_states()["bob"].position == pytest.approx([1.0, 0.0, 0.0], abs=1e-15)
    m3.terminate()


def test_two_instances_of_one_fmu_are_independent(fmus):
    """Each MachineFmu extracts its own copy, so two instances do not share state."""
    with MachineFmu(fmus["pendulum"], PENDULUM_MAP, parameters={"phi0": 0.3}) as a, \
            MachineFmu(fmus["pendulum"], PENDULUM_MAP, parameters={"phi0": -0.3}) as b:
        a.initialize(0.0)
        b.initialize(0.0)
        a.step(0.0, 0.1)
        b.step(0.0, 0.1)
        pa, pb = a.body_states()["bob"].position, b.body_states()["bob"].position
        assert pa[0] == pytest.approx(-pb[0], rel=1e-12) and pa[0] > 0


def test_scale_offset_and_constants_in_the_variable_map(fmus):
    """Map the x-y pendulum FMU into an x-z plane with the pivot at z = 2 m: position_z = 2 + y,
    position_y constant 0.5, FMU force_y <- the load's force_z; angle about -y via scale -1."""
    vm = {"bodies": {"bob": {"inputs": {"force_x": "force_x", "force_z": "force_y"},
                             "outputs": {"position_x": "x", "position_z": {"variable": "y", "offset": 2.0},
                                         "position_y": {"offset": 0.5},
                                         "angle_y": {"variable": "phi", "scale": -1.0}}}}}
    with MachineFmu(fmus["pendulum"], vm) as m:
        m.initialize(0.0)
        m.apply_loads({"bob": BodyLoad(force=[0.0, 0.0, -9.81])})  # doubles gravity
        m.step(0.0, 0.2)
        st = m.body_states()["bob"]
        phi = m.get_real(["phi"])[0]
    ref = MachinePendulum(gravity=2 * 9.81)
    ref.initialize(0.0)
    ref.step(0.0, 0.2)
    assert phi == pytest.approx(ref.angle, abs=1e-9)
    assert st.position == pytest.approx([math.sin(phi), 0.5, 2.0 - math.cos(phi)], abs=1e-12)
    assert st.quaternion == pytest.approx([math.cos(-phi / 2), 0.0, math.sin(-phi / 2), 0.0], abs=1e-12)


def test_fmu_machine_from_a_case_section(fmus):
    """A `machine:` case section of type fmu (path relative to the case folder) builds a MachineFmu."""
    spec = parse_machine({"type": "fmu", "fmu": fmus["pendulum"].name, "interface": "model-exchange",
                          "parameters": {"L": 0.5}, "integrator": {"method": "rk4", "step": 1e-4},
                          "variables": PENDULUM_MAP})
    with build_machine(spec, fmus["pendulum"].parent) as m:
        m.initialize(0.0)
        assert m.interface == "model-exchange"
        assert m.body_states()["bob"].position == pytest.approx([0.5, 0.0, 0.0], abs=1e-15)


def test_yaml_example_of_the_docs_maps_the_fmu_into_the_x_z_plane(fmus):
    """The `type: fmu` example of docs/machine_models.md (x-y FMU as an x-z pendulum, pivot z = 1 m) gives
    the same body state as MachinePendulum(axis -y, down -z, pivot (0, 0, 1)) under the same load
    (force and torque in the x-z plane), 1e-9."""
    from pathlib import Path

    import yaml

    text = (Path(__file__).resolve().parents[2] / "docs" / "machine_models.md").read_text()
    block = next(b.split("```", 1)[0] for b in text.split("```yaml\n")[1:] if "type: fmu" in b)
    spec = yaml.safe_load(block)["machine"]
    spec["fmu"] = str(fmus["pendulum"])
    load = BodyLoad(force=[30.0, 0.0, -50.0], torque=[0.0, 4.0, 0.0])
    ref = MachinePendulum(mass=64.23, axis=(0, -1, 0), down=(0, 0, -1), pivot=(0, 0, 1.0),
                          integrator=IntegratorRK4(step=1e-5))
    with build_machine(parse_machine(spec)) as m:
        for x in (ref, m):
            x.initialize(0.0)
            for k in range(50):
                x.apply_loads({"bob": load})
                x.step(k * 2e-3, 2e-3)
        a, b = ref.body_states()["bob"], m.body_states()["bob"]
        for f in ("position", "quaternion", "velocity", "angular_velocity"):
            assert getattr(b, f) == pytest.approx(getattr(a, f), abs=1e-9)
        assert m.signals() == {"energy": pytest.approx(ref.energy(), rel=1e-9)}
