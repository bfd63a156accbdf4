"""`MachineAssembly` (built-in components in joint coordinates) against closed forms and the dedicated
models: double pendulum equations, bead on a rotating arm, spring-mass, torsion, gears, drives."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dembody.mbs import (
    Body,
    BodyLoad,
    DriveKloss,
    FrequencyRamp,
    GearRatio,
    JointFixed,
    JointFriction,
    JointPrismatic,
    JointRevolute,
    MachineAssembly,
    MachineMotorRotor,
    MachinePendulum,
    MotorKloss,
    ProfileConstantSpeed,
    ProfileRampSpeed,
    SpringDamperLinear,
    SpringDamperTorsional,
)
from dembody.mbs.integrators import IntegratorRK4, IntegratorRK45

G = 9.81


def rk45():
    return IntegratorRK45(rtol=1e-10, atol=1e-12)


def run(m, t_end, dt):
    m.initialize(0.0)
    for k in range(int(round(t_end / dt))):
        m.step(k * dt, dt)
    return m


def test_single_pendulum_matches_machine_pendulum():
    """Point mass on a revolute joint (child_offset -L y) == MachinePendulum with a force and torque at the
    bob (RK4, same steps): positions, velocities, quaternions to 1e-12."""
    load = BodyLoad(force=[3.0, -2.0, 0.0], torque=[0.0, 0.0, 0.5])
    ref = MachinePendulum(mass=2.0, integrator=IntegratorRK4(step=1e-3))
    asm = MachineAssembly([Body("bob", 2.0)], [JointRevolute("pivot", None, "bob", axis=(0, 0, 1),
                                                             child_offset=(0, -1, 0), q0=math.pi / 2)],
                          gravity=(0, -G, 0), integrator=IntegratorRK4(step=1e-3))
    for m in (ref, asm):
        m.initialize(0.0)
        m.apply_loads({"bob": load})
        for k in range(500):
            m.step(k * 1e-3, 1e-3)
    a, b = ref.body_states()["bob"], asm.body_states()["bob"]
    for f in ("position", "velocity", "quaternion", "angular_velocity"):
        assert getattr(b, f) == pytest.approx(getattr(a, f), abs=1e-12)


def test_double_pendulum_follows_the_lagrange_equations():
    """Two point masses (m1 = 1, m2 = 2 kg, l1 = 1, l2 = 0.5 m), relative joint angles: the absolute
    angles follow the textbook double-pendulum equations (solve_ivp, rtol 1e-11) within 1e-6 rad over
    3 s, and the energy stays constant within 1e-8 m1 g l1."""
    m1, m2, l1, l2 = 1.0, 2.0, 1.0, 0.5
    asm = MachineAssembly(
        [Body("b1", m1), Body("b2", m2)],
        [JointRevolute("j1", None, "b1", child_offset=(0, -l1, 0), q0=math.pi / 2),
         JointRevolute("j2", "b1", "b2", child_offset=(0, -l2, 0), q0=-math.pi / 4)],
        gravity=(0, -G, 0), integrator=rk45())
    asm.initialize(0.0)
    e0 = asm.energy()

    def lagrange(t, y):
        a, b, wa, wb = y
        d = a - b
        M = np.array([[(m1 + m2) * l1, m2 * l2 * math.cos(d)], [l1 * math.cos(d), l2]])
        f = np.array([-m2 * l2 * wb ** 2 * math.sin(d) - (m1 + m2) * G * math.sin(a),
                      l1 * wa ** 2 * math.sin(d) - G * math.sin(b)])
        return [wa, wb, *np.linalg.solve(M, f)]

    ts = np.linspace(0.0, 3.0, 31)
    sol = solve_ivp(lagrange, (0, 3), [math.pi / 2, math.pi / 4, 0.0, 0.0], t_eval=ts, rtol=1e-11, atol=1e-12)
    for k in range(1, len(ts)):
        asm.step(ts[k - 1], ts[k] - ts[k - 1])
        q = asm.joint_coordinates()
        assert q["j1"][0] == pytest.approx(sol.y[0, k], abs=1e-6)
        assert q["j1"][0] + q["j2"][0] == pytest.approx(sol.y[1, k], abs=1e-6)
        assert asm.energy() == pytest.approx(e0, abs=1e-8 * m1 * G * l1)


def test_bead_on_a_prescribed_rotating_arm():
    """Bead free on an arm turning at constant w (prescribed revolute + free prismatic, no gravity):
    r(t) = r0 cosh(w t); the drive torque the arm needs is the Coriolis term 2 m r r' w."""
    w, r0, m = 2.0, 0.1, 0.5
    asm = MachineAssembly(
        [Body("arm", 0.0), Body("bead", m)],
        [JointRevolute("arm", None, "arm", motion=ProfileConstantSpeed(w)),
         JointPrismatic("slide", "arm", "bead", axis=(1, 0, 0), q0=r0)],
        gravity=(0, 0, 0), integrator=rk45())
    run(asm, 1.0, 0.05)
    r, rd = asm.joint_coordinates()["slide"]
    assert r == pytest.approx(r0 * math.cosh(w), rel=1e-8)
    assert rd == pytest.approx(r0 * w * math.sinh(w), rel=1e-8)
    sig = asm.signals()
    assert sig["drive_arm"] == pytest.approx(2 * m * r * rd * w, rel=1e-8)
    st = asm.body_states()["bead"]
    assert np.linalg.norm(st.position) == pytest.approx(r, rel=1e-12)
    assert st.angular_velocity == pytest.approx([0, 0, w], abs=1e-12)


def test_drive_effort_of_an_accelerating_prescribed_arm():
    """Point mass m at radius r on an arm with constant angular acceleration a (ProfileRampSpeed): the
    drive torque is m r^2 a (1e-10), then 0 at constant speed; the body follows q(t) exactly."""
    m, r, a = 3.0, 0.4, 5.0
    asm = MachineAssembly([Body("p", m)], [JointRevolute("arm", None, "p", child_offset=(r, 0, 0),
                                                         motion=ProfileRampSpeed(speed=a * 1.0, ramp_time=1.0))],
                          gravity=(0, 0, 0))
    asm.initialize(0.0)
    asm.step(0.0, 0.5)
    assert asm.n_free == 0
    assert asm.signals()["drive_arm"] == pytest.approx(m * r * r * a, rel=1e-10)
    assert asm.joint_coordinates()["arm"] == pytest.approx((0.5 * a * 0.25, a * 0.5), rel=1e-14)
    asm.step(0.5, 1.0)
    assert asm.signals()["drive_arm"] == pytest.approx(0.0, abs=1e-12)


def test_spring_mass_under_gravity():
    """Mass on a vertical prismatic joint hanging on a linear spring (k = 400 N/m, rest length 1 m),
    released at the unstretched length: z(t) = -(m g / k)(1 - cos(sqrt(k/m) t)) within 1e-8 m."""
    m, k = 2.0, 400.0
    asm = MachineAssembly(
        [Body("mass", m)], [JointPrismatic("z", None, "mass", axis=(0, 0, 1))],
        springs=[SpringDamperLinear("s", None, (0, 0, 1.0), "mass", (0, 0, 0), stiffness=k, rest_length=1.0)],
        gravity=(0, 0, -G), integrator=rk45())
    asm.initialize(0.0)
    e0 = asm.energy()
    w = math.sqrt(k / m)
    for i in range(20):
        asm.step(i * 0.05, 0.05)
        t = (i + 1) * 0.05
        assert asm.joint_coordinates()["z"][0] == pytest.approx(-(m * G / k) * (1 - math.cos(w * t)), abs=1e-8)
    assert asm.energy() == pytest.approx(e0, abs=1e-9)


def test_damper_dampens():
    """With damping c = 4 N s/m the spring-mass energy never increases (sampled every 0.01 s) and drops."""
    asm = MachineAssembly(
        [Body("mass", 1.0)], [JointPrismatic("x", None, "mass", axis=(1, 0, 0), q0=0.1)],
        springs=[SpringDamperLinear("s", None, (-1.0, 0, 0), "mass", (0, 0, 0), stiffness=100.0, damping=4.0,
                                    rest_length=1.0)],
        gravity=(0, 0, 0), integrator=rk45())
    asm.initialize(0.0)
    energies = [asm.energy()]
    for i in range(100):
        asm.step(i * 0.01, 0.01)
        energies.append(asm.energy())
    assert np.all(np.diff(energies) <= 1e-12)
    assert energies[-1] < 0.2 * energies[0]


def test_torsional_spring_period():
    """Rotor J = 0.2 kg m^2 on a torsional spring k = 5 N m/rad: q = q0 cos(sqrt(k/J) t) (1e-8 rad)."""
    J, k, q0 = 0.2, 5.0, 0.3
    asm = MachineAssembly([Body("r", 1.0, inertia=(0.1, 0.1, J))], [JointRevolute("j", None, "r", q0=q0)],
                          torsional=[SpringDamperTorsional("j", stiffness=k)], integrator=rk45())
    run(asm, 1.3, 0.1)
    assert asm.joint_coordinates()["j"][0] == pytest.approx(q0 * math.cos(math.sqrt(k / J) * 1.3), abs=1e-8)


def test_motor_belt_rotor_from_components_matches_machine_motor_rotor():
    """Rotor and motor bodies on two revolute joints tied by GearRatio (belt 1:4.8), a Kloss drive on the
    motor shaft and friction on the rotor shaft == MachineMotorRotor (Eq. 131-133): speeds to 1e-9."""
    ramp = FrequencyRamp(50.0, 1.0)
    ref = MachineMotorRotor(ramp=ramp, rotor_inertia=0.1, integrator=IntegratorRK4(step=1e-3))
    asm = MachineAssembly(
        [Body("rotor", 0.0, inertia=(0, 0, 0.1)), Body("motor", 0.0, inertia=(0, 0, 0.00075))],
        [JointRevolute("rotor_shaft", None, "rotor"), JointRevolute("motor_shaft", None, "motor", origin=(0.3, 0, 0))],
        gears=[GearRatio("rotor_shaft", "motor_shaft", 4.8)],
        friction=[JointFriction("rotor_shaft", viscous=0.02, coulomb=0.2, speed=0.05)],
        drives=[DriveKloss("motor_shaft", MotorKloss(), ramp)], integrator=IntegratorRK4(step=1e-3))
    load = BodyLoad(torque=[0.0, 0.0, -1.5])
    for m in (ref, asm):
        m.initialize(0.0)
        m.apply_loads({"rotor": load})
    for k in range(150):
        ref.step(k * 0.01, 0.01)
        asm.step(k * 0.01, 0.01)
        q = asm.joint_coordinates()
        assert q["rotor_shaft"][1] == pytest.approx(ref.signals()["rotor_speed_rad_per_s"], abs=1e-9)
        assert q["motor_shaft"][1] == pytest.approx(4.8 * q["rotor_shaft"][1], rel=1e-14)
    assert asm.n_free == 1


def test_fixed_body_moves_with_its_parent():
    """A body fixed to a turning arm at (0.2, 0, 0.1) moves on a circle: v = w x r."""
    asm = MachineAssembly([Body("arm", 1.0, inertia=(1, 1, 1)), Body("tool", 0.5)],
                          [JointRevolute("a", None, "arm", motion=ProfileConstantSpeed(3.0)),
                           JointFixed("f", "arm", "tool", origin=(0.2, 0.0, 0.1))], gravity=(0, 0, 0))
    asm.initialize(0.0)
    asm.step(0.0, 0.25)
    st = asm.body_states()["tool"]
    assert st.position == pytest.approx([0.2 * math.cos(0.75), 0.2 * math.sin(0.75), 0.1], abs=1e-14)
    assert st.velocity == pytest.approx(np.cross([0, 0, 3.0], st.position), abs=1e-14)


def test_assembly_errors_name_the_problem():
    b = [Body("a", 1.0), Body("b", 1.0)]
    with pytest.raises(ValueError, match="bodies without a joint: b"):
        MachineAssembly(b, [JointRevolute("j", None, "a")])
    with pytest.raises(ValueError, match="child body 'c' is not a body"):
        MachineAssembly(b, [JointRevolute("j", None, "c")])
    with pytest.raises(ValueError, match="loop"):
        MachineAssembly(b, [JointRevolute("j", "b", "a"), JointRevolute("k", "a", "b")])
    with pytest.raises(ValueError, match="gear driven: joint 'x'"):
        MachineAssembly(b, [JointRevolute("j", None, "a"), JointRevolute("k", None, "b")], gears=[GearRatio("j", "x", 2)])
    with pytest.raises(ValueError, match="needs a revolute joint"):
        MachineAssembly(b, [JointPrismatic("j", None, "a"), JointRevolute("k", None, "b")],
                        torsional=[SpringDamperTorsional("j", 1.0)])
    with pytest.raises(ValueError, match="inertia"):
        Body("x", 1.0, inertia=(1.0, -2.0, 1.0))
