"""Bucket series of Tables 2-4 to 2-7: data, lookup by size, and the table check (Eq. 32-33)."""

import dataclasses

import pytest

from dembody.elevator import buckets as bk


def test_tables_transcribed_row_counts():
    """Tables 2-4 ... 2-7 have 9, 10, 5 and 8 printed rows (32 in all)."""
    tables = bk.bucket_tables()
    assert [t.table for t in tables] == ["2-4", "2-5", "2-6", "2-7"]
    assert [len(t.rows) for t in tables] == [9, 10, 5, 8]


def test_table_check_all_rows_within_print_rounding():
    """Table check (Eq. 32: r_T/(r_T + e1), Eq. 33: l_T/r_T, r_T = D_T/2): every printed r_T/r_a
    and theta of Tables 2-4 to 2-7 is reproduced within half a unit of its last printed digit."""
    check = bk.check_bucket_tables()
    assert len(check.rows) == 32
    assert check.mismatches == []
    for r in check.rows:
        assert abs(r.rT_over_ra_computed - float(r.rT_over_ra_printed)) <= 0.0005 + 1e-9
        assert abs(r.theta_computed - float(r.theta_printed)) <= 0.0005 + 1e-9


def test_table_check_hand_value_125x106_C():
    """Table 2-6 row 1 (125 x 106, D_T = 0.40 m, l_T = 0.130 m): r_T = 0.2 m,
    r_T/r_a = 0.2/0.306 = 0.65359 (printed 0.654), theta = 0.13/0.2 = 0.650 (printed 0.650)."""
    row = next(r for r in bk.check_bucket_tables().rows if r.table == "2-6" and r.row == 1)
    assert row.rT_over_ra_computed == pytest.approx(0.65359, abs=1e-5)
    assert row.theta_computed == pytest.approx(0.65, abs=1e-12)
    assert row.rT_over_ra_printed == "0.654" and row.theta_printed == "0.650"


def test_table_check_exact_half_is_accepted():
    """Table 2-5 row 6: theta = 0.475/0.4 = 1.1875 exactly, printed 1.188: a rounding half,
    inside the print's interval."""
    row = next(r for r in bk.check_bucket_tables().rows if r.table == "2-5" and r.row == 6)
    assert row.theta_computed == pytest.approx(1.1875, abs=1e-12)
    assert row.theta_ok


def test_table_check_reports_a_wrong_row_instead_of_hiding_it():
    """The check flags a row whose printed theta is off (Table 2-6 row 2 altered to 0.810 while
    0.16/0.2 = 0.800) and names it in the text report; the package data stays untouched."""
    tables = list(bk.bucket_tables())
    t = tables[2]
    bad_row = dataclasses.replace(t.rows[1], printed=dict(t.rows[1].printed, theta="0.810"))
    tables[2] = dataclasses.replace(t, rows=(t.rows[0], bad_row, *t.rows[2:]))
    check = bk.check_bucket_tables(tables=tuple(tables))
    assert [(m.table, m.row) for m in check.mismatches] == [("2-6", 2)]
    assert check.mismatches[0].rT_over_ra_ok and not check.mismatches[0].theta_ok
    assert "Table 2-6 row 2 (200x140): theta" in check.to_text()
    assert bk.check_bucket_tables().mismatches == []


def test_table_check_reports_the_repeated_row_of_table_2_7():
    """Table 2-7 prints the 80 x 75 row twice (rows 1 and 8); kept as printed and reported."""
    dups = bk.check_bucket_tables().duplicates
    assert [(d.table, d.row, d.duplicate_of_row) for d in dups] == [("2-7", 8, 1)]


def test_lookup_by_size_and_series():
    """Lookup: 125x106-C is Table 2-6 row 1 (V_b 0.56 dm^3); plain 125x106 is in Tables 2-6 and
    2-7 (V_b 0.56 and 0.52 dm^3); 80x75 of Table 2-7 comes once; unknown sizes give no row."""
    rows = bk.lookup_bucket("125 x 106 - C")
    assert [(r.table, r.row) for r in rows] == [("2-6", 1)]
    assert rows[0].volume == pytest.approx(0.56e-3)
    assert rows[0].width == pytest.approx(0.125) and rows[0].projection == pytest.approx(0.106)
    both = bk.lookup_bucket("125x106")
    assert sorted(r.table for r in both) == ["2-6", "2-7"]
    assert sorted(r.volume for r in both) == pytest.approx([0.52e-3, 0.56e-3])
    assert len(bk.lookup_bucket("80x75", series="T2-7")) == 1
    assert bk.lookup_bucket("999x99") == []


def test_lookup_rejects_unknown_series_and_bad_designation():
    """Errors name the value and what is allowed."""
    with pytest.raises(ValueError, match="series 'Z' is unknown"):
        bk.lookup_bucket("125x106-Z")
    with pytest.raises(ValueError, match="not of the form"):
        bk.lookup_bucket("big bucket")
