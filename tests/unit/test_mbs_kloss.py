"""Kloss induction motor (thesis Eq. 131-133, Table 4-6) and the motor + belt + rotor model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from dembody.mbs import FrequencyRamp, MachineMotorRotor, MotorKloss, kloss_torque, kloss_torque_speed
from dembody.mbs.integrators import IntegratorRK4


def test_table_4_6_rated_and_breakdown_torque():
    """M_N = P_N / (2 pi N_N / 60) = 2.54 N m and M_k = 2.2 M_N = 5.588 N m (Table 4-6, Fig. 4-25);
    tolerance 5e-4 N m (the table's rounding)."""
    m = MotorKloss()
    assert m.rated_torque == pytest.approx(2.54, abs=5e-4)
    assert m.breakdown_torque == pytest.approx(5.588, abs=5e-4)


def test_breakdown_torque_at_breakdown_slip_exactly():
    """Eq. 131: M(s_k) = 2 M_k / (1 + 1) = M_k, to rounding (rel 1e-15), from slip and from speeds."""
    m = MotorKloss()
    assert kloss_torque(m.breakdown_slip, m.breakdown_torque, m.breakdown_slip) == pytest.approx(
        m.breakdown_torque, rel=1e-15)
    for f in (5.0, 25.0, 50.0):
        w_ref = m.field_speed(f)
        w = w_ref * (1.0 - m.breakdown_slip)  # Eq. 132 solved for w at s = s_k
        assert m.torque(w, f) == pytest.approx(m.breakdown_torque, rel=1e-12)


def test_breakdown_torque_is_the_maximum_over_slip():
    """The Kloss curve peaks at s = s_k with M_k (grid of 200001 slips in (0, 1]; peak location to 1e-5)."""
    m = MotorKloss()
    s = np.linspace(1e-6, 1.0, 200001)
    M = kloss_torque(s, m.breakdown_torque, m.breakdown_slip)
    assert s[np.argmax(M)] == pytest.approx(m.breakdown_slip, abs=1e-5)
    assert M.max() <= m.breakdown_torque * (1 + 1e-15)


def test_torque_at_rated_slip_is_rated_torque():
    """At the rated speed 1428.6 rpm, 50 Hz, p = 2 (s_N = 0.0476) the Kloss formula gives 2.517 N m, the
    rated 2.54 N m within 1.5 % (the formula with s_k = 0.2 is an approximation of the real curve)."""
    m = MotorKloss()
    w_rated = m.rated_speed_rpm * 2 * math.pi / 60
    assert m.slip(w_rated, 50.0) == pytest.approx((1500 - 1428.6) / 1500, rel=1e-12)
    assert m.torque(w_rated, 50.0) == pytest.approx(m.rated_torque, rel=0.015)


def test_zero_slip_zero_field_and_generator_sign():
    """M(0) = 0 (synchronous speed), M = 0 without field (f = 0, finite form of Eq. 131), and M < 0 above
    synchronous speed (generator), M odd in s."""
    m = MotorKloss()
    w_ref = m.field_speed(50.0)
    assert m.torque(w_ref, 50.0) == 0.0
    assert m.torque(0.0, 0.0) == 0.0 and m.torque(10.0, 0.0) == 0.0
    assert m.torque(1.1 * w_ref, 50.0) < 0
    assert kloss_torque(-0.1, 5.0, 0.2) == pytest.approx(-kloss_torque(0.1, 5.0, 0.2), rel=1e-15)
    assert kloss_torque_speed(0.9 * w_ref, w_ref, 5.0, 0.2) == pytest.approx(kloss_torque(0.1, 5.0, 0.2), rel=1e-12)


def test_starting_torque_of_the_kloss_formula():
    """M(s = 1) = 2 M_k / (s_k + 1/s_k) = 2.149 N m (Eq. 131); documented: not the datasheet's 2.1 M_N."""
    m = MotorKloss()
    assert m.torque(0.0, 50.0) == pytest.approx(2 * m.breakdown_torque / (0.2 + 5.0), rel=1e-12)
    assert m.torque(0.0, 50.0) == pytest.approx(2.149, abs=1e-3)


def test_frequency_ramp():
    """Linear inverter ramp f_start -> f_end over ramp_time from t_start [Hz]."""
    r = FrequencyRamp(f_end=50.0, ramp_time=2.0, f_start=5.0, t_start=1.0)
    assert [r(0.0), r(1.0), r(2.0), r(3.0), r(10.0)] == pytest.approx([5.0, 5.0, 27.5, 50.0, 50.0])
    assert FrequencyRamp(30.0, 0.0)(1e-9) == 30.0
    with pytest.raises(ValueError, match="ramp_time"):
        FrequencyRamp(50.0, -1.0)


def test_motor_rotor_reaches_the_steady_speed_of_torque_balance():
    """Steady state of MachineMotorRotor: i M(i w) = c w + T_c tanh(w / w_eps) - T_ext, solved by brentq;
    simulated speed after 3 s (ramp 1 s, RK4 1e-4 s) within 1e-6 relative."""
    t_ext = -2.0
    m = MachineMotorRotor(ramp=FrequencyRamp(50.0, 1.0), integrator=IntegratorRK4(step=1e-4))
    m.initialize(0.0)
    from dembody.mbs import BodyLoad

    m.apply_loads({"rotor": BodyLoad(torque=[0.0, 0.0, t_ext])})
    for k in range(300):
        m.step(k * 0.01, 0.01)
    w_ref = m.motor.field_speed(50.0) / m.ratio

    def balance(w):
        return m.ratio * m.motor.torque(m.ratio * w, 50.0) - m.friction_torque(w) + t_ext

    w_ss = brentq(balance, 0.5 * w_ref, w_ref)
    sig = m.signals()
    assert sig["rotor_speed_rad_per_s"] == pytest.approx(w_ss, rel=1e-6)
    assert sig["power_W"] == pytest.approx(sig["motor_torque_N_m"] * sig["motor_speed_rad_per_s"], rel=1e-12)
    assert sig["motor_speed_rad_per_s"] == pytest.approx(m.ratio * w_ss, rel=1e-6)
    st = m.body_states()["rotor"]
    assert st.angular_velocity == pytest.approx([0.0, 0.0, w_ss], rel=1e-6)


def test_motor_rotor_follows_the_ramp_speed_below_synchronous():
    """During the ramp the rotor stays below the field's rotor-side speed 2 pi f / (p i) (slip > 0)."""
    m = MachineMotorRotor(ramp=FrequencyRamp(50.0, 1.0))
    m.initialize(0.0)
    for k in range(100):
        m.step(k * 0.01, 0.01)
        s = m.signals()
        assert 0.0 < s["rotor_speed_rad_per_s"] < 2 * math.pi * s["frequency_Hz"] / (2 * 4.8)


def test_motor_data_are_checked():
    with pytest.raises(ValueError, match="breakdown_slip"):
        MotorKloss(breakdown_slip=1.5)
    with pytest.raises(ValueError, match="pole_pairs"):
        MotorKloss(pole_pairs=0)
    with pytest.raises(ValueError, match="ratio"):
        MachineMotorRotor(ratio=0.0)
