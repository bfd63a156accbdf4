"""A settled bed of 5,000 polydisperse spheres: overlaps stay small and the packing is random-close."""

import pytest

from dembody.studies.settled_bed import build_settling_bed, measure_bed, settle


@pytest.mark.slow
def test_settled_polydisperse_bed_overlap_and_packing():
    """5,000 spheres of 2.5-6 mm, Hertz-Mindlin + EPSD2, PVC friction (0.3, rolling 0.4), Young's
    modulus 1e8 Pa: max overlap below 1 % of the radius and packing fraction 0.55-0.64 (random loose
    to random close packing of frictional spheres).

    At the PVC preset's 1e7 Pa the Hertz law itself gives overlaps near 2 % at the bottom of a 7 cm
    bed (delta/r ~ (F / (Y* sqrt(R*)))^(2/3) / r with F ~ rho_bulk g h d^2), so the overlap criterion
    is checked at a tenfold modulus (overlaps scale as Y^(-2/3)), with the step reduced to match."""
    sim = build_settling_bed(count=5000, dt=1e-5, youngs_modulus=1e8, insertion_fraction=0.3)
    sim.check_time_step()
    settle(sim, duration=0.3)
    m = measure_bed(sim)
    assert m.kinetic_energy < 1e-5  # J: settled
    assert m.max_overlap_ratio < 0.01
    assert 0.55 <= m.packing_fraction <= 0.64
