"""Progress of `dembody run` as a user sees it: the compile notice on a cold kernel cache and an ETA
that is always a finite number or "--" (never nan or inf)."""

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from dembody.io.progress import COMPILE_NOTICE, RateWindow, format_eta
from tests.conftest import small_bed_case

CASE = small_bed_case("progress_bed", count=200, seed=3, step=5e-5, end=0.02,
                      output={"interval": 0.005, "vtk": False})

ETA = re.compile(r"ETA (\S+)")


def _run(case_file: Path, out: Path, cache: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "DEMBODY_PROGRESS": "lines"}
    return subprocess.run([sys.executable, "-m", "dembody.cli", "run", str(case_file), "--out", str(out)],
                          capture_output=True, text=True, timeout=900, env=env)


def _assert_etas_finite(text: str) -> int:
    etas = ETA.findall(text)
    for value in etas:
        assert value == "--" or math.isfinite(float(value)), text
    for line in text.splitlines():
        if "ETA" in line:
            assert "nan" not in line and "inf" not in line, line
    return len(etas)


@pytest.mark.slow
def test_cold_cache_prints_the_compile_notice_and_finite_etas(tmp_path):
    case_file = tmp_path / "case.yaml"
    case_file.write_text(yaml.safe_dump(CASE))
    cache = tmp_path / "numba_cache"   # fresh: the kernels compile in this process
    cold = _run(case_file, tmp_path / "cold", cache)
    assert cold.returncode == 0, cold.stderr
    lines = cold.stderr.splitlines()
    assert lines[0] == COMPILE_NOTICE          # before anything else: the silent minute is explained
    assert _assert_etas_finite(cold.stderr) >= 2
    assert "finished progress_bed" in cold.stdout
    warm = _run(case_file, tmp_path / "warm", cache)   # the cache is filled now: no notice
    assert warm.returncode == 0, warm.stderr
    assert COMPILE_NOTICE not in warm.stderr
    assert _assert_etas_finite(warm.stderr) >= 2


def test_eta_is_dashes_until_a_rate_exists_and_follows_the_recent_rate():
    w = RateWindow(window_s=10.0)
    assert format_eta(w.eta(100.0)) == "ETA --"
    w.add(0.0, wall=0.0)
    assert format_eta(w.eta(100.0)) == "ETA --"
    w.add(0.0, wall=5.0)                     # no progress yet (compiling): still no rate
    assert w.rate() is None
    w.add(1.0, wall=60.0)                    # slow start: 1 unit in a minute
    for k in range(2, 30):
        w.add(float(k), wall=60.0 + (k - 1))  # then 1 unit/s
    assert w.rate() == pytest.approx(1.0)     # the slow start has left the window
    assert format_eta(w.eta(10.0)) == "ETA 10 s"
    for bad in (math.nan, math.inf, -1.0, None):
        assert format_eta(bad) == "ETA --"
    assert format_eta(125.0) == "ETA 2 min 5 s"
