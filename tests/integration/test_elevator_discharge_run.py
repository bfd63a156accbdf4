"""The coupled discharge run at the head (issue 24), quick mode (F = 3, two buckets): every grain
ends in exactly one destination and the masses add up; the discharge starts on the head drum;
the CLI writes its files and refuses bad input."""

import json

import pytest
from typer.testing import CliRunner

from dembody.cli.main import app

runner = CliRunner()


def test_quick_discharge_accounts_for_every_grain(tmp_path):
    """4.22 m/s (Fr^2 = 8.86, centrifugal): the masses of the destinations add up to the grains
    packed in (to rounding), none left in flight or in a bucket at the end (the run goes on 0.3 s
    after the last bucket leaves the head), each bucket starts to empty on the drum (between
    entering it, -90 deg, and leaving it, +90 deg); result.json, discharge.png, case.yaml written."""
    result = runner.invoke(app, ["elevator", "discharge", "--quick", "--out", str(tmp_path / "d"), "--json", "--quiet"])
    assert result.exit_code == 0, result.output
    r = json.loads(result.stdout)
    assert r["mass_balance"]["relative_error"] < 1e-12
    d = r["destinations"]
    assert sum(v["count"] for v in d.values()) == r["grains"] > 100
    assert d["in flight"]["fraction"] + d["in bucket"]["fraction"] < 0.02
    assert d["chute"]["fraction"] > 0.2
    for b in r["buckets"]:
        assert -90.0 < b["start_angle_deg"] < 90.0 and b["released"] == b["grains"]
    assert r["pole_height"]["class"] == "centrifugal"
    released = sum(b["released"] for b in r["buckets"])
    assert sum(sum(a["destinations"].values()) for a in r["by_release_angle"]) == released
    for name in ("result.json", "discharge.png", "case.yaml", "command.txt"):
        assert (tmp_path / "d" / name).exists()


@pytest.mark.parametrize("args, words", [
    (["--fill", "0"], ["fill", "0", "greater than 0"]),
    (["--fill", "1.2"], ["fill", "1.2", "less than or equal to 1"]),
    (["--stiffness", "-5"], ["stiffness_n_m_per_rad", "-5"]),
    (["--material", "wheat"], ["wheat", "issue 20", "allowed: 'pvc'"]),
])
def test_bad_discharge_input_is_refused_before_any_run(tmp_path, args, words):
    result = runner.invoke(app, ["elevator", "discharge", "--out", str(tmp_path / "d"), *args])
    assert result.exit_code != 0
    for w in words:
        assert w in result.output, result.output
    assert not (tmp_path / "d" / "result.json").exists()
