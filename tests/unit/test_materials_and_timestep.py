"""Materials, mixing (Eq. 114-117) and time-step estimates (Eq. 106-108, Rayleigh, Hertz)."""

import math

import pytest

from dembody.materials import (
    Material,
    MaterialTable,
    effective_mass,
    effective_radius,
    effective_shear,
    effective_young,
    preset,
)
from dembody.physics.timestep import (
    assess_time_step,
    hertz_contact_time,
    hertz_impact_overlap,
    rayleigh_time,
    sticking_mode_critical_step,
)


def test_effective_moduli_of_identical_materials():
    """Eq. 114: Y* = Y / (2 (1 - nu^2)); Eq. 115: G* = Y / (4 (2 - nu)(1 + nu)) for equal materials."""
    m = preset("pvc")
    assert effective_young(m, m) == pytest.approx(1e7 / (2 * (1 - 0.09)), rel=1e-12)
    assert effective_shear(m, m) == pytest.approx(1e7 / (4 * 1.7 * 1.3), rel=1e-12)


def test_shear_and_young_readings_convert():
    """G = Y / (2 (1 + nu)): the shear reading of 1e7 Pa is Young's modulus 2.6e7 Pa."""
    assert preset("pvc_shear_reading").young == pytest.approx(2.6e7, rel=1e-12)
    assert preset("pvc").shear == pytest.approx(1e7 / 2.6, rel=1e-12)


def test_effective_radius_and_mass_with_walls():
    """Eq. 116-117; a wall (infinite radius and mass) leaves the particle's own values."""
    assert effective_radius(1.0, 3.0) == pytest.approx(0.75)
    assert effective_radius(2.0, math.inf) == 2.0
    assert effective_mass(2.0, 2.0) == pytest.approx(1.0)
    assert effective_mass(2.0, math.inf) == 2.0


def test_preset_pair_pvc_steel_friction_and_case_override():
    """PVC on steel takes the dissertation's wall friction 0.377; an explicit override wins."""
    from dembody.materials import PairOverride

    table = MaterialTable()
    table.add(preset("pvc"), "pvc")
    table.add(preset("steel"), "steel")
    assert table.pair(0, 1).friction == 0.377
    assert table.pair(0, 0).friction == 0.3
    table.overrides[frozenset({"pvc", "steel"})] = PairOverride(friction=0.5)
    assert table.pair(1, 0).friction == 0.5


@pytest.mark.parametrize("field, value, fragment", [
    ("friction", -0.1, "friction = -0.1"), ("poisson_ratio", 0.5, "poisson_ratio = 0.5"),
    ("restitution", 0.0, "restitution = 0.0"), ("density", -1.0, "density = -1.0")])
def test_bad_material_values_are_named(field, value, fragment):
    kwargs = dict(name="x", density=1000.0, poisson_ratio=0.3, youngs_modulus=1e7)
    kwargs[field] = value
    with pytest.raises(ValueError, match="allowed"):
        try:
            Material(**kwargs)
        except ValueError as err:
            assert fragment in str(err)
            raise


def test_dissertation_step_against_rayleigh_time_of_4mm_pvc():
    """docs/reference_dissertation.md section 5: dt = 5e-5 s is about 63 % of the Rayleigh time of a 4 mm PVC sphere at
    shear modulus 1e7 Pa and about 39 % at Young's modulus 1e7 Pa."""
    shear = preset("pvc_shear_reading")
    young = preset("pvc")
    t_shear = rayleigh_time(0.002, 1350.0, shear.shear, 0.3)
    t_young = rayleigh_time(0.002, 1350.0, young.shear, 0.3)
    assert 5e-5 / t_shear == pytest.approx(0.63, abs=0.02)
    assert 5e-5 / t_young == pytest.approx(0.39, abs=0.02)


def test_hertz_contact_time_scaling():
    """t_c ~ v^(-1/5) and ~ Y*^(-2/5) (elastic Hertz impact)."""
    base = hertz_contact_time(1e-4, 1e-3, 1e7, 1.0)
    assert hertz_contact_time(1e-4, 1e-3, 1e7, 32.0) == pytest.approx(base / 2.0, rel=1e-12)
    assert hertz_contact_time(1e-4, 1e-3, 1e7 * 2 ** 2.5, 1.0) == pytest.approx(base / 2.0, rel=1e-12)


def test_time_step_levels():
    assert assess_time_step(1e-6, 1e-4, 1e-4)[0] == "ok"
    assert assess_time_step(5e-5, 1e-4, 1e-2)[0] == "warn"
    level, text = assess_time_step(2e-4, 1e-4, 1e-2)
    assert level == "refuse" and "suggested dt" in text


def test_time_step_above_the_sticking_limit_warns_but_is_not_refused():
    level, text = assess_time_step(5e-5, 1e-3, 1e-2, sticking=3e-5)
    assert level == "warn" and "sticking tangential mode" in text and "3e-05" in text
    assert assess_time_step(2.5e-5, 1e-3, 1e-2, sticking=3e-5)[0] == "ok"


def test_hertz_impact_overlap_stores_the_kinetic_energy():
    """At the largest overlap the impact's kinetic energy 1/2 m* v^2 is the Hertz spring's energy
    8/15 Y* sqrt(R*) delta^2.5 (the integral of Eq. 110-111)."""
    m_eff, r_eff, y_eff, speed = 5.7e-6, 6.25e-4, 5.5e6, 1.3
    delta = hertz_impact_overlap(m_eff, r_eff, y_eff, speed)
    assert 8.0 / 15.0 * y_eff * math.sqrt(r_eff) * delta ** 2.5 == pytest.approx(0.5 * m_eff * speed ** 2, rel=1e-12)


def test_sticking_mode_critical_step_limits():
    """Undamped: the central-difference limit omega dt = 2 with omega = sqrt(3.5 k / m); a critically
    damped mode (zeta = 1) is limited to 2 (sqrt(2) - 1) / omega; no spring, no limit."""
    k, m = 100.0, 1e-5
    omega = math.sqrt(3.5 * k / m)
    assert sticking_mode_critical_step(m, k, 0.0) == pytest.approx(2.0 / omega, rel=1e-12)
    critical_damping = 2.0 * math.sqrt(k * m / 3.5)
    assert sticking_mode_critical_step(m, k, critical_damping) == pytest.approx(2.0 * (math.sqrt(2.0) - 1.0) / omega,
                                                                                 rel=1e-12)
    assert math.isinf(sticking_mode_critical_step(m, 0.0, 0.0))
