"""Induction motor by the Kloss formula with an inverter frequency ramp (thesis section 4.4.3.4).

    M(s) = 2 M_k / (s_k / s + s / s_k)          (Eq. 131)
    s    = (w_ref - w) / w_ref                  (Eq. 132)
    w_ref = 2 pi f / p                          (Eq. 133)

Motor data of Table 4-6 (datasheet): 400 V, 380 W, 1.09 A, cos phi 0.77, p = 2 pole pairs, 1430 rpm
(1428.6 rpm in the thesis' model, Fig. 4-25), rated torque 2.54 N m, breakdown factor M_k/M_N = 2.2
(M_k = 5.588 N m), starting factor 2.1, rotor inertia 0.00075 kg m^2; s_k = 0.2 (Fig. 4-25).

The formula is evaluated as M = 2 M_k s_k w_ref (w_ref - w) / (s_k^2 w_ref^2 + (w_ref - w)^2), which is
Eq. 131 multiplied through by w_ref^2 and stays finite at f = 0 (no field: M = 0) and at s = 0.
Note: with s_k = 0.2 the Kloss formula gives a starting torque M(1) = 2 M_k / (s_k + 1/s_k) = 2.15 N m,
not the datasheet's 2.1 x 2.54 = 5.33 N m; the thesis' model has the same property (documented in
docs/machine_models.md). The breakdown torque M_k is held constant over the inverter's frequency
(constant V/f below the rated frequency), as in the thesis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def kloss_torque(slip: float, breakdown_torque: float, breakdown_slip: float) -> float:
    """Eq. 131: motor torque [N m] at slip `slip` [-] for breakdown torque M_k [N m] and breakdown slip
    s_k [-]. Zero at s = 0, M_k at s = s_k, odd in s (generator for s < 0)."""
    return 2.0 * breakdown_torque * breakdown_slip * slip / (breakdown_slip * breakdown_slip + slip * slip)


def kloss_torque_speed(w: float, w_ref: float, breakdown_torque: float, breakdown_slip: float) -> float:
    """Eq. 131-132 from speeds: torque [N m] at shaft speed w [rad/s] and field speed w_ref [rad/s].
    Finite for w_ref = 0 (no field: 0 N m)."""
    dw = w_ref - w
    den = breakdown_slip * breakdown_slip * w_ref * w_ref + dw * dw
    if den == 0.0:
        return 0.0
    return 2.0 * breakdown_torque * breakdown_slip * w_ref * dw / den


@dataclass(frozen=True)
class MotorKloss:
    """Induction motor data (defaults: Table 4-6 and the thesis' Fig. 4-25).

    rated_power [W], rated_speed_rpm [1/min], pole_pairs [-], breakdown_factor M_k/M_N [-],
    breakdown_slip s_k [-], inertia [kg m^2] (motor rotor), plus datasheet-only values kept for the
    record: voltage [V], current [A], power_factor [-], starting_factor M_A/M_N [-].
    """

    rated_power: float = 380.0
    rated_speed_rpm: float = 1428.6
    pole_pairs: int = 2
    breakdown_factor: float = 2.2
    breakdown_slip: float = 0.2
    inertia: float = 0.00075
    voltage: float = 400.0
    current: float = 1.09
    power_factor: float = 0.77
    starting_factor: float = 2.1

    def __post_init__(self) -> None:
        for name in ("rated_power", "rated_speed_rpm", "breakdown_factor", "breakdown_slip", "inertia"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"motor.{name} must be a positive number, got {v!r}")
        if not (isinstance(self.pole_pairs, int) and self.pole_pairs >= 1):
            raise ValueError(f"motor.pole_pairs must be an integer >= 1, got {self.pole_pairs!r}")
        if self.breakdown_slip >= 1.0:
            raise ValueError(f"motor.breakdown_slip must be in (0, 1), got {self.breakdown_slip!r}")

    @property
    def rated_torque(self) -> float:
        """M_N = P_N / (2 pi N_N / 60) [N m] (Fig. 4-25): 2.540 N m for the defaults."""
        return self.rated_power / (2.0 * math.pi * self.rated_speed_rpm / 60.0)

    @property
    def breakdown_torque(self) -> float:
        """M_k = breakdown_factor * M_N [N m]: 5.588 N m for the defaults."""
        return self.breakdown_factor * self.rated_torque

    def field_speed(self, frequency: float) -> float:
        """Eq. 133: w_ref = 2 pi f / p [rad/s] for the inverter frequency f [Hz]."""
        return 2.0 * math.pi * frequency / self.pole_pairs

    def slip(self, w: float, frequency: float) -> float:
        """Eq. 132: slip [-] at shaft speed w [rad/s] and frequency f [Hz] (nan at f = 0)."""
        w_ref = self.field_speed(frequency)
        return (w_ref - w) / w_ref if w_ref != 0.0 else math.nan

    def torque(self, w: float, frequency: float) -> float:
        """Eq. 131-133: shaft torque [N m] at shaft speed w [rad/s] and frequency f [Hz]."""
        return kloss_torque_speed(w, self.field_speed(frequency), self.breakdown_torque, self.breakdown_slip)


@dataclass(frozen=True)
class FrequencyRamp:
    """Inverter start ramp: f(t) = f_start + (f_end - f_start) * clip((t - t_start) / ramp_time, 0, 1)
    [Hz]; ramp_time [s] = 0 gives a step at t_start."""

    f_end: float = 50.0
    ramp_time: float = 1.0
    f_start: float = 0.0
    t_start: float = 0.0

    def __post_init__(self) -> None:
        if not (self.ramp_time >= 0 and math.isfinite(self.ramp_time)):
            raise ValueError(f"ramp.ramp_time must be >= 0 s, got {self.ramp_time!r}")
        for name in ("f_start", "f_end"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"ramp.{name} must be a frequency >= 0 Hz, got {v!r}")

    def __call__(self, t: float) -> float:
        """Inverter frequency [Hz] at time t [s]."""
        if t <= self.t_start:
            return self.f_start
        if self.ramp_time == 0.0 or t >= self.t_start + self.ramp_time:
            return self.f_end
        return self.f_start + (self.f_end - self.f_start) * (t - self.t_start) / self.ramp_time
