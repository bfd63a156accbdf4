"""Free rigid bodies as a machine model (`dembody.mbs.free_body`, issue 20): a body on a spring to the
world oscillates at sqrt(k/m), its rotational analogue at sqrt(k_r/I); gravity and axis locks; a full
inertia tensor diagonalised; checkpoints resume bit for bit; bad bodies refused."""

import math

import numpy as np
import pytest

from dembody.geometry.rotation import axis_angle_matrix, matrix_to_quaternion
from dembody.mbs.free_body import FreeBody, MachineFreeBodies
from dembody.mbs.protocol import BodyLoad


def _run(machine, dt, steps, record):
    machine.initialize(0.0)
    out = []
    for _ in range(steps):
        machine.step(machine.t, dt)
        out.append(record(machine.body_states()))
    return np.array(out)


def _period(signal, dt) -> float:
    """Mean time between upward zero crossings (linear interpolation)."""
    s = np.asarray(signal)
    idx = np.flatnonzero((s[:-1] < 0) & (s[1:] >= 0))
    t = (idx + 1 + (-s[idx] / (s[idx + 1] - s[idx]))) * dt
    return float(np.mean(np.diff(t)))


def test_spring_to_the_world_oscillates_at_sqrt_k_over_m():
    """m = 2 kg, k = 800 N/m, no gravity, 10 mm from the anchor: period 2 pi sqrt(m/k) = 0.3142 s
    within 1e-5 (the leapfrog's frequency error (omega dt)^2 / 24 = 1.7e-7 at dt = 0.1 ms)."""
    body = FreeBody("b", 2.0, (0.01, 0.01, 0.01), gravity=(0, 0, 0), spring_stiffness=800.0,
                    velocity=(0.2, 0.0, 0.0))
    x = _run(MachineFreeBodies([body]), 1e-4, 20000, lambda st: st["b"].position[0])
    assert _period(x, 1e-4) == pytest.approx(2 * math.pi * math.sqrt(2.0 / 800.0), rel=1e-5)
    assert np.max(np.abs(x)) == pytest.approx(0.2 / math.sqrt(800.0 / 2.0), rel=1e-4)   # v0 / omega


def test_torsion_spring_oscillates_at_sqrt_kr_over_i():
    """Principal inertia (0.03, 0.05, 0.07) kg m^2 turned about z at 0.1 rad/s against k_r = 2 N m/rad:
    period 2 pi sqrt(I3 / k_r) = 1.1755 s within 1e-5; the turning stays about z."""
    body = FreeBody("b", 1.0, (0.03, 0.05, 0.07), gravity=(0, 0, 0), torsion_stiffness=2.0,
                    angular_velocity=(0.0, 0.0, 0.1))
    w = _run(MachineFreeBodies([body]), 1e-4, 40000, lambda st: st["b"].angular_velocity.copy())
    assert _period(w[:, 2], 1e-4) == pytest.approx(2 * math.pi * math.sqrt(0.07 / 2.0), rel=1e-5)
    assert np.max(np.abs(w[:, :2])) < 1e-12


def test_gravity_and_axis_locks():
    """Free fall z = z0 - g t^2 / 2 exactly; with the z force locked the body keeps its height; a
    locked torque axis takes no load about it."""
    fall = FreeBody("b", 1.5, (0.01, 0.02, 0.03), position=(0, 0, 1.0))
    held = FreeBody("h", 1.5, (0.01, 0.02, 0.03), position=(0, 0, 1.0), lock_force=(False, False, True),
                    lock_torque=(True, True, False))
    m = MachineFreeBodies([fall, held])
    m.initialize(0.0)
    for _ in range(400):
        m.apply_loads({"h": BodyLoad(torque=(0.5, 0.5, 0.0))})
        m.step(m.t, 1e-3)
    st = m.body_states()
    assert st["b"].position[2] == pytest.approx(1.0 - 0.5 * 9.81 * 0.4 ** 2, abs=1e-12)
    assert st["h"].position[2] == 1.0 and np.all(st["h"].angular_velocity == 0.0)


def test_a_full_inertia_tensor_is_diagonalised_and_the_pose_kept():
    """A box's inertia given in a frame turned 30 deg about (1, 1, 0): the body states keep the given
    orientation at the start, and a spin about one of the tensor's principal axes stays steady
    (torque free, 2000 steps): omega constant to 1e-12 relative."""
    rot = axis_angle_matrix(np.array([1.0, 1.0, 0.0]) / math.sqrt(2), math.radians(30))
    principal = np.diag([0.01, 0.03, 0.035])
    tensor = rot @ principal @ rot.T
    q = np.asarray(matrix_to_quaternion(axis_angle_matrix(np.array([0.0, 0.0, 1.0]), 0.4)))
    axis_world = axis_angle_matrix(np.array([0.0, 0.0, 1.0]), 0.4) @ rot[:, 1]
    body = FreeBody("b", 1.0, tensor, quaternion=tuple(q), gravity=(0, 0, 0), angular_velocity=tuple(5.0 * axis_world))
    m = MachineFreeBodies([body])
    m.initialize(0.0)
    assert np.allclose(m.body_states()["b"].quaternion, q, atol=1e-12) or np.allclose(
        m.body_states()["b"].quaternion, -q, atol=1e-12)
    for _ in range(2000):
        m.step(m.t, 1e-3)
    assert m.body_states()["b"].angular_velocity == pytest.approx(5.0 * axis_world, rel=1e-12, abs=1e-12)


def test_checkpoint_resumes_bit_for_bit():
    def machine():
        return MachineFreeBodies([FreeBody("b", 1.0, (0.03, 0.05, 0.07), spring_stiffness=50.0,
                                           torsion_stiffness=0.3, angular_velocity=(0.3, 0.2, 1.0))])
    a = machine()
    a.initialize(0.0)
    for _ in range(100):
        a.apply_loads({"b": BodyLoad(force=(0.1, 0.0, 0.0), torque=(0.0, 0.01, 0.0))})
        a.step(a.t, 1e-3)
    saved = {k: np.array(v, copy=True) for k, v in a.machine_state().items()}
    b = machine()
    b.restore_machine_state(saved)
    for m in (a, b):
        for _ in range(100):
            m.step(m.t, 1e-3)
    sa, sb = a.body_states()["b"], b.body_states()["b"]
    assert np.array_equal(sa.position, sb.position) and np.array_equal(sa.quaternion, sb.quaternion)
    assert np.array_equal(sa.angular_velocity, sb.angular_velocity)


@pytest.mark.parametrize("kwargs, words", [
    ({"mass": 0.0}, ["mass", "0.0", "> 0 kg"]),
    ({"inertia": (0.01, -0.01, 0.01)}, ["inertia", "positive definite"]),
    ({"inertia": (0.01, 0.01, 0.05)}, ["inertia", "I1 + I2 >= I3"]),
    ({"inertia": [[1, 2, 0], [0, 1, 0], [0, 0, 1]]}, ["inertia", "symmetric"]),
    ({"spring_stiffness": -1.0}, ["spring_stiffness", "-1.0", ">= 0"]),
])
def test_bad_free_bodies_are_refused(kwargs, words):
    base = {"name": "b", "mass": 1.0, "inertia": (0.01, 0.01, 0.01)} | kwargs
    with pytest.raises(ValueError) as err:
        FreeBody(**base)
    for w in words:
        assert w in str(err.value), str(err.value)


def test_reference_point_off_the_centre_of_mass():
    """A body whose reference point is 0.1 m beside its centre of mass: a force through the
    reference point also turns it (torque r x F about the centre of mass: alpha = 0.1 F / I), and
    the state is reported at the reference point (v = v_com + omega x r)."""
    body = FreeBody("b", 1.0, (0.02, 0.02, 0.02), gravity=(0, 0, 0), centre_of_mass=(0.0, 0.0, 0.0),
                    reference_point=(0.1, 0.0, 0.0))
    m = MachineFreeBodies([body])
    m.initialize(0.0)
    assert m.body_states()["b"].position == pytest.approx([0.1, 0.0, 0.0])
    dt, steps, f = 1e-4, 100, 0.5
    for _ in range(steps):
        m.apply_loads({"b": BodyLoad(force=(0.0, f, 0.0))})
        m.step(m.t, dt)
    t = dt * steps
    st = m.body_states()["b"]
    omega_z = 0.1 * f / 0.02 * t
    assert st.angular_velocity[2] == pytest.approx(omega_z, rel=1e-3)
    r = st.position - m.rigid.position[0]
    assert np.linalg.norm(r) == pytest.approx(0.1, rel=1e-12)
    assert st.velocity == pytest.approx(m.rigid.velocity[0] + np.cross(st.angular_velocity, r), rel=1e-12)
