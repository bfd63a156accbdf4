"""Coarse graining (docs/coarse_graining.md): the law, its refusals, the Beverloo helpers and a
quick-mode validation run (cylinder lift + slot discharge at factors 1 and 2) through the CLI."""

from __future__ import annotations

import json
import math

import pytest
from typer.testing import CliRunner

from dembody.calibration.coarse_grain import (
    MODES,
    beverloo_circular_ratio,
    beverloo_k_fit,
    beverloo_slot_ratio,
    check_factors,
    config_for,
    engine_time_step_check,
)
from dembody.calibration.common import BulkParameters
from dembody.calibration.cylinder_lift import cylinder_lift_case
from dembody.cli import app
from dembody.particles.coarse_grain import MAX_FACTOR, CoarseGrain


def test_law_scales_size_and_step_by_the_factor_and_keeps_the_material():
    cg = CoarseGrain(2.0)
    assert cg.diameter(0.003) == pytest.approx(0.006, rel=1e-15)
    assert cg.time_step(2.5e-5) == pytest.approx(5e-5, rel=1e-15)
    assert cg.parcels(8000) == pytest.approx(1000.0, rel=1e-15)  # F^3 fewer for the same bulk
    d = CoarseGrain(1.5).to_dict()
    assert d["scaled"] == {"diameter": 1.5, "mass": 1.5 ** 3, "time_step": 1.5}
    for kept in ("density", "youngs_modulus", "friction", "rolling_friction", "cohesion_energy_density"):
        assert kept in d["kept"]
    assert CoarseGrain().diameter(0.004) == 0.004  # factor 1: the real grains


@pytest.mark.parametrize("bad", [0.5, 0.999, MAX_FACTOR + 0.01, math.nan, math.inf, True, "2", None])
def test_bad_factor_is_refused_naming_the_field(bad):
    with pytest.raises(ValueError, match="coarse_grain factor"):
        CoarseGrain(bad)


def test_factor_list_needs_the_reference_and_no_repeats():
    assert check_factors([2, 1, 1.5]) == (1.0, 1.5, 2.0)
    with pytest.raises(ValueError, match="factors .* includes 1"):
        check_factors([1.5, 2])
    with pytest.raises(ValueError, match="factors .* each factor once"):
        check_factors([1, 2, 2.0])
    with pytest.raises(ValueError, match="coarse_grain factor"):
        check_factors([1, 5])
    with pytest.raises(ValueError, match="factors = \\(\\)"):
        check_factors([])


def test_geometry_too_small_for_the_coarse_grains_is_refused_naming_field_and_factor():
    config = config_for("quick")  # sized for factor 2 (9 mm grains)
    cyl, dd = config.at_factor(2.0)
    assert cyl.max_diameter == pytest.approx(2 * config.cylinder.max_diameter)
    assert dd.dt == pytest.approx(2 * config.drawdown.dt)
    with pytest.raises(ValueError, match="factor = 2.5, cylinder: cylinder_diameter"):
        config.at_factor(2.5)
    # Every preset holds its largest factor (2) in the tests' own checks.
    for preset in MODES.values():
        preset.at_factor(2.0)


def test_engine_refuses_a_step_above_the_critical_estimate():
    cyl, _ = config_for("quick").at_factor(1.0)
    params = BulkParameters()
    from dataclasses import replace

    check = engine_time_step_check(cylinder_lift_case(params, cyl))
    assert check["level"] in ("ok", "warn") and "Rayleigh time" in check["text"]
    with pytest.raises(ValueError, match="time.step = 0.001 s is refused"):
        engine_time_step_check(cylinder_lift_case(params, replace(cyl, dt=1e-3)))


def test_beverloo_ratios():
    a, length, d = 0.05, 0.075, 0.00425
    assert beverloo_slot_ratio(a, length, d, d) == 1.0
    assert beverloo_circular_ratio(a, d, d) == 1.0
    # Larger grains: a smaller effective slot; by hand for k = 1.5 and d -> 2d.
    expected = ((a - 1.5 * 2 * d) / (a - 1.5 * d)) ** 1.5 * ((length - 1.5 * 2 * d) / (length - 1.5 * d))
    assert beverloo_slot_ratio(a, length, d, 2 * d) == pytest.approx(expected, rel=1e-14)
    assert math.isnan(beverloo_slot_ratio(a, length, d, a))  # the effective slot closed
    # The fitted k gives back the ratio it was fitted to.
    for k in (0.7, 1.5, 2.3):
        ratio = beverloo_slot_ratio(a, length, d, 2 * d, k)
        assert beverloo_k_fit(ratio, a, length, d, 2 * d) == pytest.approx(k, rel=1e-9)
    assert math.isnan(beverloo_k_fit(1.05, a, length, d, 2 * d))  # more flow with larger grains: no k


def _uniform_moment(lo: float, hi: float, n: int) -> float:
    return (hi ** (n + 1) - lo ** (n + 1)) / ((n + 1) * (hi - lo))


@pytest.mark.slow
def test_quick_validation_run_through_the_cli(tmp_path):
    out = tmp_path / "cg"
    res = CliRunner().invoke(app, ["calibrate", "coarse-grain", "--quick", "--factors", "1,2", "--out", str(out),
                                   "--json", "-q"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout[res.stdout.index("{"):])
    stored = json.loads((out / "result.json").read_text())
    assert stored["command"].startswith("dembody ")  # the command line (here: pytest's arguments)
    assert stored["complete"] is True and stored["factors"] == [1.0, 2.0]
    assert (out / "coarse_grain.png").stat().st_size > 0
    assert (out / "factor_2" / "heap.png").exists() and (out / "factor_2" / "drawdown.png").exists()
    one, two = data["runs"]
    config = config_for("quick")
    # The step is scaled with the size, and the engine's own check accepted both.
    assert two["dt"] == pytest.approx(2 * one["dt"], rel=1e-15)
    assert two["cylinder_dt_run"] == pytest.approx(2 * config.cylinder.dt, rel=1e-15)
    for run in (one, two):
        assert run["cylinder_time_step_check"]["level"] in ("ok", "warn")
        assert run["drawdown_time_step_check"]["level"] in ("ok", "warn")
    # Same bulk: the solid mass is drawn to its target (overshooting by less than one grain), so the
    # counts differ by F^3 = 8 within the sampling of the size distribution (4 standard deviations).
    # The draw-down's target is a mass; the cylinder's a fill height over its packing region, whose
    # radius keeps a margin of 2.5 % of the largest grain (so it is 0.5 % smaller at factor 2).
    params = BulkParameters()
    lo, hi = config.cylinder.min_diameter, config.cylinder.max_diameter
    cv = math.sqrt(_uniform_moment(lo, hi, 6) / _uniform_moment(lo, hi, 3) ** 2 - 1.0)  # of the grain volume
    for factor, run in ((1.0, one), (2.0, two)):
        largest = params.density * math.pi / 6 * (factor * hi) ** 3
        cyl, dd = config.at_factor(factor)
        spec = cylinder_lift_case(params, cyl).particles[0]
        target = params.density * spec.packing_fraction * math.pi * spec.region.radius ** 2 * spec.fill_height
        assert run["cylinder_particles_lost"] == 0
        assert target <= run["cylinder_bulk_mass"] < target + largest
        target = dd.packing_fraction * dd.upper_width * dd.depth * dd.fill_height * params.density
        assert target <= run["drawdown_bulk_mass"] < target + largest
    for test in ("cylinder", "drawdown"):
        n1, n2 = one[f"{test}_particles"], two[f"{test}_particles"]
        volume_ratio = one[f"{test}_bulk_mass"] / two[f"{test}_bulk_mass"]
        sigma = cv * math.sqrt(1.0 / n1 + 1.0 / n2)
        assert abs(n1 / n2 / (8.0 * volume_ratio) - 1.0) < 4 * sigma + 1.0 / n2, (test, n1, n2)
        assert two[f"particle_ratio_{test}"] == pytest.approx(n1 / n2)
    # The discharge conserves mass: what left the upper box is in the lower one (none lost), and
    # the upper box held the whole settled fill when the shutter opened.
    for run in (one, two):
        assert run["drawdown_particles_lost"] == 0
        assert run["mass_lower"] + run["mass_left_upper"] == pytest.approx(run["mass_initial"], rel=1e-12)
        assert run["mass_initial"] == pytest.approx(run["drawdown_bulk_mass"], rel=1e-12)
        assert run["mass_lower"] > 0.5 * run["mass_initial"]  # it drained (the wedges stay)
        assert run["mass_flow"] > 0 and math.isfinite(run["cylinder_angle"])
    # The comparison fields are those of the two runs.
    assert two["mass_flow_relative"] == pytest.approx(two["mass_flow"] / one["mass_flow"] - 1.0, rel=1e-12)
    assert two["cylinder_angle_difference_deg"] == pytest.approx(two["cylinder_angle"] - one["cylinder_angle"])
    assert data["beverloo"]["slot_ratio"]["2"] < 1.0  # larger grains: Beverloo expects less flow


def test_cohesion_scaling_keeps_the_stress_or_the_bond_number():
    """'stress' keeps k (the cohesion force k A grows as F^2 with the contact area, as the contact
    forces do); 'bond' multiplies k by F so that a parcel's cohesion force against its weight
    (k A / (rho g d^3) ~ k d^2 / d^3 at the same strain) stays the real grain's; results say which."""
    from dembody.particles.coarse_grain import CoarseGrain
    assert CoarseGrain(2.0).cohesion_energy_density(1.5e5) == 1.5e5
    assert CoarseGrain(2.0, "bond").cohesion_energy_density(1.5e5) == 3.0e5
    d = CoarseGrain(1.5, "bond").to_dict()
    assert d["scaled"]["cohesion_energy_density"] == 1.5 and "cohesion_energy_density" not in d["kept"]
    with pytest.raises(ValueError, match="cohesion scaling = 'area'.*'stress', 'bond'"):
        CoarseGrain(2.0, "area")


def test_the_scoop_case_takes_the_cohesion_scaling():
    from dembody.elevator.scoop import ScoopSpec, pvc_fields
    assert pvc_fields(ScoopSpec(cohesion="none", cohesion_scaling="bond")) is None
    assert pvc_fields(ScoopSpec(cohesion="high"))["cohesion_energy_density"] == 1.5e5
    assert pvc_fields(ScoopSpec(cohesion="high", cohesion_scaling="bond"))["cohesion_energy_density"] == 3.0e5
    assert ScoopSpec(cohesion="high", cohesion_scaling="bond").label() == "v4.22_return_high_bond"
