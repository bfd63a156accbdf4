"""Runs that stop cleanly: SIGINT and SIGTERM (checkpoint, run.json, exit code, an exact restart), an
unstable run stopped with its diagnosis, a write error part-way, and outputs with the umask's permissions."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dembody.cli import app
from dembody.engine.simulation import Simulation
from dembody.engine.stability import CHECK_EVERY
from dembody.io import runner
from dembody.io.build import build_simulation
from dembody.io.case import parse_case
from dembody.io.output import read_checkpoint
from tests.conftest import small_bed_case

CASE = small_bed_case("stop_bed", count=300, seed=3, step=2e-5, end=0.4,
                      output={"interval": 0.004, "vtk": False, "checkpoint_interval": 0.04})
END_STEPS = 20000


def write_case(folder: Path, case: dict) -> Path:
    path = folder / "case.yaml"
    path.write_text(yaml.safe_dump(case))
    return path


def cli(*args: str, **kw):
    return subprocess.Popen([sys.executable, "-m", "dembody.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def final_checkpoint(out: Path) -> dict:
    return read_checkpoint(sorted((out / "checkpoints").glob("checkpoint_*.npz"))[-1])


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The case run to its end in one go (one thread)."""
    folder = tmp_path_factory.mktemp("full")
    proc = cli("run", str(write_case(folder, CASE)), "--out", str(folder / "out"), "--quiet", "--threads", "1")
    _, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err
    return folder / "out"


def wait_until_stepping(out: Path, proc, timeout: float = 300.0) -> None:
    """Until run.json says running and the time series holds a row after the start."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        assert proc.poll() is None, proc.communicate()[1]
        try:
            running = json.loads((out / "run.json").read_text())["status"] == "running"
            rows = (out / "timeseries.csv").read_text().strip().splitlines()
        except (OSError, ValueError, KeyError):
            running, rows = False, []
        if running and len(rows) >= 3:  # header, t = 0, and the first output after it
            return
        time.sleep(0.01)
    raise AssertionError("the run did not start stepping")


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_stops_cleanly_and_restart_ends_bit_identical(tmp_path, uninterrupted, sig, code):
    """The signal finishes the current steps, writes a checkpoint and run.json "interrupted at t = ...
    s by SIG..." and exits 128 + the signal number; `--restart` then ends with the same final state
    and the same time series as the uninterrupted run, to the bit."""
    case = write_case(tmp_path, CASE)
    out = tmp_path / "out"
    proc = cli("run", str(case), "--out", str(out), "--quiet", "--threads", "1")
    wait_until_stepping(out, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == code, err
    assert "Traceback" not in err and "interrupted at t = " in err
    meta = json.loads((out / "run.json").read_text())
    name = signal.Signals(sig).name
    assert meta["status"].startswith("interrupted at t = ") and meta["status"].endswith(f" s by {name}")
    assert meta["signal"] == name and meta["exit_code"] == code
    stopped = read_checkpoint(meta["checkpoint"])
    assert 0 < int(stopped["step_count"]) == meta["steps"] < END_STEPS  # stopped part-way, state saved
    assert np.isfinite(stopped["particles/position"]).all()

    proc = cli("run", str(case), "--out", str(out), "--quiet", "--threads", "1", "--restart")
    stdout, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err
    assert json.loads((out / "run.json").read_text())["status"] == "finished"
    a, b = final_checkpoint(uninterrupted), final_checkpoint(out)
    assert int(a["step_count"]) == int(b["step_count"]) == END_STEPS
    assert sorted(a) == sorted(b)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert np.abs(a["particles/velocity"]).max() > 0.0  # still moving: a real comparison
    assert (out / "timeseries.csv").read_text() == (uninterrupted / "timeseries.csv").read_text()


def test_chunked_steps_equal_one_call_bit_for_bit():
    """The runner steps in chunks of at most CHECK_EVERY steps; chunk boundaries do not change results."""
    case = parse_case({**CASE, "time": {"step": 2e-5, "end": 0.01}})
    one, chunked = build_simulation(case), build_simulation(case)
    one.step(230)
    for n in [CHECK_EVERY] * 20 + [7, 13, 1, 9]:
        chunked.step(n)
    a, b = one.state_dict(), chunked.state_dict()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_nan_velocity_stops_the_run_within_a_check_interval(tmp_path, monkeypatch):
    """A NaN put into a velocity at step 57 stops the run at the next check (step 60: chunks of
    CHECK_EVERY = 10 steps) with a diagnosis; nothing of the bad state is written, the last good
    checkpoint (step 40) is readable."""
    assert CHECK_EVERY == 10
    original = Simulation.step_finish

    def step_finish(self, fuse_next=False):
        original(self, fuse_next)
        if self.step_count == 57:
            self.particles.velocity[11, 0] = np.nan

    monkeypatch.setattr(Simulation, "step_finish", step_finish)
    case = parse_case({**CASE, "time": {"step": 2e-5, "end": 0.004},
                       "output": {"interval": 0.002, "vtk": True, "checkpoint_interval": 0.0008}})
    out = tmp_path / "out"
    with pytest.raises(runner.RunUnstable) as caught:
        runner.run_case(case, out, progress=False, threads=1)
    d = caught.value.diagnosis
    assert caught.value.exit_code == 3
    assert d.check == "non-finite values" and (d.step, d.last_good_step) == (60, 50)
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"].startswith("unstable at t = ") and meta["diagnosis"]["check"] == "non-finite values"
    assert meta["exit_code"] == 3
    assert meta["last_good_checkpoint"].endswith("checkpoint_000000040.npz")
    good = read_checkpoint(meta["last_good_checkpoint"])
    assert int(good["step_count"]) == 40 and np.isfinite(good["particles/velocity"]).all()
    assert [p.name for p in sorted((out / "checkpoints").glob("*.npz"))][-1] == "checkpoint_000000040.npz"
    assert [p.name for p in (out / "particles").glob("*.vtu")] == ["particles_000000000.vtu"]


def test_unsafe_step_stops_with_the_diagnosis_and_a_nonzero_exit(tmp_path):
    """`time.allow_unsafe_step` with a step far above the Rayleigh time: the run stops (exit code 3)
    with the check, the time step against its estimate and the remedy; no traceback."""
    case = write_case(tmp_path, {**CASE, "time": {"step": 2e-3, "end": 2.0, "allow_unsafe_step": True},
                                 "output": {"interval": 0.02, "vtk": False, "checkpoint_interval": 0.004}})
    proc = cli("run", str(case), "--out", str(tmp_path / "out"), "--quiet", "--threads", "1")
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 3, err
    assert "Traceback" not in err and "unstable at t = " in err and "lower time.step" in err
    meta = json.loads((tmp_path / "out" / "run.json").read_text())
    assert meta["status"].startswith("unstable at t = ")
    d = meta["diagnosis"]
    assert d["check"] in ("non-finite values", "kinetic energy", "particles leaving the domain")
    assert d["step"] < 1000  # the end is at 1000 steps: stopped well before
    assert "above its critical estimate" in d["cause"] and "time.step" in d["remedy"]
    if meta["last_good_checkpoint"]:
        good = read_checkpoint(meta["last_good_checkpoint"])
        assert int(good["step_count"]) <= d["last_good_step"]
        assert np.isfinite(good["particles/position"]).all()


def test_write_error_stops_cleanly_with_failed_in_run_json(tmp_path, monkeypatch):
    """A full disk part-way (the third checkpoint write raises ENOSPC): exit code 2, a one-line
    message naming the error, no traceback, run.json "failed at t = ... s: ... No space left"."""
    calls = []
    original = runner.write_checkpoint

    def full_disk(sim, path):
        calls.append(path)
        if len(calls) == 3:
            raise OSError(errno.ENOSPC, "No space left on device")
        original(sim, path)

    monkeypatch.setattr(runner, "write_checkpoint", full_disk)
    case = write_case(tmp_path, {**CASE, "time": {"step": 2e-5, "end": 0.004},
                                 "output": {"interval": 0.0004, "vtk": True, "checkpoint_interval": 0.0008}})
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["run", str(case), "--out", str(out), "--quiet", "--threads", "1"])
    assert result.exit_code == 2, result.output
    assert "No space left on device" in result.output and "Traceback" not in result.output
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"].startswith("failed at t = ") and "No space left on device" in meta["status"]
    assert meta["steps"] == 120 and meta["exit_code"] == 2
    assert read_checkpoint(out / "checkpoints" / "checkpoint_000000080.npz")["step_count"] == 80


def test_unexpected_exception_is_recorded_then_raised(tmp_path, monkeypatch):
    """A bug part-way (here a ZeroDivisionError in an output) leaves run.json "failed", not "running"."""
    calls = []

    def broken(*args, **kw):
        calls.append(1)
        if len(calls) == 2:
            raise ZeroDivisionError("broken writer")

    monkeypatch.setattr(runner, "write_particles_vtk", broken)
    case = parse_case({**CASE, "time": {"step": 2e-5, "end": 0.004}, "output": {"interval": 0.0004, "vtk": True}})
    with pytest.raises(ZeroDivisionError):
        runner.run_case(case, tmp_path / "out", progress=False, threads=1)
    meta = json.loads((tmp_path / "out" / "run.json").read_text())
    assert meta["status"] == "failed at t = 0.0004 s: ZeroDivisionError: broken writer"


def test_outputs_have_the_umask_permissions(tmp_path):
    """VTK frames, collections, CSVs, the plot, run.json and checkpoints: 0o666 & ~umask (mkstemp's
    temporary files are 0600)."""
    old = os.umask(0o002)
    try:
        case = parse_case({**CASE, "time": {"step": 2e-5, "end": 0.0008},
                           "output": {"interval": 0.0004, "vtk": True, "checkpoint_interval": 0.0004}})
        runner.run_case(case, tmp_path / "out", progress=False, threads=1)
    finally:
        os.umask(old)
    files = [p for p in (tmp_path / "out").rglob("*") if p.is_file()]
    kinds = {p.suffix for p in files}
    assert {".vtu", ".pvd", ".csv", ".png", ".json", ".npz", ".yaml", ".py"} <= kinds
    modes = {str(p.relative_to(tmp_path)): oct(p.stat().st_mode & 0o777) for p in files}
    assert set(modes.values()) == {oct(0o664)}, modes


def test_sigint_during_a_coupled_run_stops_it_cleanly(tmp_path, monkeypatch):
    """The pendulum impact (coupled with the built-in machine): a SIGINT at step 400 (sent by the
    process to itself) ends the run after that chunk with a checkpoint, run.json "interrupted" and
    RunInterrupted's exit code 130; the machine is closed."""
    from dembody.coupling import CoupledSimulation
    from dembody.io.case import load_case

    original_step, closed = CoupledSimulation.step, []

    def step(self, steps=1):
        original_step(self, steps)
        if self.sim.step_count == 400:
            os.kill(os.getpid(), signal.SIGINT)

    def close(self):
        closed.append(True)

    monkeypatch.setattr(CoupledSimulation, "step", step)
    monkeypatch.setattr(CoupledSimulation, "close", close)
    case = load_case(Path(__file__).resolve().parents[2] / "cases" / "pendulum_impact.yaml")
    out = tmp_path / "out"
    before = signal.getsignal(signal.SIGINT)  # the default handler, or SIG_IGN under nohup / in a background job
    with pytest.raises(runner.RunInterrupted) as caught:
        runner.run_case(case, out, progress=False, threads=1)
    assert caught.value.exit_code == 130 and caught.value.signal_name == "SIGINT"
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"].startswith("interrupted at t = ") and meta["steps"] <= 400 + CHECK_EVERY
    assert int(read_checkpoint(meta["checkpoint"])["step_count"]) == meta["steps"]
    assert closed == [True]
    assert signal.getsignal(signal.SIGINT) is before  # the handler is given back


def pendulum_case() -> dict:
    """The pendulum impact case (cases/pendulum_impact.yaml, the README's second run, coupled with the built-in machine) without VTK."""
    case = yaml.safe_load((Path(__file__).resolve().parents[2] / "cases" / "pendulum_impact.yaml").read_text())
    case["output"] = {"interval": 0.01, "vtk": False, "checkpoint_interval": 0.1}
    return case


@pytest.fixture(scope="module")
def uninterrupted_coupled(tmp_path_factory):
    """The coupled pendulum impact run to its end in one go (one thread)."""
    folder = tmp_path_factory.mktemp("full_coupled")
    proc = cli("run", str(write_case(folder, pendulum_case())), "--out", str(folder / "out"), "--quiet",
               "--threads", "1")
    _, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err
    return folder / "out"


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_stops_a_coupled_run_and_restart_ends_bit_identical(tmp_path, uninterrupted_coupled, sig, code):
    """The same for a coupled run (the pendulum impact, built-in machine): the checkpoint written at the
    stop holds the machine's and the coupling's state, and `--restart` in a new process ends with the
    same final state (particles, bodies, machine, coupling) and time series as the uninterrupted run."""
    case = write_case(tmp_path, pendulum_case())
    out = tmp_path / "out"
    proc = cli("run", str(case), "--out", str(out), "--quiet", "--threads", "1")
    wait_until_stepping(out, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == code, err
    meta = json.loads((out / "run.json").read_text())
    assert meta["status"].startswith("interrupted at t = ") and meta["exit_code"] == code
    stopped = read_checkpoint(meta["checkpoint"])
    assert 0 < int(stopped["step_count"]) < 14000 and "machine/y" in stopped and "coupling/steps" in stopped

    proc = cli("run", str(case), "--out", str(out), "--quiet", "--threads", "1", "--restart")
    _, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err
    a, b = final_checkpoint(uninterrupted_coupled), final_checkpoint(out)
    assert int(a["step_count"]) == int(b["step_count"]) == 14000
    assert sorted(a) == sorted(b)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert (out / "timeseries.csv").read_text() == (uninterrupted_coupled / "timeseries.csv").read_text()
