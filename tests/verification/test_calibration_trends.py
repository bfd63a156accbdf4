"""Cylinder-lift test in quick mode: the heap angle grows with particle friction and with rolling
friction (issue 9; docs/reference_dissertation.md section 5, Fig. 4-16 shows both trends).

Quick mode is small (about 1,070 spheres of 4 mm, 40 mm cylinder, lift at 0.1 m/s, ~7 s each), so its
heap reads low and its direction-to-direction spread is 3-6 deg; steps of 0.3 in one coefficient
near mu_r = 0.4...0.7 are within that noise (mu 0.3: mu_r 0.4 -> 21.3 deg, 0.7 -> 21.7 deg). The
test therefore compares far-apart values (mu 0.1 vs 0.7 at mu_r 0.4: +6.8 / +9.4 deg for seeds 1 / 2;
mu_r 0.1 vs 0.4 at mu 0.7: +13.3 / +15.0 deg) and asks for at least 3 deg (docs/calibration.md).
"""

from __future__ import annotations

import pytest

from dembody.calibration.common import BulkParameters
from dembody.calibration.cylinder_lift import run_cylinder_lift


@pytest.fixture(scope="module")
def angles():
    out = {}
    for mu, mur in [(0.1, 0.4), (0.7, 0.4), (0.7, 0.1)]:
        out[(mu, mur)] = run_cylinder_lift(BulkParameters(friction=mu, rolling_friction=mur), mode="quick").angle
    return out


def test_angle_grows_with_particle_friction(angles):
    assert angles[(0.7, 0.4)] > angles[(0.1, 0.4)] + 3.0


def test_angle_grows_with_rolling_friction(angles):
    assert angles[(0.7, 0.4)] > angles[(0.7, 0.1)] + 3.0


def test_quick_heap_is_a_heap(angles):
    # Physical range: between a few degrees and the 45 deg a heap of frictional spheres does not pass.
    assert all(3.0 < a < 45.0 for a in angles.values())


def test_unsettled_column_retried_at_half_step_and_last_attempt_kept():
    """A column still moving after settle_max starts again at dt/2 (retry_unsettled); on the last
    attempt the run goes on and is flagged (column_at_rest False) instead of failing."""
    from dembody.calibration.cylinder_lift import config_for

    # settle_max below settle_min: the column can never be declared at rest.
    config = config_for("quick", settle_max=0.02, retry_unsettled=True)
    result = run_cylinder_lift(BulkParameters(), mode="quick", config=config, dt_halvings=1)
    assert [a["dt"] for a in result.dt_attempts] == [5e-5, 2.5e-5]
    assert "still moving after settle_max = 0.02 s at dt = 5e-05 s" in result.dt_attempts[0]["unstable"]
    assert result.dt_attempts[1]["unstable"] is None
    assert result.column_at_rest is False and result.config["dt"] == 2.5e-5
    assert result.angle > 5.0  # the run went on to a heap
