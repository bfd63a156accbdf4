"""The test rig's drive alone (series I and II, thesis section 4.4.3.4; docs/reference_dissertation.md section 6)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from dembody.rig.drive import FITTED_RAMP_RATE, RigDrive, check_frequency, fit_no_load, run_drive


@pytest.mark.parametrize("frequency", [5.0, 25.0, 50.0])
def test_no_load_steady_speed_is_synchronous_speed_less_the_slip_at_the_friction_torque(frequency):
    """Eq. 131-133: at steady state the Kloss torque equals the friction torque / i; the slip of that
    torque (stable branch s = s_k (a - sqrt(a^2 - 1)), a = M_k / M) reduces the synchronous speed
    2 pi f / p, and the belt divides it by i = 4.8. Simulated speed after 3 s within 1e-6."""
    d = RigDrive()
    run = run_drive(d, frequency, frequency / d.ramp_rate + 3.0)
    w_sync = 2.0 * math.pi * frequency / 2 / 4.8
    m = d.coulomb_friction / 4.8
    a = d.motor.breakdown_torque / m
    s = 0.2 * (a - math.sqrt(a * a - 1.0))
    assert 0.0 < s < 0.2
    assert run.cross_speed_rpm[-1] * math.pi / 30.0 == pytest.approx(w_sync * (1.0 - s), rel=1e-6)
    assert d.steady_cross_speed(frequency) == pytest.approx(w_sync * (1.0 - s), rel=1e-12)


def test_fitted_ramp_gives_400_W_peak_at_50_Hz_and_peak_power_linear_in_frequency():
    """Series I (Fig. 4-23): peak no-load power about 400 W at 50 Hz, linear in f. Re-fitting the ramp
    rate gives the stored value (0.1 %); the peak power per Hz is the same at 10, 30, 50 Hz (1 %)."""
    fitted = fit_no_load(RigDrive(ramp_rate=50.0), 400.0, parameter="ramp_rate")
    assert fitted == pytest.approx(FITTED_RAMP_RATE, rel=1e-3)
    d = RigDrive()
    per_hz = [run_drive(d, f, f / d.ramp_rate + 1.0).peak_power / f for f in (10.0, 30.0, 50.0)]
    assert per_hz[-1] * 50.0 == pytest.approx(400.0, rel=5e-3)
    assert max(per_hz) / min(per_hz) < 1.01


def test_eccentric_mass_makes_the_power_oscillate_with_the_rotation_period():
    """Series II: 4 kg at 0.129 m lifts and lowers once per revolution, so the power oscillates with the
    rotation period 2 pi / omega (mean spacing of the upward mean crossings of the steady part within
    2 %) and its swing is about the lifting power m g r omega (within 25 %: slip and inertia smooth it)."""
    d = replace(RigDrive(), eccentric_mass=4.0)
    f = 20.0
    run = run_drive(d, f, 6.0, dt=1e-3)
    steady = run.t > 1.5
    p = run.power_W[steady] - run.power_W[steady].mean()
    omega = np.mean(run.cross_speed_rpm[steady]) * math.pi / 30.0
    up = np.nonzero((p[:-1] < 0.0) & (p[1:] >= 0.0))[0]
    assert len(up) >= 4
    period = np.mean(np.diff(run.t[steady][up]))
    assert period == pytest.approx(2.0 * math.pi / omega, rel=0.02)
    lift = 4.0 * 9.81 * 0.129 * omega
    assert 0.5 * np.ptp(run.power_W[steady]) == pytest.approx(lift, rel=0.25)


@pytest.mark.parametrize("mass", [0.0, 4.0])
def test_builtin_and_fmu_drives_agree(mass):
    """The built-in MachineMotorRotor and the motor_rotor FMU compiled from its C source give the same
    speed and power curves at 15 Hz (issue 4 asks 0.5 %; they share the scheme, so far closer)."""
    d = replace(RigDrive(), eccentric_mass=mass)
    a = run_drive(d, 15.0, 1.5, "builtin")
    b = run_drive(d, 15.0, 1.5, "fmu")
    assert np.max(np.abs(a.cross_speed_rpm - b.cross_speed_rpm)) <= 5e-3 * np.max(a.cross_speed_rpm)
    assert np.max(np.abs(a.power_W - b.power_W)) <= 5e-3 * np.max(a.power_W)
    assert a.started and b.started


@pytest.mark.parametrize("frequency, message", [(0.0, "0 < f <= 50 Hz"), (-5.0, "0 < f <= 50 Hz"),
                                                (60.0, "above the motor's rated 50 Hz"),
                                                (float("nan"), "0 < f <= 50 Hz")])
def test_bad_frequencies_are_refused(frequency, message):
    with pytest.raises(ValueError, match=message):
        check_frequency(frequency)


def test_frequency_above_rated_with_explicit_override():
    assert check_frequency(60.0, allow_above_rated=True) == 60.0


@pytest.mark.parametrize("field, value", [("ratio", 0.0), ("coulomb_friction", -1.0), ("ramp_rate", float("inf")),
                                          ("breakdown_scaling", "linear")])
def test_bad_drive_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        RigDrive(**{field: value})


def test_default_cross_inertia_is_the_geometry_s():
    """The drive's default cross inertia is the steel cross + bucket of the default rig geometry (0.1 %)."""
    from dembody.rig.geometry import RigGeometry

    assert RigDrive().cross_inertia == pytest.approx(RigGeometry().cross_inertia(), rel=1e-3)
