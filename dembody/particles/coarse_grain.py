"""Coarse graining: grains larger by a factor F with the same material, so a bulk of hundreds of
thousands of 2.5-6 mm grains runs as F^3 fewer parcels (docs/coarse_graining.md).

The law (a "constant stress" scaling: the same bulk density, the same stresses at the same depth):
- scaled: every grain diameter by F (the size distribution's shape kept), hence the mass by F^3;
  the time step may grow by F (the Rayleigh time and the Hertz contact time are proportional to the
  grain size at a fixed impact speed), and the engine's own check judges it;
- kept: solid density, Young's modulus, Poisson's ratio, restitution, sliding friction, rolling
  friction (EPSD2: a dimensionless coefficient times the contact's normal force and rolling radius)
  and the SJKR cohesion energy density k [J/m^3]. Why k is kept: under a bed of height H the mean
  contact force grows as rho g H d^2 ~ F^2, and Hertz then gives an overlap ~ d (the same strain),
  so the contact area grows as F^2 and the cohesion force k A as F^2 too: cohesion keeps its ratio to
  the contact forces and its stress k A / d^2 (the granular Bond number against the grain's own
  weight falls as 1 / F, which matters only for single grains and thin layers). The alternative
  `cohesion="bond"` scales k by F instead, which keeps the Bond number of a single grain (its
  cohesion force against its weight) and doubles the cohesive stress at F = 2: the choice for
  cohesive bulk where single grains and thin layers (a bucket's heap, a film) decide.
What it costs in accuracy is measured, not assumed: `dembody.calibration.coarse_grain` runs the
cylinder lift and a slot discharge at factors 1, 1.5 and 2 side by side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

MAX_FACTOR = 4.0
COHESION_SCALINGS = ("stress", "bond")


@dataclass(frozen=True)
class CoarseGrain:
    """Grain scale factor F [-] (1 = the real grains, up to `MAX_FACTOR`)."""

    factor: float = 1.0
    cohesion: str = "stress"     # 'stress': k kept; 'bond': k x F (module docstring)

    def __post_init__(self) -> None:
        f = self.factor
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not math.isfinite(f) or not 1.0 <= f <= MAX_FACTOR:
            raise ValueError(f"coarse_grain factor = {f!r} is not allowed (allowed: 1 ... {MAX_FACTOR:g}; 1 = real grains)")
        if self.cohesion not in COHESION_SCALINGS:
            raise ValueError(f"coarse_grain cohesion scaling = {self.cohesion!r} is not allowed (allowed: "
                             f"{', '.join(map(repr, COHESION_SCALINGS))})")

    def cohesion_energy_density(self, k_real: float) -> float:
        """The SJKR cohesion energy density [J/m^3] of the parcels from the real grains' k_real."""
        return float(k_real) * (self.factor if self.cohesion == "bond" else 1.0)

    def diameter(self, d_m: float) -> float:
        """A real grain diameter d [m] as its coarse parcel's diameter [m]."""
        return float(d_m) * self.factor

    def time_step(self, dt_real_s: float) -> float:
        """The step [s] for the coarse grains from the step for the real ones (proportional to size)."""
        return float(dt_real_s) * self.factor

    def parcels(self, real_grains: float) -> float:
        """How many parcels stand for `real_grains` grains of the same size distribution."""
        return float(real_grains) / self.factor ** 3

    def to_dict(self) -> dict:
        """The factor and what is scaled and kept, for results."""
        scaled = {"diameter": self.factor, "mass": self.factor ** 3, "time_step": self.factor}
        kept = ["density", "youngs_modulus", "poisson_ratio", "restitution", "friction", "rolling_friction"]
        if self.cohesion == "bond":
            scaled["cohesion_energy_density"] = self.factor
        else:
            kept.append("cohesion_energy_density")
        return {"factor": self.factor, "cohesion_scaling": self.cohesion, "scaled": scaled, "kept": kept}
