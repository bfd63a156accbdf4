"""Every example case in cases/ runs to its end at its own settings without a warning (issue 21)
and leaves a ParaView scene: the particle series, the walls where the case has analytic walls, the
meshes where it has meshes, and the pvpython script. Slow: the examples run in full (minutes)."""

import warnings
from pathlib import Path

import meshio
import pytest
from typer.testing import CliRunner

from dembody.cli import app
from dembody.io.case import load_case
from dembody.io.output import read_collection

CASES = Path(__file__).resolve().parents[2] / "cases"
EXAMPLES = sorted(CASES.glob("*.yaml"))


@pytest.mark.slow
@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs_to_its_end_without_a_warning(path, tmp_path):
    case = load_case(path)
    out = tmp_path / path.stem
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = CliRunner().invoke(app, ["run", str(path), "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    ours = [w for w in caught if "dembody" in str(w.filename) or issubclass(w.category, RuntimeWarning)]
    assert not ours, [f"{w.category.__name__}: {w.message}" for w in ours]
    assert "warning" not in result.output.lower(), result.output
    frames = read_collection(out / "particles.pvd")
    assert frames and frames[-1][0] == pytest.approx(case.time.end, abs=case.time.step)  # ran to its end
    assert (out / "walls.pvd").exists() == bool(case.walls)
    assert (out / "meshes.pvd").exists() == any(b.meshes for b in case.bodies)
    for series in ("walls.pvd", "meshes.pvd"):
        if (out / series).exists():
            last = meshio.read(out / read_collection(out / series)[-1][1])
            assert len(last.cells_dict["triangle"]) > 0
    assert (out / "paraview_scene.py").exists()
