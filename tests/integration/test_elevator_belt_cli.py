"""`dembody elevator belt`: the coupled bucket belt carrying grains over the head drum (a short run)."""

import json

import meshio
import numpy as np
import pytest
from typer.testing import CliRunner

from dembody.cli import app
from dembody.io.output import read_collection


@pytest.mark.slow
def test_belt_example_writes_the_scene_and_a_summary(tmp_path):
    out = tmp_path / "belt"
    result = CliRunner().invoke(app, ["elevator", "belt", "--quick", "--until", "0.01", "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["grains"] == 8                         # 2 buckets x 4 grains
    assert summary["grains_in_their_buckets_at_end"] == 8       # 0.01 s: still on the up-leg
    assert summary["simulated_time_s"] == pytest.approx(0.01)
    assert summary["steps"] == 250                        # dt = 4e-5 s
    particles = read_collection(out / "particles.pvd")
    meshes = read_collection(out / "meshes.pvd")
    assert [t for t, _ in particles] == pytest.approx([0.0, 0.01])
    assert len(meshes) == 2
    cloud = meshio.read(out / particles[-1][1])
    assert len(cloud.points) == 8
    buckets = meshio.read(out / meshes[-1][1])
    assert len(buckets.points) > 89 * 100                 # all 89 buckets are in the scene
    assert np.all(np.isfinite(cloud.points))
    rows = (out / "timeseries.csv").read_text().splitlines()
    assert len(rows) == 3                                 # header + t = 0 and t = 0.01 s


def test_belt_rejects_a_bad_speed(tmp_path):
    result = CliRunner().invoke(app, ["elevator", "belt", "--speed", "-1", "--out", str(tmp_path / "x")])
    assert result.exit_code == 2
    assert "--speed" in result.output and "allowed" in result.output
