"""Property-based test of the case front door (issue 19): case files generated from the example
cases (cases/*.yaml) with mutated values - numbers turned extreme, NaN, infinite, negative, huge or
tiny; strings, booleans, None, lists of the wrong length, empty mappings; keys deleted - either pass
`dembody check` (`dembody.io.check.check_case`, in-process) or are refused with the project's own
`CaseError`; never another exception. Every accepted case builds (simulation, and machine with the
coupling where the case has one).

Kept fast by construction: the packings of the example cases are cut to at most 40 particles before
mutating, a sixth of the mutations are plausible (a number scaled by -1, 0.5 ... 10: often still
valid, so accepted cases get built too), and the memory cap is set to 8 MB
(`DEMBODY_MAX_MEMORY_BYTES`), so a mutation asking for many particles is refused by the memory
estimate instead of being packed. The examples are drawn
deterministically (`derandomize=True`), so a failure reproduces."""

from __future__ import annotations

import copy
import math
import os
import tempfile
from pathlib import Path
from unittest import mock

import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from dembody.io.build import build_coupled, build_simulation
from dembody.io.check import check_case
from dembody.io.limits import MEMORY_ENV
from dembody.io.schema import CaseError

CASES = Path(__file__).resolve().parents[2] / "cases"
MAX_PARTICLES = 40
MEMORY_CAP = str(8 * 1024 * 1024)


def small(case: dict) -> dict:
    """The case with every packing cut to at most MAX_PARTICLES particles (by count)."""
    case = copy.deepcopy(case)
    for packing in case.get("particles") or []:
        for key in ("mass", "fill_height"):
            packing.pop(key, None)
        packing["count"] = min(int(packing.get("count") or MAX_PARTICLES), MAX_PARTICLES)
    return case


BASES = [small(yaml.safe_load(p.read_text())) for p in sorted(CASES.glob("*.yaml"))]


def paths(data, prefix=()):
    """Every key path (tuple of keys and list indices) in a nested case, inner nodes included."""
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for key, value in items:
        yield prefix + (key,)
        yield from paths(value, prefix + (key,))


EXTREMES = [0.0, -0.0, -1.0, 1e-300, -1e-300, 5e-324, 1e-12, 1e300, -1e300, math.inf, -math.inf, math.nan,
            2**63, -(2**63), 10**30, 1, 7, 1e9]
values = st.one_of(
    st.sampled_from(EXTREMES),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.booleans(),
    st.none(),
    st.text(max_size=6),
    st.sampled_from([[], [1.0], [1.0, 2.0], [0.0, 0.0, 0.0], [1.0, 2.0, 3.0, 4.0], {}, "1e-5", "inf", "nan"]),
    st.lists(st.sampled_from(EXTREMES), min_size=0, max_size=4),
)


@st.composite
def mutated_case(draw):
    case = copy.deepcopy(draw(st.sampled_from(BASES)))
    for _ in range(draw(st.integers(1, 3))):
        choices = list(paths(case))
        if not choices:
            break
        path = draw(st.sampled_from(choices))
        parent = case
        for key in path[:-1]:
            parent = parent[key]
        current = parent[path[-1]]
        how = draw(st.integers(0, 5))
        if how == 0:
            parent.pop(path[-1]) if isinstance(parent, list) else parent.pop(path[-1], None)
        elif how == 1 and isinstance(current, (int, float)) and not isinstance(current, bool):
            # a plausible change (often still valid, so that accepted cases get built too)
            factor = draw(st.sampled_from([-1.0, 0.5, 0.9, 1.1, 2.0, 10.0]))
            parent[path[-1]] = type(current)(current * factor)
        else:
            parent[path[-1]] = draw(values)
    return case


@pytest.mark.filterwarnings("ignore::dembody.physics.timestep.TimeStepWarning")  # mutated steps may warn
@settings(max_examples=100, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutated_case())
def test_check_accepts_or_raises_case_error_and_accepted_cases_build(case):
    with tempfile.TemporaryDirectory() as folder, mock.patch.dict(os.environ, {MEMORY_ENV: MEMORY_CAP}):
        path = Path(folder) / "case.yaml"
        path.write_text(yaml.safe_dump(case))
        try:
            report = check_case(path)
        except CaseError:
            event("refused")
            return
        event("accepted")
        sim = build_simulation(report.case)
        assert sim.particles.count == report.particles
        coupled = build_coupled(report.case, sim)
        if coupled is not None:
            coupled.close()


def test_the_unmutated_examples_pass_the_check(tmp_path):
    for k, case in enumerate(BASES):
        path = tmp_path / f"case_{k}.yaml"
        path.write_text(yaml.safe_dump(case))
        report = check_case(path)
        assert report.particles <= MAX_PARTICLES + 2
