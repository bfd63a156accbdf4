"""Materials, pair mixing (docs/reference_dissertation.md section 2, Eq. 114-120) and presets.

A `Material` holds the solid's elastic data; a contact between two materials uses the pair values
from `mix_pair`. Friction, rolling friction, restitution and cohesion are pair properties: by default
the smaller of the two materials' values (the weaker surface limits the contact), unless the case or
a preset gives the pair explicitly (PVC on steel: friction 0.377, docs/reference_dissertation.md section 5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

FRICTION_MAX = 10.0  # upper limit accepted for friction coefficients (dimensionless)


@dataclass(frozen=True)
class Material:
    """Solid material of particles or walls.

    Give either `youngs_modulus` or `shear_modulus` [Pa]; the other follows from the Poisson ratio
    (G = Y / (2 (1 + nu))). `density` [kg/m^3]; `restitution`, `friction`, `rolling_friction`
    dimensionless; `cohesion_energy_density` [J/m^3] for SJKR (0 = cohesionless).
    """

    name: str
    density: float
    poisson_ratio: float
    youngs_modulus: float | None = None
    shear_modulus: float | None = None
    restitution: float = 0.5
    friction: float = 0.5
    rolling_friction: float = 0.0
    cohesion_energy_density: float = 0.0

    def __post_init__(self) -> None:
        def bad(field_name: str, value: object, allowed: str) -> ValueError:
            return ValueError(f"material '{self.name}': {field_name} = {value!r} is invalid; allowed: {allowed}")

        if not (self.density > 0 and math.isfinite(self.density)):
            raise bad("density", self.density, "a finite value > 0 kg/m^3")
        if not (-1.0 < self.poisson_ratio < 0.5):
            raise bad("poisson_ratio", self.poisson_ratio, "-1 < nu < 0.5")
        if (self.youngs_modulus is None) == (self.shear_modulus is None):
            raise bad("youngs_modulus/shear_modulus", (self.youngs_modulus, self.shear_modulus),
                      "exactly one of the two")
        modulus = self.youngs_modulus if self.youngs_modulus is not None else self.shear_modulus
        if not (modulus > 0 and math.isfinite(modulus)):
            raise bad("youngs_modulus" if self.youngs_modulus is not None else "shear_modulus", modulus,
                      "a finite value > 0 Pa")
        if not (0.0 < self.restitution <= 1.0):
            raise bad("restitution", self.restitution, "0 < e <= 1")
        if not (0.0 <= self.friction <= FRICTION_MAX):
            raise bad("friction", self.friction, f"0 <= mu <= {FRICTION_MAX}")
        if not (0.0 <= self.rolling_friction <= FRICTION_MAX):
            raise bad("rolling_friction", self.rolling_friction, f"0 <= mu_r <= {FRICTION_MAX}")
        if not (self.cohesion_energy_density >= 0.0 and math.isfinite(self.cohesion_energy_density)):
            raise bad("cohesion_energy_density", self.cohesion_energy_density, "a finite value >= 0 J/m^3")

    @property
    def young(self) -> float:
        """Young's modulus Y [Pa]."""
        if self.youngs_modulus is not None:
            return self.youngs_modulus
        return 2.0 * self.shear_modulus * (1.0 + self.poisson_ratio)

    @property
    def shear(self) -> float:
        """Shear modulus G [Pa]."""
        if self.shear_modulus is not None:
            return self.shear_modulus
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))


@dataclass(frozen=True)
class PairProperties:
    """Contact properties of a material pair (the values a contact law uses).

    effective_young Y* [Pa] (Eq. 114), effective_shear G* [Pa] (Eq. 115), restitution e, friction mu,
    rolling_friction mu_r, cohesion_energy_density k_coh [J/m^3].
    """

    effective_young: float
    effective_shear: float
    restitution: float
    friction: float
    rolling_friction: float
    cohesion_energy_density: float


@dataclass(frozen=True)
class PairOverride:
    """Explicit pair values (None = use the default mixing)."""

    restitution: float | None = None
    friction: float | None = None
    rolling_friction: float | None = None
    cohesion_energy_density: float | None = None


def effective_young(a: Material, b: Material) -> float:
    """Y* [Pa]: 1/Y* = (1 - nu1^2)/Y1 + (1 - nu2^2)/Y2 (Eq. 114)."""
    return 1.0 / ((1.0 - a.poisson_ratio ** 2) / a.young + (1.0 - b.poisson_ratio ** 2) / b.young)


def effective_shear(a: Material, b: Material) -> float:
    """G* [Pa]: 1/G* = 2(2 - nu1)(1 + nu1)/Y1 + 2(2 - nu2)(1 + nu2)/Y2 (Eq. 115)."""
    return 1.0 / (2.0 * (2.0 - a.poisson_ratio) * (1.0 + a.poisson_ratio) / a.young
                  + 2.0 * (2.0 - b.poisson_ratio) * (1.0 + b.poisson_ratio) / b.young)


def effective_radius(r1: float, r2: float) -> float:
    """R* [m] = R1 R2 / (R1 + R2) (Eq. 116); a wall has infinite radius, R* = R1."""
    if math.isinf(r2):
        return r1
    return r1 * r2 / (r1 + r2)


def effective_mass(m1: float, m2: float) -> float:
    """m* [kg] = m1 m2 / (m1 + m2) (Eq. 117); a wall has infinite mass, m* = m1."""
    if math.isinf(m2):
        return m1
    return m1 * m2 / (m1 + m2)


def mix_pair(a: Material, b: Material, override: PairOverride | None = None) -> PairProperties:
    """Pair properties of materials a and b: elastic mixing by Eq. 114-115, surface values by the
    smaller of the two unless `override` gives them."""
    o = override or PairOverride()
    return PairProperties(
        effective_young=effective_young(a, b),
        effective_shear=effective_shear(a, b),
        restitution=o.restitution if o.restitution is not None else min(a.restitution, b.restitution),
        friction=o.friction if o.friction is not None else min(a.friction, b.friction),
        rolling_friction=(o.rolling_friction if o.rolling_friction is not None
                          else min(a.rolling_friction, b.rolling_friction)),
        cohesion_energy_density=(o.cohesion_energy_density if o.cohesion_energy_density is not None
                                 else min(a.cohesion_energy_density, b.cohesion_energy_density)),
    )


# Presets. PVC granulate: docs/reference_dissertation.md section 5 (Tables 4-2, 4-4, 5-4). The dissertation's modulus
# 1e7 Pa is read as Young's modulus: at shear modulus 1e7 Pa its dt = 5e-5 s is about 63 % of the
# Rayleigh time and a settled bed became unstable when the project was prepared.
PVC = Material(name="pvc", density=1350.0, poisson_ratio=0.30, youngs_modulus=1.0e7, restitution=0.20,
               friction=0.30, rolling_friction=0.40)
PVC_SHEAR_READING = replace(PVC, name="pvc_shear_reading", youngs_modulus=None, shear_modulus=1.0e7)
PVC_COHESIVE = replace(PVC, name="pvc_cohesive", cohesion_energy_density=1.5e5)  # section 5.2.3
STEEL = Material(name="steel", density=7850.0, poisson_ratio=0.30, youngs_modulus=2.1e11, restitution=0.5,
                 friction=0.5, rolling_friction=0.4)
WHEAT = Material(name="wheat", density=743.0 / (1.0 - 0.402), poisson_ratio=0.30, youngs_modulus=1.0e7,
                 restitution=0.5, friction=0.5, rolling_friction=0.3)  # Table 5-5 (bulk 743, porosity 0.402)

PRESETS: dict[str, Material] = {m.name: m for m in (PVC, PVC_SHEAR_READING, PVC_COHESIVE, STEEL, WHEAT)}

# Pair values the dissertation gives for preset pairs (wall friction against steel).
PRESET_PAIRS: dict[frozenset[str], PairOverride] = {
    frozenset({"pvc", "steel"}): PairOverride(friction=0.377),
    frozenset({"pvc_shear_reading", "steel"}): PairOverride(friction=0.377),
    frozenset({"pvc_cohesive", "steel"}): PairOverride(friction=0.377),
    frozenset({"wheat", "steel"}): PairOverride(friction=0.47),
}


def preset(preset_name: str, **changes: object) -> Material:
    """A preset material (`pvc`, `pvc_cohesive`, `pvc_shear_reading`, `steel`, `wheat`), optionally
    with changed fields; the material keeps the preset's name unless `name` is among the changes."""
    if preset_name not in PRESETS:
        raise ValueError(f"preset = {preset_name!r} is unknown; allowed: {', '.join(sorted(PRESETS))}")
    base = PRESETS[preset_name]
    if "youngs_modulus" in changes and "shear_modulus" not in changes:
        changes["shear_modulus"] = None
    if "shear_modulus" in changes and "youngs_modulus" not in changes:
        changes["youngs_modulus"] = None
    return replace(base, **changes)


@dataclass
class MaterialTable:
    """Materials of a simulation by index, with the pair table the kernels read."""

    materials: list[Material] = field(default_factory=list)
    overrides: dict[frozenset[str], PairOverride] = field(default_factory=dict)
    preset_of: dict[str, str] = field(default_factory=dict)  # material name -> preset name

    def index(self, name: str) -> int:
        """Index of material `name`; a clear error if it is not defined."""
        for k, m in enumerate(self.materials):
            if m.name == name:
                return k
        known = ", ".join(m.name for m in self.materials) or "none defined"
        raise ValueError(f"material = {name!r} is not defined; defined materials: {known}")

    def add(self, material: Material, preset_name: str | None = None) -> int:
        """Add a material (names must be unique) and return its index."""
        if any(m.name == material.name for m in self.materials):
            raise ValueError(f"material name {material.name!r} is defined twice")
        self.materials.append(material)
        if preset_name:
            self.preset_of[material.name] = preset_name
        return len(self.materials) - 1

    def pair(self, i: int, j: int) -> PairProperties:
        """Mixed properties of materials i and j."""
        a, b = self.materials[i], self.materials[j]
        key = frozenset({a.name, b.name})
        override = self.overrides.get(key)
        if override is None:
            preset_key = frozenset({self.preset_of.get(a.name, a.name), self.preset_of.get(b.name, b.name)})
            override = PRESET_PAIRS.get(preset_key)
        return mix_pair(a, b, override)
