"""`dembody elevator design|buckets|speeds` through typer's CliRunner."""

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dembody.cli import app

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "elevator" / "test_elevator_design.yaml"
SIM = ROOT / "cases" / "elevator" / "simulated_wss_table_5_3_loaded_cohesionless.json"

runner = CliRunner()


def test_design_json_of_the_sample_case():
    """Sample case (test elevator, eta_F 0.79): Eq. 10 gives 4.22/0.138 * 0.56e-3 * 675 * 0.79 =
    9.1317 kg/s; Eq. 9 gives Fr^2 = 8.8553, centrifugal discharge; units are in the output."""
    res = runner.invoke(app, ["elevator", "design", str(CASE), "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    mf = data["results"]["mass_flow"]
    assert mf["value"] == pytest.approx(9.1317, rel=1e-4)
    assert mf["unit"] == "kg/s" and mf["equation"] == "Eq. 10"
    assert data["results"]["froude_squared"]["value"] == pytest.approx(8.8553, rel=1e-4)
    assert data["results"]["discharge"]["value"] == "centrifugal"
    assert data["design_basis"] == "eq28"
    assert all("unit" in q for q in data["inputs"].values())


def test_design_text_with_simulated_wss_and_plot(tmp_path):
    """--simulated-wss adds an Eq. 34 column with W_SS = 63.16 J/kg (Table 5-3):
    F_WS = 63.16 * 0.29862 / 0.138 = 136.67 N; --plot writes a PNG."""
    png = tmp_path / "design.png"
    res = runner.invoke(app, ["elevator", "design", str(CASE), "--simulated-wss", str(SIM),
                              "--plot", str(png)])
    assert res.exit_code == 0, res.output
    assert "Eq. 34 (simulated W_SS)" in res.stdout
    assert "136.67" in res.stdout
    assert "Eq. 10" in res.stdout and "kg/s" in res.stdout
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    res = runner.invoke(app, ["elevator", "design", str(CASE), "--json", "--simulated-wss", str(SIM)])
    data = json.loads(res.stdout)
    assert data["scooping_variants"]["simulated"]["quantities"]["F_WS"]["value"] == pytest.approx(
        136.67, rel=1e-4)


def test_design_bad_case_exits_with_message(tmp_path):
    """A negative height, a fill grade above 1.5 and an unknown bucket size are all named."""
    bad = tmp_path / "bad.yaml"
    bad.write_text("elevator:\n  axis_distance_m: -5\n  bucket: {designation: 999x99}\n"
                   "design:\n  fill_grade: 1.6\n")
    res = runner.invoke(app, ["elevator", "design", str(bad)])
    assert res.exit_code == 2
    err = res.stderr
    assert "elevator.axis_distance_m = -5" in err
    assert "'999x99' is not in Tables 2-4 to 2-7" in err
    assert "design.fill_grade = 1.6" in err


def test_buckets_check_and_listing():
    """`buckets --check`: all 32 rows of Tables 2-4 to 2-7 match their print (exit 0), the
    repeated 80x75 row of Table 2-7 is named; `buckets --size 125x106-C` finds Table 2-6 row 1."""
    res = runner.invoke(app, ["elevator", "buckets", "--check", "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["rows_checked"] == 32 and data["mismatches"] == []
    assert [(d["table"], d["row"]) for d in data["duplicates"]] == [("2-7", 8)]
    res = runner.invoke(app, ["elevator", "buckets", "--size", "125x106-C"])
    assert res.exit_code == 0 and "Table 2-6 row 1" in res.stdout and "0.56 dm^3" in res.stdout
    res = runner.invoke(app, ["elevator", "buckets"])
    assert res.exit_code == 0 and "Table 2-7" in res.stdout
    res = runner.invoke(app, ["elevator", "buckets", "--size", "999x99"])
    assert res.exit_code == 2 and "not in Tables 2-4 to 2-7" in res.stderr


def test_speeds_check_reports_table_5_1():
    """`speeds`: classes of Table 5-1 all reproduced, Fr^2 rows II-VIII flagged (print implies
    r = 0.187 m instead of r_T = 0.205 m)."""
    res = runner.invoke(app, ["elevator", "speeds", "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["discharge_mismatches"] == []
    assert data["froude_mismatches"] == ["II", "III", "IV", "V", "VI", "VII", "VIII"]
    assert data["implied_radius_from_froude_m"]["mean"] == pytest.approx(0.187, abs=0.001)
