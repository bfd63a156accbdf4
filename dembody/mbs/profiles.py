"""Prescribed-motion profiles for joints: q(t) [rad or m] with its first two time derivatives.

A profile is any callable `profile(t) -> (q, q_dot, q_ddot)`; these are the common ones. Superpose
with `ProfileSum`. Units follow the joint: rad, rad/s, rad/s^2 (revolute) or m, m/s, m/s^2 (prismatic).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable


def _finite(name: str, v: float) -> float:
    if not (isinstance(v, (int, float)) and math.isfinite(v)):
        raise ValueError(f"{name} must be a finite number, got {v!r}")
    return float(v)


def _positive(name: str, v: float, unit: str) -> float:
    """`v` as a float when finite and > 0, else a ValueError naming the field, its unit and the value."""
    if not (_finite(name, v) > 0):
        raise ValueError(f"{name} must be > 0 {unit}, got {v!r}")
    return float(v)


@dataclass(frozen=True)
class ProfileConstant:
    """q(t) = value."""

    value: float = 0.0

    def __call__(self, t: float) -> tuple[float, float, float]:
        return self.value, 0.0, 0.0


@dataclass(frozen=True)
class ProfileConstantSpeed:
    """q(t) = q0 + speed (t - t0)."""

    speed: float
    q0: float = 0.0
    t0: float = 0.0

    def __post_init__(self) -> None:
        _finite("ProfileConstantSpeed.speed", self.speed)

    def __call__(self, t: float) -> tuple[float, float, float]:
        return self.q0 + self.speed * (t - self.t0), self.speed, 0.0


@dataclass(frozen=True)
class ProfileRampSpeed:
    """Speed rises linearly from 0 at t0 to `speed` at t0 + ramp_time (constant acceleration), then
    stays; q(t0) = q0."""

    speed: float
    ramp_time: float
    q0: float = 0.0
    t0: float = 0.0

    def __post_init__(self) -> None:
        _finite("ProfileRampSpeed.speed", self.speed)
        _positive("ProfileRampSpeed.ramp_time", self.ramp_time, "s")

    def __call__(self, t: float) -> tuple[float, float, float]:
        tau = t - self.t0
        if tau <= 0:
            return self.q0, 0.0, 0.0
        acc = self.speed / self.ramp_time
        if tau < self.ramp_time:
            return self.q0 + 0.5 * acc * tau * tau, acc * tau, acc
        return self.q0 + 0.5 * self.speed * self.ramp_time + self.speed * (tau - self.ramp_time), self.speed, 0.0


@dataclass(frozen=True)
class ProfileSine:
    """q(t) = offset + amplitude sin(2 pi frequency t + phase); frequency [Hz], phase [rad]."""

    amplitude: float
    frequency: float
    phase: float = 0.0
    offset: float = 0.0

    def __post_init__(self) -> None:
        _finite("ProfileSine.amplitude", self.amplitude)
        _positive("ProfileSine.frequency", self.frequency, "Hz")

    def __call__(self, t: float) -> tuple[float, float, float]:
        w = 2.0 * math.pi * self.frequency
        arg = w * t + self.phase
        s, c = math.sin(arg), math.cos(arg)
        return self.offset + self.amplitude * s, self.amplitude * w * c, -self.amplitude * w * w * s


class ProfileSum:
    """Superposition of profiles: q = sum of the parts' q (and derivatives)."""

    def __init__(self, *parts: Callable[[float], tuple[float, float, float]]) -> None:
        if not parts:
            raise ValueError("ProfileSum needs at least one profile")
        self.parts = parts

    def __call__(self, t: float) -> tuple[float, float, float]:
        q = qd = qdd = 0.0
        for p in self.parts:
            a, b, c = p(t)
            q, qd, qdd = q + a, qd + b, qdd + c
        return q, qd, qdd
