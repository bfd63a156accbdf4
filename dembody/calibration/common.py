"""Shared pieces of the calibration studies: the bulk parameter set and its materials as case data."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from dembody.engine.simulation import ContactSettings
from dembody.studies.common import pvc_steel_case_part

# Sweep and parameter limits of the calibration (friction coefficients).
PARAMETER_MAX = 1.5
# A run that lost more than this fraction of its grains out of the domain blew up: no measurement.
LOST_FRACTION_LIMIT = 0.01
# How often a study that blew up is started again at half the time step before it gives up.
DT_HALVINGS = 2


@dataclass(frozen=True)
class BulkParameters:
    """DEM parameters of the PVC granulate being calibrated (docs/reference_dissertation.md section 5).

    friction: particle-particle sliding friction; rolling_friction: particle-particle (and wall) rolling
    friction (EPSD2); youngs_modulus [Pa]; restitution; wall_friction: PVC-steel sliding friction;
    wall_rolling_friction: PVC-steel rolling friction (None: the particle value); density [kg/m^3];
    friction_convention: how the Coulomb and rolling limits apply ('dembody' | 'liggghts', see
    `ContactSettings`)."""

    friction: float = 0.3
    rolling_friction: float = 0.4
    youngs_modulus: float = 1.0e7
    restitution: float = 0.2
    wall_friction: float = 0.377
    wall_rolling_friction: float | None = None
    density: float = 1350.0
    friction_convention: str = "dembody"

    def __post_init__(self) -> None:
        for name in ("friction", "rolling_friction", "wall_friction"):
            value = getattr(self, name)
            if not (0.0 <= value <= PARAMETER_MAX):
                raise ValueError(f"{name} = {value} is invalid; allowed: 0 ... {PARAMETER_MAX}")
        if self.wall_rolling_friction is not None and not (0.0 <= self.wall_rolling_friction <= PARAMETER_MAX):
            raise ValueError(f"wall_rolling_friction = {self.wall_rolling_friction} is invalid; "
                             f"allowed: 0 ... {PARAMETER_MAX}")
        if not self.youngs_modulus > 0:
            raise ValueError(f"youngs_modulus = {self.youngs_modulus} is invalid; allowed: > 0 Pa")
        if not (0.0 < self.restitution <= 1.0):
            raise ValueError(f"restitution = {self.restitution} is invalid; allowed: 0 < e <= 1")
        if not self.density > 0:
            raise ValueError(f"density = {self.density} is invalid; allowed: > 0 kg/m^3")
        self.contact_settings()  # checks friction_convention

    @classmethod
    def wheat(cls, **changes) -> "BulkParameters":
        """Wheat of Table 5-5 (REFERENCE.md section 5): particle friction 0.5, rolling friction 0.3, wall
        friction 0.47, solid density 743 / (1 - 0.402) kg/m^3 (bulk density over the porosity), and the
        `wheat` preset's Young's modulus 1e7 Pa and restitution 0.5 (not in the table); `changes`
        override fields."""
        from dembody.materials import preset

        m = preset("wheat")
        base = {"friction": 0.5, "rolling_friction": 0.3, "wall_friction": 0.47, "density": m.density,
                "youngs_modulus": m.youngs_modulus, "restitution": m.restitution}
        return cls(**(base | changes))

    def contact_settings(self) -> ContactSettings:
        """The contact model of the calibration studies: Hertz-Mindlin with EPSD2 rolling friction."""
        return ContactSettings(rolling="epsd2", friction_convention=self.friction_convention)

    def to_dict(self) -> dict:
        """Plain dict (JSON)."""
        return asdict(self)

    def case_part(self) -> dict:
        """The `materials`, `interactions` and `contact` sections of the studies' case dicts: 'pvc'
        (the bulk) and 'steel' (walls, floor, blade) with the PVC-steel pair set explicitly: sliding
        friction = wall_friction, rolling friction = wall_rolling_friction or the particle value,
        restitution = e; Hertz-Mindlin with EPSD2 rolling friction."""
        wall_mu_r = self.rolling_friction if self.wall_rolling_friction is None else self.wall_rolling_friction
        return pvc_steel_case_part(
            pvc={"friction": self.friction, "rolling_friction": self.rolling_friction,
                 "youngs_modulus": self.youngs_modulus, "restitution": self.restitution, "density": self.density},
            pair={"friction": self.wall_friction, "rolling_friction": wall_mu_r, "restitution": self.restitution},
            rolling="epsd2", friction_convention=self.friction_convention)


def check_diameters(min_diameter: float, max_diameter: float) -> None:
    """Refuse a size range that is not 0 < min_diameter <= max_diameter [m]."""
    if not max_diameter >= min_diameter > 0:
        raise ValueError(f"min_diameter = {min_diameter}, max_diameter = {max_diameter} are invalid; "
                         "allowed: 0 < min_diameter <= max_diameter [m]")


def mode_config(modes: dict, mode: str, changes: dict):
    """The preset config of `mode` from `modes` with fields changed (dataclasses.replace)."""
    from dataclasses import replace

    if mode not in modes:
        raise ValueError(f"mode = {mode!r} is unknown; allowed: {', '.join(modes)}")
    return replace(modes[mode], **changes)


def max_speed(sim) -> float:
    """Largest particle speed [m/s] of a simulation."""
    import numpy as np

    v = sim.particles.velocity[: sim.particles.count]
    return float(np.sqrt((v * v).sum(axis=1)).max(initial=0.0))


class StudyUnstable(RuntimeError):
    """A study run lost more than LOST_FRACTION_LIMIT of its grains: its time step is too large for
    the stiffest contacts it met (the stuck tangential and rolling springs of the smallest grains)."""


def check_stable(sim, grains: int) -> None:
    """Raise StudyUnstable when `sim` has lost more than LOST_FRACTION_LIMIT of its `grains`."""
    if sim.lost_count > LOST_FRACTION_LIMIT * max(1, grains):
        raise StudyUnstable(f"{sim.lost_count} of {grains} grains left the domain by t = {sim.time:.3f} s "
                            f"at dt = {sim.dt:g} s (limit {LOST_FRACTION_LIMIT:.0%})")


def run_with_time_step_fallback(run_once, config, halvings: int = DT_HALVINGS):
    """`run_once(config, last_attempt)`, started again with `config.dt` halved (up to `halvings`
    times) while it raises StudyUnstable; `last_attempt` tells it that no smaller step follows. The
    result gets `dt_attempts`: [{"dt": s, "unstable": reason or None}, ...]; when every attempt blew
    up, StudyUnstable names them all."""
    from dataclasses import replace

    if halvings < 0:
        raise ValueError(f"dt_halvings = {halvings} is invalid; allowed: >= 0")
    attempts = []
    for attempt in range(halvings + 1):
        try:
            result = run_once(config, attempt == halvings)
        except StudyUnstable as err:
            attempts.append({"dt": config.dt, "unstable": str(err)})
            config = replace(config, dt=0.5 * config.dt)
            continue
        attempts.append({"dt": config.dt, "unstable": None})
        result.dt_attempts = attempts
        return result
    raise StudyUnstable("every time step blew up: " + "; ".join(a["unstable"] for a in attempts))
