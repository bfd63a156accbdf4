"""Geometry of the test rig (docs/reference_dissertation.md section 6) and its bad-input errors (issue 4)."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from dembody.cli import app
from dembody.rig.geometry import RigGeometry


def test_default_rig_numbers():
    """Bucket 125 x 106 with 0.9 dm^3 water fill (3 %) on the plate at 0.129 m; its outermost point at
    0.129 + 0.106 m plus the lip's corner; axis height = that radius + 30 mm clearance; the bucket
    reaches 85 mm into the 115 mm bed; the bare plates stay above the bed."""
    g = RigGeometry()
    assert g.water_fill_volume() == pytest.approx(0.9e-3, rel=0.03)
    assert 0.235 <= g.outer_radius < 0.25
    assert g.resolved_axis_height() == pytest.approx(g.outer_radius + 0.03, abs=1e-12)
    assert g.lowest_bucket_height() == pytest.approx(0.03, abs=1e-12)
    assert g.resolved_axis_height() - g.lever_arm > g.fill_height
    lo, hi = g.bucket_mesh_on_cross().bounds()
    assert hi[2] == pytest.approx(-0.129, abs=1e-9)       # back plate on the plate at the lever arm
    assert hi[1] - lo[1] == pytest.approx(0.125, abs=1e-9)


@pytest.mark.parametrize("changes, message", [
    ({"fill_height": 0.6}, "fill_height = 0.6 .*bin_height = 0.58"),
    ({"axis_height": 0.2}, "axis_height = 0.2 .*through the bin floor"),
    ({"bin_depth": 0.1}, "bucket.width_m"),
    ({"lever_arm": -0.1}, "lever_arm"),
])
def test_bad_geometry_is_refused(changes, message):
    with pytest.raises(ValueError, match=message):
        RigGeometry(**changes)


@pytest.mark.parametrize("args, message", [
    (["--series", "I", "--frequency", "0"], "0 < f <= 50 Hz"),
    (["--series", "II", "--frequency", "55"], "above the motor's rated 50 Hz"),
    (["--series", "IV", "--frequency", "10"], "allowed: I, II, III"),
    (["--series", "III", "--frequency", "5", "--fill-height", "0.7"], "fill_height = 0.7"),
    (["--series", "III", "--frequency", "5", "--axis-height", "0.1"], "through the bin floor"),
    (["--series", "I", "--frequency", "10", "--machine", "simulink"], "builtin, fmu"),
])
def test_rig_cli_refuses_bad_input_before_running(tmp_path, args, message):
    """Clear errors before any simulation runs (nothing is written to --out)."""
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["rig", *args, "--out", str(out)])
    assert res.exit_code == 2
    assert message.replace(".*", "") in res.output or __import__("re").search(message, res.output)
    assert not out.exists()


def test_rig_cli_series_one_json(tmp_path):
    """`dembody rig --series I --frequency 50 --json`: 400 W peak (the fit), 3 revolutions or more."""
    import json

    res = CliRunner().invoke(app, ["rig", "--series", "I", "--frequency", "50", "--json", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout[res.stdout.index("{"):res.stdout.rindex("}") + 1])
    assert data["peak_power_W"] == pytest.approx(400.0, rel=5e-3)
    assert data["revolutions"] >= 3.0
