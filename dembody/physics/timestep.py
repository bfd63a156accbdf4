"""Time-step estimates (docs/reference_dissertation.md section 2, Eq. 106-108): Rayleigh time, contact durations and the
critical step of a sticking contact's tangential mode (docs/calibration.md)."""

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


def hertz_impact_overlap(effective_mass: float, effective_radius: float, effective_young: float,
                         impact_speed: float) -> float:
    """Largest overlap [m] of an elastic Hertz impact at `impact_speed` [m/s]:
    (15 m* v^2 / (16 Y* sqrt(R*)))^(2/5) (the kinetic energy stored as 8/15 Y* sqrt(R*) delta^2.5)."""
    return (15.0 * effective_mass * impact_speed ** 2
            / (16.0 * effective_young * math.sqrt(effective_radius))) ** 0.4


# Tangential inverse mass of a sphere's contact point times its mass: 1/m + R^2/I = (1 + 5/2)/m.
STICKING_INVERSE_MASS = 3.5


def sticking_mode_critical_step(effective_mass: float, tangential_stiffness: float,
                                tangential_damping: float) -> float:
    """Largest stable step [s] of a sticking contact's tangential mode.

    A sticking contact is a spring k_t [N/m] with dashpot gamma_t [N s/m] between the contact points,
    whose inverse mass is 3.5 / m* (centre and spin of both spheres; m* [kg], m at a wall), so
    omega_t = sqrt(3.5 k_t / m*) and zeta_t = gamma_t / (2 sqrt(k_t m* / 3.5)). The explicit scheme with
    velocity damping is stable for omega dt < 2 (sqrt(1 + zeta^2) - zeta) (Belytschko, Liu, Moran,
    Nonlinear Finite Elements, section 6.3). Only sticking contacts carry the mode: low friction hides it.
    """
    if tangential_stiffness <= 0.0:
        return math.inf
    omega = math.sqrt(STICKING_INVERSE_MASS * tangential_stiffness / effective_mass)
    zeta = tangential_damping / (2.0 * math.sqrt(tangential_stiffness * effective_mass / STICKING_INVERSE_MASS))
    return 2.0 * (math.sqrt(1.0 + zeta * zeta) - zeta) / omega


# A step above this fraction of an estimate draws a warning; above the estimate itself it is refused.
RAYLEIGH_SAFE_FRACTION = 0.4   # usual DEM guidance is 20-40 % of the Rayleigh time
CONTACT_SAFE_FRACTION = 0.2    # at least five steps per contact at the largest impact speed


class TimeStepError(ValueError):
    """The time step is above the critical estimate."""


class TimeStepWarning(UserWarning):
    """The time step is above a safe fraction of an estimate."""


def suggested_time_step(rayleigh: float, contact: float, sticking: float = math.inf) -> float:
    """The largest step [s] `assess_time_step` calls ok: the smallest of RAYLEIGH_SAFE_FRACTION x the
    Rayleigh time, CONTACT_SAFE_FRACTION x the shortest contact and the sticking mode's limit [s]."""
    return min(RAYLEIGH_SAFE_FRACTION * rayleigh, CONTACT_SAFE_FRACTION * contact, sticking)


def assess_time_step(dt: float, rayleigh: float, contact: float, sticking: float = math.inf) -> tuple[str, str]:
    """Classify dt [s] against the Rayleigh time, the shortest contact duration and the critical step
    of the sticking tangential mode [s] (`sticking_mode_critical_step`; inf: not assessed).

    Returns (level, message) with level 'ok', 'warn' or 'refuse'; the message names the estimates
    and a suggested step. Above the sticking limit is a warning, not a refusal: only contacts that
    stick carry that mode, so whether it grows depends on the friction."""
    suggested = suggested_time_step(rayleigh, contact, sticking)
    text = (f"time step dt = {dt:.3g} s: Rayleigh time {rayleigh:.3g} s (dt is {dt / rayleigh:.0%} of it), "
            f"shortest contact {contact:.3g} s ({contact / dt:.1f} steps per contact)")
    if math.isfinite(sticking):
        text += f", sticking tangential mode stable below {sticking:.3g} s"
    text += f"; suggested dt <= {suggested:.3g} s"
    if dt > rayleigh or dt > contact:
        return "refuse", text + " - dt is above the critical estimate"
    if dt > sticking:
        return "warn", text + (" - dt is above the sticking tangential mode's limit: contacts that stick"
                               " (high friction) can blow up")
    if dt > suggested:
        return "warn", text
    return "ok", text
