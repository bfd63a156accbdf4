"""Table 5-1 (speed series of the test elevator) against Eq. 9 and Table 2-2."""

import math

import pytest

from dembody.elevator.speeds import check_speed_table


def test_table_5_1_discharge_classes_reproduced():
    """Table 2-2 with Eq. 9 (r_T = 0.205 m, r_T/r_a = 0.659) gives the printed class in all
    8 rows of Table 5-1."""
    c = check_speed_table()
    assert len(c.rows) == 8
    assert c.discharge_mismatches == []


def test_table_5_1_froude_row_VIII_hand_value():
    """Eq. 9, row VIII: Fr^2 = 4.22^2/(9.81 * 0.205) = 8.8553 with the model's r_T; the print says
    9.701. The check marks that row as not matching."""
    c = check_speed_table()
    row = c.rows[-1]
    assert row.series == "VIII"
    assert row.froude_squared_eq9 == pytest.approx(8.8553, rel=1e-4)
    assert not row.froude_squared_ok


def test_table_5_1_print_is_self_consistent_with_one_radius():
    """The printed Fr^2 of rows II-VIII all follow Eq. 9 with one radius r* = v^2/(g Fr^2) taken
    from row VIII (4.22^2/(9.81 * 9.701) = 0.18713 m), within the rounding of printed v (+-0.005)
    and Fr^2 (+-0.0005); r* is 9 % below r_T = 0.205 m, so Eq. 9 with r_T misses rows II-VIII
    and the check lists exactly those."""
    c = check_speed_table()
    r_star = 4.22**2 / (9.81 * 9.701)
    assert r_star == pytest.approx(0.18713, abs=1e-5)
    for row in c.rows[1:]:
        v, fr_p = row.belt_speed_printed, float(row.froude_squared_printed)
        lo = (v - 0.005) ** 2 / (9.81 * r_star)
        hi = (v + 0.005) ** 2 / (9.81 * r_star)
        assert lo - 0.0005 <= fr_p <= hi + 0.0005, row.series
    assert r_star / 0.205 - 1.0 == pytest.approx(-0.087, abs=0.002)
    assert [r.series for r in c.froude_mismatches] == ["II", "III", "IV", "V", "VI", "VII", "VIII"]
    mean, lo, hi = c.implied_radius()
    assert lo > 0.185 and hi < 0.189


def test_table_5_1_rpm_and_speed_imply_0_211_m():
    """Printed N and v: r = v/omega, row VIII 4.22/(2 pi 191/60) = 0.21099 m, not 0.205 m."""
    row = check_speed_table().rows[-1]
    assert row.radius_from_rpm_m == pytest.approx(4.22 / (2 * math.pi * 191 / 60), rel=1e-12)
    assert row.radius_from_rpm_m == pytest.approx(0.21099, abs=1e-5)


def test_table_5_1_froude_from_rpm_reproduced_with_0_2379_m():
    """The printed Fr^2 follow Fr^2 = omega_N^2 r / g with one radius r = 9.701 * 9.81 / omega_191^2
    = 0.23788 m (row VIII) in rows II-VIII within the rounding of N (+-0.5 rpm) and Fr^2; with the
    drum radius r_T = 0.205 m the rpm column gives 8.360 at 191 rpm (hand value
    (2 pi 191 / 60)^2 * 0.205 / 9.81 = 8.3600)."""
    from dembody.elevator.speeds import (
        TABLE_5_1_FROUDE_RADIUS_M,
        TABLE_5_1_RPM_FROUDE_RADIUS_M,
        TABLE_5_1_SPEED_RADIUS_M,
    )

    assert TABLE_5_1_RPM_FROUDE_RADIUS_M == pytest.approx(0.23788, abs=1e-5)
    assert TABLE_5_1_RPM_FROUDE_RADIUS_M == pytest.approx(TABLE_5_1_SPEED_RADIUS_M ** 2 / TABLE_5_1_FROUDE_RADIUS_M,
                                                          rel=1e-12)
    c = check_speed_table()
    for row in c.rows[1:]:
        fr_p = float(row.froude_squared_printed)
        lo = (2 * math.pi * (row.drum_speed_rpm - 0.5) / 60) ** 2 * TABLE_5_1_RPM_FROUDE_RADIUS_M / 9.81
        hi = (2 * math.pi * (row.drum_speed_rpm + 0.5) / 60) ** 2 * TABLE_5_1_RPM_FROUDE_RADIUS_M / 9.81
        assert lo - 0.0005 <= fr_p <= hi + 0.0005, row.series
        assert 0.2375 < row.radius_from_rpm_froude_m < 0.2381, row.series
    assert c.rows[-1].froude_squared_from_rpm == pytest.approx(8.3600, rel=1e-4)


def test_table_5_1_row_VIII_9_70_within_1_percent_with_the_print_radius():
    """Issue 5: 4.22 m/s gives Fr^2 = 9.70 within 1 % -- only with the radius the print implies,
    r = 0.18713 m (Eq. 9 form v^2 / (g r)); with r_T = 0.205 m it is 8.855 (-8.7 %)."""
    from dembody.elevator.equations import froude_squared
    from dembody.elevator.speeds import TABLE_5_1_FROUDE_RADIUS_M

    assert froude_squared(4.22, TABLE_5_1_FROUDE_RADIUS_M, 9.81) == pytest.approx(9.70, rel=0.01)
    assert froude_squared(4.22, 0.205, 9.81) / 9.701 - 1 == pytest.approx(-0.0872, abs=5e-4)
    for row in check_speed_table().rows[1:]:        # all reproducible rows within 1 %
        fr = froude_squared(row.belt_speed_printed, TABLE_5_1_FROUDE_RADIUS_M, 9.81)
        assert fr == pytest.approx(float(row.froude_squared_printed), rel=0.01), row.series
