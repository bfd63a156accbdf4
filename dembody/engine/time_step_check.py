"""Time-step estimates of a simulation's particles and the warn/refuse rule applied to its dt.

The contacts looked at are those of the smallest particle of each material present against an equal
sphere of each material and against the walls: the stiffest, fastest contacts (docs/architecture.md,
"Time step").
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from dembody.engine.model import SimulationModel
from dembody.engine.walls import WallArrays
from dembody.materials import effective_mass
from dembody.particles.state import ParticleState
from dembody.physics import contact as laws
from dembody.physics.timestep import (
    TimeStepError,
    TimeStepWarning,
    assess_time_step,
    rayleigh_time,
    sticking_mode_critical_step,
)


def smallest_contacts(model: SimulationModel, p: ParticleState, walls: WallArrays):
    """Yields (material k, its smallest radius [m], partner material, R* [m], m* [kg]) for the
    smallest particle of each material present against an equal sphere of each material and the walls."""
    for k in np.unique(p.material):
        mat = model.materials.materials[k]
        r_min = float(p.radius[p.material == k].min())
        m_min = mat.density * 4.0 / 3.0 * math.pi * r_min ** 3
        partners = [(int(k2), r_min, m_min) for k2 in np.unique(p.material)]
        partners += [(int(wm), math.inf, math.inf) for wm in np.unique(walls.material)]
        for k2, r2, m2 in partners:
            r_eff = r_min * r2 / (r_min + r2) if math.isfinite(r2) else r_min
            yield int(k), r_min, k2, r_eff, effective_mass(m_min, m2)


def default_impact_speed(model: SimulationModel, p: ParticleState, walls: WallArrays) -> float:
    """Largest expected impact speed [m/s]: free fall over the domain height, the fastest initial
    particle and wall speeds, at least 1 m/s."""
    lo, hi = model.domain
    g = model.gravity
    height = float(np.dot(hi - lo, np.abs(g)) / max(np.linalg.norm(g), 1e-30))
    fall = math.sqrt(2.0 * np.linalg.norm(g) * max(height, 0.0))
    v_part = float(np.sqrt(np.max(np.sum(p.velocity ** 2, axis=1), initial=0.0)))
    v_wall = 0.0
    for spec_motion, row in zip(walls.motions, walls.geometry0):
        v_wall = max(v_wall, float(np.linalg.norm(spec_motion.velocity)),
                     float(np.linalg.norm(spec_motion.surface_velocity)))
        v_wall = max(v_wall, abs(spec_motion.angular_velocity) * row[11])
    return max(1.0, fall, v_part, v_wall)


def time_step_estimates(model: SimulationModel, p: ParticleState, walls: WallArrays,
                        max_impact_speed: float | None) -> tuple[float, float]:
    """(Rayleigh time [s], shortest contact duration [s]) of the particles present, at the largest
    expected impact speed (`max_impact_speed` [m/s], default `default_impact_speed`)."""
    if p.count == 0:
        return math.inf, math.inf
    speed = max_impact_speed or default_impact_speed(model, p, walls)
    rayleigh = math.inf
    contact = math.inf
    normal = laws.normal_model_info(model.normal_model)
    for k, r_min, k2, r_eff, m_eff in smallest_contacts(model, p, walls):
        mat = model.materials.materials[k]
        rayleigh = min(rayleigh, rayleigh_time(r_min, mat.density, mat.shear, mat.poisson_ratio))
        contact = min(contact, normal.contact_time(model.table[k, k2], m_eff, r_eff, speed))
    return rayleigh, contact


def sticking_critical_step(model: SimulationModel, p: ParticleState, walls: WallArrays,
                           max_impact_speed: float | None) -> float:
    """Critical step [s] of the stiffest sticking tangential mode (`sticking_mode_critical_step`):
    the contacts of `smallest_contacts` at the overlap of a Hertz impact at the largest expected
    impact speed (the stiffest a contact gets); pairs without friction cannot stick and are left
    out. inf without particles."""
    if p.count == 0:
        return math.inf
    speed = max_impact_speed or default_impact_speed(model, p, walls)
    critical = math.inf
    normal = laws.normal_model_info(model.normal_model)
    for k, _, k2, r_eff, m_eff in smallest_contacts(model, p, walls):
        row = model.table[k, k2]
        if row[laws.COL_FRICTION] <= 0.0:
            continue
        k_t, gamma_t = normal.tangential_at_impact(row, m_eff, r_eff, speed)
        critical = min(critical, sticking_mode_critical_step(m_eff, k_t, gamma_t))
    return critical


def check_time_step(model: SimulationModel, p: ParticleState, walls: WallArrays, max_impact_speed: float | None,
                    allow_unsafe: bool) -> str:
    """Warn (TimeStepWarning) when model.dt is above a safe fraction of the estimates; refuse
    (TimeStepError) when above the estimate itself, unless `allow_unsafe`. Returns the report text."""
    rayleigh, contact = time_step_estimates(model, p, walls, max_impact_speed)
    if not math.isfinite(rayleigh):
        return "no particles: time step not assessed"
    level, text = assess_time_step(model.dt, rayleigh, contact,
                                   sticking_critical_step(model, p, walls, max_impact_speed))
    if level == "refuse" and not allow_unsafe:
        raise TimeStepError(text + "; lower time.step or set time.allow_unsafe_step: true")
    if level != "ok":
        warnings.warn(text, TimeStepWarning, stacklevel=3)
    return text
