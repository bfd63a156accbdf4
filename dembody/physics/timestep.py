"""Time-step estimates (REFERENCE.md section 2, Eq. 106-108): Rayleigh time and contact durations."""

from __future__ import annotations

import math


def rayleigh_time(radius: float, density: float, shear_modulus: float, poisson_ratio: float) -> float:
    """Rayleigh time step [s] of a sphere: pi R sqrt(rho/G) / (0.1631 nu + 0.8766)."""
    return math.pi * radius * math.sqrt(density / shear_modulus) / (0.1631 * poisson_ratio + 0.8766)


def hertz_contact_time(effective_mass: float, effective_radius: float, effective_young: float,
                       impact_speed: float) -> float:
    """Duration [s] of an elastic Hertz impact at `impact_speed` [m/s]:
    2.87 (m*^2 / (R* Y*^2 v))^(1/5)."""
    return 2.87 * (effective_mass ** 2 / (effective_radius * effective_young ** 2 * impact_speed)) ** 0.2


def hooke_contact_time(effective_mass: float, normal_stiffness: float) -> float:
    """Duration [s] of an undamped linear-spring contact: pi sqrt(m*/k_n) (half period of Eq. 106)."""
    return math.pi * math.sqrt(effective_mass / normal_stiffness)


# A step above this fraction of an estimate draws a warning; above the estimate itself it is refused.
RAYLEIGH_SAFE_FRACTION = 0.4   # usual DEM guidance is 20-40 % of the Rayleigh time
CONTACT_SAFE_FRACTION = 0.2    # at least five steps per contact at the largest impact speed


class TimeStepError(ValueError):
    """The time step is above the critical estimate."""


class TimeStepWarning(UserWarning):
    """The time step is above a safe fraction of an estimate."""


def assess_time_step(dt: float, rayleigh: float, contact: float) -> tuple[str, str]:
    """Classify dt [s] against the Rayleigh time and the shortest contact duration [s].

    Returns (level, message) with level 'ok', 'warn' or 'refuse'; the message names the estimates
    and a suggested step."""
    suggested = min(RAYLEIGH_SAFE_FRACTION * rayleigh, CONTACT_SAFE_FRACTION * contact)
    text = (f"time step dt = {dt:.3g} s: Rayleigh time {rayleigh:.3g} s (dt is {dt / rayleigh:.0%} of it), "
            f"shortest contact {contact:.3g} s ({contact / dt:.1f} steps per contact); "
            f"suggested dt <= {suggested:.3g} s")
    if dt > rayleigh or dt > contact:
        return "refuse", text + " - dt is above the critical estimate"
    if dt > suggested:
        return "warn", text
    return "ok", text
