"""The run-time stability checks (dembody/engine/stability.py): non-finite values, the kinetic-energy
bound, particles flung out of the domain, and a diagnosis naming the time step against its estimates."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dembody.engine import time_step_check
from dembody.engine.stability import (
    CHECK_EVERY,
    ENERGY_FACTOR,
    StabilityMonitor,
    count_nonfinite_rows,
    scan_particles,
)
from dembody.io.build import build_simulation
from dembody.io.case import parse_case
from dembody.physics.timestep import TimeStepWarning
from tests.conftest import small_bed_case

BED = small_bed_case("stability_bed", count=200, seed=5, step=2e-5, end=0.01,
                     output={"interval": 0.005})


def bed(**time):
    case = parse_case({**BED, "time": {**BED["time"], **time}})
    sim = build_simulation(case)
    sim.prepare()
    return sim


def test_scan_counts_non_finite_rows_and_sums_the_energy_of_the_others():
    """One NaN velocity and one infinite angular velocity make two bad rows (the first named); the
    energy is 1/2 m v^2 + 1/2 I w^2 of the finite rows."""
    rng = np.random.default_rng(1)
    n = 50
    x, v, w = (rng.normal(size=(n, 3)) for _ in range(3))
    m, inertia = rng.uniform(1, 2, n), rng.uniform(0.1, 0.2, n)
    bad, first, energy, mass = scan_particles(x, v, w, m, inertia)
    assert (bad, first) == (0, -1)
    expected = 0.5 * np.sum(m * (v ** 2).sum(1) + inertia * (w ** 2).sum(1))
    assert energy == pytest.approx(expected, rel=1e-14)
    assert mass == pytest.approx(m.sum(), rel=1e-14)
    v[7, 1] = np.nan
    w[30, 2] = np.inf
    bad, first, energy, _ = scan_particles(x, v, w, m, inertia)
    assert (bad, first) == (2, 7)
    keep = np.ones(n, bool)
    keep[[7, 30]] = False
    assert energy == pytest.approx(0.5 * np.sum((m * (v ** 2).sum(1) + inertia * (w ** 2).sum(1))[keep]), rel=1e-14)
    assert count_nonfinite_rows(x) == 0
    x[3, 0] = -np.inf
    assert count_nonfinite_rows(x) == 1
    assert scan_particles(x, v, w, m, inertia)[:2] == (3, 3)


def test_a_settling_bed_passes_every_check():
    sim = bed()
    monitor = StabilityMonitor(sim)
    for _ in range(10):
        sim.step(CHECK_EVERY)
        assert monitor.check(sim) is None
    assert monitor.last_good_step == sim.step_count == 100


def test_a_nan_velocity_is_found_within_one_check_interval():
    """A NaN put into one velocity is reported at the next check with the particle's id, and the
    diagnosis keeps the last step that passed."""
    sim = bed()
    monitor = StabilityMonitor(sim)
    sim.step(20)
    assert monitor.check(sim) is None
    sim.particles.velocity[17, 2] = np.nan
    bad_id = int(sim.particles.ids[17])
    sim.step(CHECK_EVERY)
    d = monitor.check(sim)
    assert d is not None and d.check == "non-finite values"
    assert f"id {bad_id}" in d.detail or "removed as lost" in d.detail
    assert (d.step, d.last_good_step) == (30, 20)
    assert d.time == pytest.approx(30 * 2e-5)
    assert "time step is within its estimates" in d.cause  # dt is safe here: the cause lies elsewhere


def test_a_nan_position_removed_by_a_rebuild_is_still_reported():
    """A rebuild deletes particles outside the domain; one with a NaN position counts as non-finite,
    not as quietly lost."""
    sim = bed()
    monitor = StabilityMonitor(sim)
    lost = sim.lost_count
    sim.particles.position[5] = np.nan
    sim.force_rebuild()
    assert sim.lost_count == lost + 1  # the engine removed it
    assert not np.isnan(sim.particles.position).any()
    d = monitor.check(sim)
    assert d is not None and d.check == "non-finite values"
    assert "1 particles with a non-finite position were removed" in d.detail


def test_kinetic_energy_above_the_bound_is_reported_with_the_bound():
    """The bound is ENERGY_FACTOR x 1/2 M v_ref^2 with v_ref the default impact speed here (no bodies,
    no moving walls); the particles given an rms speed just above sqrt(ENERGY_FACTOR) v_ref trip it,
    just below do not."""
    sim = bed()
    monitor = StabilityMonitor(sim)
    p = sim.particles
    v_ref = time_step_check.default_impact_speed(sim.model, p, sim.walls)
    assert v_ref == pytest.approx(math.sqrt(2 * 9.81 * 0.1))  # free fall over the domain height
    mass = float(p.mass.sum())
    assert monitor.energy_bound(mass) == pytest.approx(ENERGY_FACTOR * 0.5 * mass * v_ref ** 2, rel=1e-12)
    p.angular_velocity[:] = 0.0
    direction = np.array([1.0, 1.0, 1.0]) / math.sqrt(3.0)
    p.velocity[:] = 0.99 * math.sqrt(ENERGY_FACTOR) * v_ref * direction
    assert monitor.check(sim) is None
    p.velocity[:] = 1.01 * math.sqrt(ENERGY_FACTOR) * v_ref * direction
    d = monitor.check(sim)
    assert d is not None and d.check == "kinetic energy"
    assert "exceeds its bound" in d.detail and "v_ref" in d.detail


def test_a_burst_of_particles_leaving_the_domain_is_reported():
    """More than 5 % (and more than 10) of the particles leaving the domain between two checks."""
    sim = bed()
    monitor = StabilityMonitor(sim)
    p = sim.particles
    p.position[:8, 2] = 0.2  # 8: below the minimum count
    sim.force_rebuild()
    assert monitor.check(sim) is None
    p.position[:15, 2] = 0.2  # 15 of 192 (7.8 %)
    sim.force_rebuild()
    d = monitor.check(sim)
    assert d is not None and d.check == "particles leaving the domain"
    assert "15 of 192 particles left the domain" in d.detail


def test_an_unsafe_step_is_named_with_its_estimates_and_the_remedy():
    """With `time.allow_unsafe_step` and a step above the Rayleigh time, the diagnosis says so and
    suggests a step below the estimates."""
    with pytest.warns(TimeStepWarning, match="above the critical estimate"):
        sim = bed(step=1e-3, allow_unsafe_step=True)
    monitor = StabilityMonitor(sim)
    sim.particles.velocity[0] = np.inf
    d = monitor.check(sim)
    assert d is not None and d.check == "non-finite values"
    assert "above its critical estimate" in d.cause and "allow_unsafe_step" in d.cause
    assert "lower time.step to" in d.remedy and "remove time.allow_unsafe_step" in d.remedy
    rayleigh, _ = sim.time_step_estimates()
    suggested = float(d.remedy.split("lower time.step to ")[1].split(" s")[0])
    assert suggested < rayleigh
    assert "unstable at t = " in d.text() and d.to_dict()["check"] == "non-finite values"


def test_non_finite_loads_of_a_first_state_are_found_before_any_kick():
    """A NaN in gravity is only in the loads before the first step: `check(loads=True)` (the runner's
    check of the state it starts from) finds it, so nothing of it is written."""
    sim = bed()
    monitor = StabilityMonitor(sim)
    sim.particles.force[3] = np.nan
    assert monitor.check(sim) is None  # velocities and positions are still finite
    d = monitor.check(sim, loads=True)
    assert d is not None and d.check == "non-finite values" and "in force" in d.detail
