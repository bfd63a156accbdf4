"""Machine states for coupled checkpoints (`MachineCheckpoint`): the built-in machines and the example
FMUs save and restore their complete state so that a restored machine continues bit for bit, and a
machine or FMU that cannot do it is refused with a clear message."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest

from dembody.fmi import MachineFmu, build_fmus
from dembody.fmi.machine import FmuStateError
from dembody.mbs import BodyLoad, FrequencyRamp, MachineMotorRotor, MachinePendulum
from dembody.mbs.integrators import IntegratorRK4, IntegratorRK45, make_integrator
from dembody.mbs.protocol import MachineCheckpoint, MachineStateError, MachineThroughDicts
from tests.conftest import without_serialization

PENDULUM_MAP = {"bodies": {"bob": {
    "inputs": {"force_x": "force_x", "force_y": "force_y", "torque_z": "torque_z"},
    "outputs": {"position_x": "x", "position_y": "y", "angle_z": "phi", "velocity_x": "vx", "velocity_y": "vy",
                "angular_velocity_z": "omega"}}}}


def through_npz(state: dict) -> dict:
    """The state as a checkpoint file would give it back (np.savez / np.load, no pickles)."""
    buf = io.BytesIO()
    np.savez(buf, **state)
    buf.seek(0)
    with np.load(buf, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


def drive(machine, body: str, start: int, n: int, dt: float) -> list[np.ndarray]:
    """n coupling steps from step `start` with a load that changes every step; the body's positions,
    velocities and angular velocities after each step."""
    out = []
    for k in range(start, start + n):
        machine.apply_loads({body: BodyLoad(force=[3.0 * math.sin(0.1 * k), -2.0, 0.0],
                                            torque=[0.0, 0.0, 0.5 * math.cos(0.07 * k)])})
        machine.step(k * dt, dt)
        st = machine.body_states()[body]
        out.append(np.r_[st.position, st.quaternion, st.velocity, st.angular_velocity])
    return out


def assert_continues_exactly(make, body: str, dt: float, n_first: int = 40, n_rest: int = 60) -> None:
    """A machine stepped n_first + n_rest times and one restored after n_first steps (a new object,
    state through an .npz round trip) give identical states after every step, and identical states."""
    original = make()
    original.initialize(0.0)
    drive(original, body, 0, n_first, dt)
    saved = through_npz(original.machine_state())
    rest = drive(original, body, n_first, n_rest, dt)
    restored = make()
    restored.restore_machine_state(saved)
    rest2 = drive(restored, body, n_first, n_rest, dt)
    np.testing.assert_array_equal(np.array(rest), np.array(rest2))
    a, b = original.machine_state(), restored.machine_state()
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    original.terminate()
    restored.terminate()


@pytest.mark.parametrize("method", ["rk4", "rk45", "rk23", "implicit_euler", "bdf"])
def test_builtin_pendulum_continues_exactly_after_restore(method):
    """Every integrator's carried state (rk45/rk23: the adaptive step size) is in the machine state."""
    integ = (lambda: make_integrator(method, step=2e-4)) if method in ("rk4", "implicit_euler") else \
        (lambda: make_integrator(method, rtol=1e-12, atol=1e-14))  # adaptive steps below the interval
    assert_continues_exactly(lambda: MachinePendulum(mass=2.0, damping=0.1, integrator=integ()), "bob", 1e-2)


def test_adaptive_step_size_is_carried_over():
    """Without the carried step size the restored rk45 would take other steps (the test above is not
    vacuous): the saved state holds a step size below the coupling interval, and the same machine
    state with the step size forgotten continues differently."""
    def make():
        return MachinePendulum(integrator=IntegratorRK45(rtol=1e-12, atol=1e-14))

    m = make()
    m.initialize(0.0)
    drive(m, "bob", 0, 40, 1e-2)
    state = m.machine_state()
    assert 0.0 < float(state["integrator/step_size"]) < 1e-2
    fresh = make()
    fresh.restore_machine_state(state)
    fresh.integrator.reset()  # forget the step size: the continuation is no longer the same
    a, b = drive(m, "bob", 40, 60, 1e-2), drive(fresh, "bob", 40, 60, 1e-2)
    assert not np.array_equal(np.array(a), np.array(b))


def test_motor_rotor_continues_exactly_during_its_ramp():
    """The motor's frequency ramp depends on the time alone: restoring the time restores it."""
    make = lambda: MachineMotorRotor(ramp=FrequencyRamp(0.0, 50.0, 0.5), integrator=IntegratorRK4(step=1e-4))  # noqa: E731
    assert_continues_exactly(make, "rotor", 2e-3)


def test_restore_refuses_another_machine_or_integrator():
    m = MachinePendulum(integrator=IntegratorRK45())
    m.initialize(0.0)
    drive(m, "bob", 0, 5, 1e-3)
    state = m.machine_state()
    with pytest.raises(MachineStateError, match="integrates with 'rk4'"):
        MachinePendulum(integrator=IntegratorRK4()).restore_machine_state(state)
    with pytest.raises(MachineStateError, match="kind = 'MachinePendulum'; this machine has 'MachineMotorRotor'"):
        MachineMotorRotor().restore_machine_state(state)


def test_machine_without_state_is_refused_clearly():
    """A machine seen through its dicts forwards the state; a user's integrator without
    `integrator_state` is refused naming it."""
    assert isinstance(MachinePendulum(), MachineCheckpoint)
    wrapped = MachineThroughDicts(MachinePendulum())
    wrapped.initialize(0.0)
    assert "y" in wrapped.machine_state()

    class OwnEuler:
        def advance(self, rhs, t, y, dt):
            return y + dt * rhs(t, y)

    m = MachinePendulum(integrator=OwnEuler())
    m.initialize(0.0)
    with pytest.raises(MachineStateError, match="integrator OwnEuler has no integrator_state"):
        m.machine_state()


# ------------------------------------------------------------------------------------------ FMUs
@pytest.fixture(scope="module")
def pendulum_fmu(tmp_path_factory):
    return build_fmus(tmp_path_factory.mktemp("fmus_state"), ["pendulum"])["pendulum"]


@pytest.mark.parametrize("interface", ["co-simulation", "model-exchange"])
def test_fmu_state_restores_into_a_new_instance_exactly(pendulum_fmu, interface):
    """fmi2GetFMUstate + fmi2SerializeFMUstate, then fmi2DeSerializeFMUstate + fmi2SetFMUstate into
    another instance (model exchange: with our states and the carried rk45 step size): the same
    trajectory, bit for bit."""
    def make():
        integ = IntegratorRK45(rtol=1e-8, atol=1e-10) if interface == "model-exchange" else None
        return MachineFmu(pendulum_fmu, PENDULUM_MAP, interface, {"m": 2.0, "cs_step": 2e-4}, integrator=integ)

    assert_continues_exactly(make, "bob", 1e-3)


def test_fmu_state_of_another_interface_or_damaged_is_refused(pendulum_fmu):
    """The FMU's own de-serialization checks its bytes: a co-simulation state offered to a
    model-exchange instance and a truncated state are refused with the FMU's message, not used."""
    cs = MachineFmu(pendulum_fmu, PENDULUM_MAP, "co-simulation")
    cs.initialize(0.0)
    drive(cs, "bob", 0, 3, 1e-3)
    state = cs.machine_state()
    cs.terminate()
    me = MachineFmu(pendulum_fmu, PENDULUM_MAP, "model-exchange")
    me.initialize(0.0)
    me_state = me.machine_state()
    forged = {**me_state, "fmu_state": state["fmu_state"]}
    with pytest.raises(FmuStateError, match="the state is of the co-simulation interface"):
        me.restore_machine_state(forged)
    with pytest.raises(FmuStateError, match="bytes given"):
        me.restore_machine_state({**me_state, "fmu_state": me_state["fmu_state"][:-8]})
    with pytest.raises(MachineStateError, match="interface = 'co-simulation'"):
        me.restore_machine_state(state)
    me.terminate()


def test_fmu_without_serialization_is_refused_at_checkpoint_and_restart(pendulum_fmu, tmp_path):
    """An FMU that does not declare canSerializeFMUstate: machine_state and restore_machine_state
    refuse with a message naming the FMU and the missing capability; stepping still works."""
    fmu = without_serialization(pendulum_fmu, tmp_path)
    m = MachineFmu(fmu, PENDULUM_MAP, "co-simulation")
    m.initialize(0.0)
    drive(m, "bob", 0, 3, 1e-3)
    message = r"FMU 'dembody_pendulum' \(no_serialize.fmu\) does not declare canSerializeFMUstate " \
              r"\(co-simulation\): coupled checkpoints need it"
    with pytest.raises(FmuStateError, match=message):
        m.machine_state()
    with pytest.raises(MachineStateError, match=message):  # FmuStateError is a MachineStateError
        m.restore_machine_state({})
    drive(m, "bob", 3, 2, 1e-3)  # the refusal did not break the instance
    m.terminate()
