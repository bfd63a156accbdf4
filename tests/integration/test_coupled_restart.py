"""Coupled checkpoints: the pendulum impact case (cases/pendulum_impact.yaml) stopped half-way, before the
impact at 0.59 s, and resumed with `dembody run --restart` in a new process ends in the same state as
the uninterrupted run, bit for bit, with the built-in machine, the co-simulation FMU and the
model-exchange FMU, FMI 2.0 and 3.0; a checkpoint without a machine state is refused with the reason."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dembody.cli import app
from dembody.fmi.build import build_fmu
from dembody.io.output import read_checkpoint
from tests.conftest import without_serialization

CASES = Path(__file__).resolve().parents[2] / "cases"
HALF_STEP = 7000  # 0.35 s of 5e-5 s: the bob is still on its way down
END_STEP = 14000  # 0.7 s: the contact (about 0.587 ... 0.615 s) is over


@pytest.fixture(scope="module")
def pendulum_fmus(tmp_path_factory):
    """The example pendulum FMU compiled from its C sources, as FMI 2.0 and as FMI 3.0."""
    folder = tmp_path_factory.mktemp("fmu_restart")
    return {2: build_fmu("pendulum", folder), 3: build_fmu("pendulum", folder, fmi_version=3)}


def pendulum_case(machine: str, fmu: Path | None) -> dict:
    """cases/pendulum_impact.yaml with its built-in machine, or with the pendulum FMU as co-simulation
    (RK4 inside, 1e-5 s) or model exchange (our RK4, 1e-5 s) - the machines of
    `dembody verify pendulum-impact --machine builtin|fmu-cs|fmu-me|fmu3-cs|fmu3-me`."""
    case = yaml.safe_load((CASES / "pendulum_impact.yaml").read_text())
    if machine == "builtin":
        return case
    case["machine"] = {
        "type": "fmu", "fmu": str(fmu), "interface": "co-simulation" if machine.endswith("-cs") else "model-exchange",
        "parameters": {"L": 1.0, "m": 64.2236, "g": 9.81, "phi0": 1.5707963267948966},
        "variables": {"bodies": {"bob": {
            "inputs": {"force_x": "force_x", "force_y": "force_y", "torque_z": "torque_z"},
            "outputs": {"position_x": "x", "position_y": "y", "position_z": {"offset": 0.0},
                        "velocity_x": "vx", "velocity_y": "vy", "angular_velocity_z": "omega"}}}},
    }
    if machine.endswith("-cs"):
        case["machine"]["parameters"]["cs_step"] = 1e-5
    else:
        case["machine"]["integrator"] = {"method": "rk4", "step": 1e-5}
    return case


def write_case(tmp_path: Path, case: dict, name: str) -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(case))
    return path


def dembody(*args: str) -> subprocess.CompletedProcess:
    """The CLI in a new process (a fresh FMU instance, nothing shared with this one)."""
    return subprocess.run([sys.executable, "-m", "dembody.cli", *args], capture_output=True, text=True, timeout=900,
                          env=dict(os.environ))


def checkpoint(out: Path, step: int) -> dict:
    return read_checkpoint(out / "checkpoints" / f"checkpoint_{step:09d}.npz")


@pytest.mark.parametrize("machine", ["builtin", "fmu-cs", "fmu-me", "fmu3-cs", "fmu3-me"])
def test_pendulum_impact_stopped_half_way_resumes_to_the_bit(tmp_path, pendulum_fmus, machine):
    """0.7 s in one run against 0.35 s (`--until`) in one process and `--restart` to 0.7 s in another:
    every array of the final checkpoint (particles, contact history, bodies, the coupling's previous
    loads, the machine's states, integrator and serialized FMU state) and the time series are
    identical, and the run did cross the impact (the struck sphere leaves at 4.43 m/s)."""
    fmu = pendulum_fmus[3 if machine.startswith("fmu3") else 2]
    path = write_case(tmp_path, pendulum_case(machine, fmu), machine)
    full = CliRunner().invoke(app, ["run", str(path), "--out", str(tmp_path / "full"), "--quiet", "--threads", "1"])
    assert full.exit_code == 0, full.output
    first = dembody("run", str(path), "--out", str(tmp_path / "split"), "--quiet", "--until", "0.35", "--threads", "1")
    assert first.returncode == 0, first.stderr
    rest = dembody("run", str(path), "--out", str(tmp_path / "split"), "--quiet", "--restart", "--threads", "1")
    assert rest.returncode == 0, rest.stderr
    assert f"resumed from checkpoint_{HALF_STEP:09d}" in rest.stdout

    half = checkpoint(tmp_path / "split", HALF_STEP)
    a, b = checkpoint(tmp_path / "full", END_STEP), checkpoint(tmp_path / "split", END_STEP)
    assert "machine/unavailable" not in half and int(half["coupling/steps"]) == HALF_STEP
    assert ("machine/fmu_state" if machine != "builtin" else "machine/y") in half
    assert sorted(a) == sorted(b)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    # Half-way the struck sphere is at rest and the bob swings; at the end the struck sphere has the energy.
    assert sorted(np.linalg.norm(half["particles/velocity"], axis=1))[0] == 0.0
    speeds = sorted(np.linalg.norm(a["particles/velocity"], axis=1))
    assert speeds[0] < 0.1 and speeds[1] == pytest.approx(4.427, rel=5e-3)
    for name in ("timeseries.csv", "bodies.csv"):
        assert (tmp_path / "split" / name).read_text() == (tmp_path / "full" / name).read_text(), name


def test_restart_with_an_fmu_that_cannot_serialize_is_refused(tmp_path, pendulum_fmus):
    """The run itself goes on and writes its checkpoints (with the reason instead of the machine
    state); `--restart` then refuses, naming the FMU and the missing capability, and writes nothing."""
    case = pendulum_case("fmu-cs", without_serialization(pendulum_fmus[2], tmp_path))
    case["time"]["end"] = 0.01
    path = write_case(tmp_path, case, "no_serialize")
    out = tmp_path / "out"
    first = CliRunner().invoke(app, ["run", str(path), "--out", str(out), "--quiet", "--until", "0.005"])
    assert first.exit_code == 0, first.output
    saved = checkpoint(out, 100)
    assert "does not declare canSerializeFMUstate" in str(saved["machine/unavailable"])
    before = sorted(p.name for p in out.rglob("*"))
    rest = CliRunner().invoke(app, ["run", str(path), "--out", str(out), "--quiet", "--restart"])
    assert rest.exit_code == 2, rest.output
    assert "FMU 'dembody_pendulum' (no_serialize.fmu) does not declare canSerializeFMUstate" in rest.output
    assert "coupled checkpoints need it" in rest.output and "Traceback" not in rest.output
    assert sorted(p.name for p in out.rglob("*")) == before


def test_restart_from_a_checkpoint_without_machine_state_is_refused(tmp_path):
    """A checkpoint of a coupled case that lacks the coupling and machine keys (written by an older
    dembody) is refused, not resumed with a machine started afresh."""
    case = pendulum_case("builtin", None)
    case["time"]["end"] = 0.01
    path = write_case(tmp_path, case, "old")
    out = tmp_path / "out"
    first = CliRunner().invoke(app, ["run", str(path), "--out", str(out), "--quiet", "--until", "0.005"])
    assert first.exit_code == 0, first.output
    file = out / "checkpoints" / "checkpoint_000000100.npz"
    engine_only = {k: v for k, v in read_checkpoint(file).items() if not k.startswith(("machine/", "coupling/"))}
    np.savez(file, **engine_only)
    rest = CliRunner().invoke(app, ["run", str(path), "--out", str(out), "--quiet", "--restart"])
    assert rest.exit_code == 2, rest.output
    assert "holds no coupling or machine state" in rest.output


def test_restart_during_the_contact_between_coupling_instants(tmp_path):
    """Exchanges every 3 DEM steps and an rk45 machine, stopped at 0.6005 s, in the middle of the
    contact (about 0.587 ... 0.615 s) and between two coupling instants (step 12010; the bodies move on
    with their last twist): the coupling's previous loads (extrapolation), the contact history and the
    machine's adaptive step size are all live, and the resumed run (same process) still ends bit for
    bit as the uninterrupted one."""
    case = pendulum_case("builtin", None)
    case["coupling"] = {"every": 3}
    case["machine"]["integrator"] = {"method": "rk45", "rtol": 1e-9, "atol": 1e-12}
    path = write_case(tmp_path, case, "every3")
    runs = {"full": [[]], "split": [["--until", "0.6005"], ["--restart"]]}
    for name, parts in runs.items():
        for extra in parts:
            r = CliRunner().invoke(app, ["run", str(path), "--out", str(tmp_path / name), "--quiet", "--threads", "1",
                                         *extra])
            assert r.exit_code == 0, r.output
    stop = checkpoint(tmp_path / "split", 12010)
    assert 12010 % 3 != 0 and float(stop["machine/integrator/step_size"]) > 0.0
    assert np.linalg.norm(stop["coupling/previous_force"]) > 1e3  # the spheres press on each other
    a, b = checkpoint(tmp_path / "full", END_STEP), checkpoint(tmp_path / "split", END_STEP)
    assert sorted(a) == sorted(b)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert max(np.linalg.norm(a["particles/velocity"], axis=1)) == pytest.approx(4.43, rel=0.02)
