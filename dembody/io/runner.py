"""`run_case`: a case from start (or from its latest checkpoint) to its end, with outputs and progress.

Output folder layout:
  case.yaml           the validated case as run
  run.json            metadata (version, threads, case digest, status, timings)
  timeseries.csv      one row per output (time_s, particles, kinetic_energy_J = translational_energy_J +
                      rotational_energy_J, overlap, contacts, rebuilds, masses; machine_energy_J when
                      coupled with a machine that reports its energy)
  timeseries.png      plot of the time series (with the body loads when there are bodies)
  particles.pvd       ParaView collection of particles/particles_NNNNNNNNN.vtu
  walls.pvd           ParaView collection of walls/walls_NNNNNNNNN.vtu (analytic walls at the frame time;
                      only when the case has walls)
  meshes.pvd          ParaView collection of meshes/meshes_NNNNNNNNN.vtu (bodies in their current pose;
                      only when the case has meshes)
  paraview_scene.py   pvpython script opening the scene (pvpython paraview_scene.py)
  bodies.csv          per output and body: force [N] and torque [N m] about its reference point, now and mean
  checkpoints/        checkpoint_NNNNNNNNN.npz (exact restart; coupled runs: also the machine's and the
                      coupling's state under machine/ and coupling/)

How a run ends (run.json `status`, `exit_code`; `dembody run` exits with the same code):
  finished                          0    the end time was reached; final checkpoint and outputs written
  failed at t = ... s: <error>      2    a step failed (a machine error) or an output could not be written
                                         (a full disk: the error is named); nothing more is written, the
                                         latest checkpoint is the restart point. Any other exception is
                                         recorded the same way and raised (a traceback: a bug)
  unstable at t = ... s: <check>    3    a stability check fired (`dembody.engine.stability`: non-finite
                                         values, kinetic energy above its bound, particles flung out of the
                                         domain); run.json `diagnosis` holds the check, step, time, cause and
                                         remedy. Nothing of the bad state is written: the latest checkpoint
                                         (`last_good_checkpoint`) passed every check
  interrupted at t = ... s by SIGINT   130  Ctrl-C (SIGTERM: 143, 128 + the signal number as in shells): the
                                         current chunk of steps (at most 10) is finished, a checkpoint is
                                         written (`checkpoint`) and the plot; the time series and frames run to
                                         the last output time, so `--restart` continues exactly as the
                                         uninterrupted run would, outputs included
  aborted at t = ... s by a second SIGINT   a second signal stops at once: no checkpoint at the stop
The checks run every `CHECK_EVERY` (10) steps at most, before the state is written. A run killed
with SIGKILL (or a power cut) still says "running": its latest checkpoint is the restart point.
"""

from __future__ import annotations

import hashlib
import json
import math
import signal
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numba
import yaml

from dembody._version import __version__
from dembody.engine.stability import CHECK_EVERY, Diagnosis, StabilityMonitor
from dembody.io.build import build_coupled, build_simulation
from dembody.io.case import Case
from dembody.io.files import OutputError, atomic_write_text, check_writable_folder, ensure_writable_folder
from dembody.io.output import (
    BODY_COLUMNS,
    TimeSeries,
    body_rows,
    diagnostics_row,
    latest_checkpoint,
    machine_energy,
    read_checkpoint,
    read_collection,
    timeseries_columns,
    wall_legend,
    write_checkpoint,
    write_collection,
    write_meshes_vtk,
    write_paraview_script,
    write_particles_vtk,
    write_walls_vtk,
)
from dembody.io.plots import plot_timeseries
from dembody.io.progress import Progress, print_compile_notice_if_cold

EXIT_FAILED = 2      # a run that failed (the machine, a write error); also bad input, as every command
EXIT_UNSTABLE = 3    # a stability check stopped the run
# SIGINT and SIGTERM: 128 + the signal number (130, 143), as shells report a process killed by them.


def case_digest(case: Case) -> str:
    """Digest of everything in the case except its end time (a run may be extended)."""
    data = case.model_dump(mode="json", exclude={"time": {"end"}})
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


class RunError(RuntimeError):
    """A run that stopped on the way (the machine failed, an output could not be written, ...);
    outputs so far are kept and run.json says why. `exit_code`: the command's exit status."""

    exit_code = EXIT_FAILED


class RunUnstable(RunError):
    """A run stopped by a stability check (`dembody.engine.stability`); `diagnosis` says which."""

    exit_code = EXIT_UNSTABLE

    def __init__(self, message: str, diagnosis: Diagnosis) -> None:
        super().__init__(message)
        self.diagnosis = diagnosis


class RunInterrupted(RunError):
    """A run stopped cleanly by SIGINT or SIGTERM: checkpoint and outputs are written; `signal_name`,
    `exit_code` 128 + the signal number (130, 143) as shells report it."""

    def __init__(self, message: str, signal_name: str, exit_code: int) -> None:
        super().__init__(message)
        self.signal_name = signal_name
        self.exit_code = exit_code


class StopSignals:
    """While entered (in the main thread): SIGINT and SIGTERM ask the run to stop after the current
    chunk of steps (`received`: the signal number); a second one stops at once (`aborted`; SIGINT
    raises KeyboardInterrupt, SIGTERM SystemExit(143)). The previous handlers come back on exit."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled and threading.current_thread() is threading.main_thread()
        self.received: int | None = None
        self.aborted: int | None = None
        self._previous: dict = {}

    def _handle(self, signum, frame) -> None:
        if self.received is not None:
            self.aborted = signum
            if signum == signal.SIGINT:
                raise KeyboardInterrupt
            raise SystemExit(128 + signum)
        self.received = signum
        print(f"\n{signal.Signals(signum).name} received: stopping after the current steps (checkpoint and outputs "
              "are written); send it again to stop at once without a checkpoint", file=sys.stderr, flush=True)

    def __enter__(self) -> "StopSignals":
        if self.enabled:
            for sig in self.SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous = {}


@dataclass
class RunSummary:
    """What a run did."""

    out_dir: Path
    steps: int
    time: float
    particles: int
    wall_seconds: float
    steps_per_second: float
    resumed_from: Path | None


def resume_coupled(case: Case, sim, state: dict, checkpoint: Path):
    """The coupled simulation of `case` continued from a checkpoint's `state` (engine, coupling and
    machine: `CoupledSimulation.load_state_dict`); a checkpoint without a usable machine state (an FMU
    that cannot serialize its state, another FMU build) is refused with the reason."""
    coupled = build_coupled(case, sim)
    try:
        coupled.load_state_dict(state)
    except (RuntimeError, ValueError) as err:  # MachineStateError, FmuError
        coupled.close()
        raise OutputError(f"--restart from {checkpoint.name}: the coupled run cannot be resumed: {err}; run the case "
                          "again without --restart") from None
    except BaseException:
        coupled.close()
        raise
    return coupled


def prepare_output(out_dir: Path, overwrite: bool) -> Path:
    """Create the output folders; with `overwrite`, remove the files of the earlier run first."""
    out_dir = ensure_writable_folder(out_dir)
    if overwrite:
        for pattern in ("checkpoints/checkpoint_*.npz", "particles/particles_*.vtu", "meshes/meshes_*.vtu",
                        "walls/walls_*.vtu", "timeseries.csv", "bodies.csv", "particles.pvd", "meshes.pvd",
                        "walls.pvd", "paraview_scene.py", "run.json"):
            for old in out_dir.glob(pattern):
                old.unlink()
    for sub in ("particles", "checkpoints"):  # meshes/ and walls/ come with their first frame
        ensure_writable_folder(out_dir / sub)
    return out_dir


def run_case(case: Case, out_dir: str | Path, restart: bool = False, overwrite: bool = False,
             until: float | None = None, threads: int | None = None, progress: bool = True,
             handle_signals: bool = True, check_stability: bool = True) -> RunSummary:
    """Run `case` into `out_dir` up to `until` [s] (default: the case's end), resuming from the latest
    checkpoint with `restart`. Writes outputs at `case.output.interval`, checkpoints at
    `case.output.checkpoint_interval` and always at the end.

    Stops (see the module docstring): with `handle_signals` (in the main thread), SIGINT and SIGTERM
    end the run cleanly after the current steps (`RunInterrupted`); with `check_stability`, the
    checks of `dembody.engine.stability` run every `CHECK_EVERY` steps at most (`RunUnstable`); a
    write error or a failing step raises `RunError`. Each records the outcome in run.json."""
    out_dir = Path(out_dir)
    check_writable_folder(out_dir)
    if (out_dir / "run.json").exists() and not restart and not overwrite:
        raise OutputError(f"output folder {str(out_dir)!r} already holds a run; use --restart to continue it "
                          "or --overwrite to replace it")
    n_threads = threads or case.threads
    if n_threads:
        numba.set_num_threads(min(n_threads, numba.config.NUMBA_NUM_THREADS))
    digest = case_digest(case)
    end_time = case.time.end if until is None else until
    if not (end_time > 0 and math.isfinite(end_time)):
        raise ValueError(f"until = {end_time} is invalid; allowed: a finite time > 0 s")
    if progress:
        print_compile_notice_if_cold(meshes=bool(case.bodies))  # before the build: insertion compiles too
    resumed_from = None
    coupled = None
    body_series = TimeSeries(out_dir / "bodies.csv", BODY_COLUMNS)
    if restart:
        checkpoint = latest_checkpoint(out_dir / "checkpoints")
        if checkpoint is None:
            raise OutputError(f"--restart: no checkpoint in {str(out_dir / 'checkpoints')!r}")
        meta = json.loads((out_dir / "run.json").read_text())
        if meta.get("case_digest") != digest:
            raise ValueError(f"--restart: the case differs from the one that wrote {str(out_dir)!r} "
                             "(only time.end may change)")
        sim = build_simulation(case, insert=False)
        state = read_checkpoint(checkpoint)
        if case.machine is None:
            sim.load_state_dict(state)
        else:
            coupled = resume_coupled(case, sim, state, checkpoint)
        prepare_output(out_dir, overwrite=False)
        resumed_from = checkpoint
        body_series.load(up_to_step=sim.step_count)
        collection = [(t, f) for t, f in read_collection(out_dir / "particles.pvd") if t <= sim.time + 0.5 * sim.dt]
        mesh_collection = [(t, f) for t, f in read_collection(out_dir / "meshes.pvd") if t <= sim.time + 0.5 * sim.dt]
        wall_collection = [(t, f) for t, f in read_collection(out_dir / "walls.pvd") if t <= sim.time + 0.5 * sim.dt]
    else:
        sim = build_simulation(case)  # a bad case fails here, before anything is written
        coupled = build_coupled(case, sim)
        if coupled is not None:
            coupled.initialize()
        prepare_output(out_dir, overwrite)
        collection = []
        mesh_collection = []
        wall_collection = []
    # The machine's energy column, when the machine reports its energy (signal `energy_J`).
    with_machine_energy = coupled is not None and machine_energy(coupled.machine) is not None
    timeseries = TimeSeries(out_dir / "timeseries.csv", timeseries_columns(with_machine_energy))
    if restart:
        timeseries.load(up_to_step=sim.step_count)
    stops = StopSignals(enabled=handle_signals)  # from here on a signal stops the run cleanly
    with stops:
        try:
            atomic_write_text(out_dir / "case.yaml", yaml.safe_dump(case.model_dump(mode="json"), sort_keys=False))
            meta = {"dembody_version": __version__, "case": case.name, "case_digest": digest,
                    "threads": numba.get_num_threads(), "threading_layer": None, "status": "running",
                    "resumed_from": str(resumed_from) if resumed_from else None}
            atomic_write_text(out_dir / "run.json", json.dumps(meta, indent=2))

            def record(status: str, **fields) -> None:
                """Put `status` (and `fields`) into run.json; on a full disk it is rewritten in place."""
                meta.update({"status": status, "time": sim.time, "steps": sim.step_count, **fields})
                text = json.dumps(meta, indent=2)
                try:
                    atomic_write_text(out_dir / "run.json", text)
                except OSError:
                    try:
                        (out_dir / "run.json").write_text(text)
                    except OSError as err:
                        print(f"warning: run.json could not be updated ({err}); it is out of date", file=sys.stderr)

            return _steps(case, sim, coupled, out_dir, end_time, restart, resumed_from, progress, stops,
                          check_stability, record, _Series(timeseries, body_series, collection, mesh_collection,
                                                           wall_collection, with_machine_energy))
        finally:
            if coupled is not None:
                coupled.close()


@dataclass
class _Series:
    """The run's growing outputs: time series, body rows and the (time [s], file) lists of the collections."""

    timeseries: TimeSeries
    bodies: TimeSeries
    particles: list
    meshes: list
    walls: list
    machine_energy: bool


def _steps(case: Case, sim, coupled, out_dir: Path, end_time: float, restart: bool, resumed_from: Path | None,
           progress: bool, stops: StopSignals, check_stability: bool, record, series: _Series) -> RunSummary:
    """The steps of `run_case` from the state `sim` holds to `end_time` [s], with outputs, checkpoints,
    stability checks and clean stops; every way out puts the outcome into run.json (`record`)."""
    dt = sim.dt
    end_step = int(round(end_time / dt))
    out_every = max(1, int(round(case.output.interval / dt)))
    ckpt_every = int(round(case.output.checkpoint_interval / dt)) if case.output.checkpoint_interval else None
    has_meshes = len(sim.meshes.tri_world) > 0
    checkpoint = {"path": resumed_from}  # the latest checkpoint written (or resumed from)

    def save_checkpoint() -> None:
        path = out_dir / "checkpoints" / f"checkpoint_{sim.step_count:09d}.npz"
        # A coupled run's checkpoint holds the machine's and the coupling's state beside the engine's.
        write_checkpoint(coupled or sim, path)
        checkpoint["path"] = path

    def latest_note() -> str:
        path = checkpoint["path"]
        return f"the latest checkpoint is {str(path)!r}" if path else "no checkpoint was written"

    def raise_unstable(diagnosis) -> None:
        # Nothing of this state is written: the latest checkpoint stays the last good one.
        record(f"unstable at t = {sim.time:.6g} s: {diagnosis.check}", diagnosis=diagnosis.to_dict(),
               last_good_checkpoint=str(checkpoint["path"]) if checkpoint["path"] else None,
               exit_code=RunUnstable.exit_code)
        raise RunUnstable(f"{diagnosis.text()}. Outputs up to step {diagnosis.last_good_step} are kept in "
                          f"{str(out_dir)!r}; {latest_note()}", diagnosis)

    def write_outputs() -> None:
        energy = machine_energy(coupled.machine) if series.machine_energy else None
        series.timeseries.append(diagnostics_row(sim.diagnostics(), energy))
        if case.output.vtk:
            name = f"particles/particles_{sim.step_count:09d}.vtu"
            write_particles_vtk(sim, out_dir / name)
            series.particles.append((sim.time, name))
            write_collection(out_dir / "particles.pvd", series.particles)
            if sim.model.walls:
                wall_name = f"walls/walls_{sim.step_count:09d}.vtu"
                names = write_walls_vtk(sim, out_dir / wall_name)
                series.walls.append((sim.time, wall_name))
                write_collection(out_dir / "walls.pvd", series.walls, comment=wall_legend(names))
            if has_meshes:
                mesh_name = f"meshes/meshes_{sim.step_count:09d}.vtu"
                write_meshes_vtk(sim, out_dir / mesh_name)
                series.meshes.append((sim.time, mesh_name))
                write_collection(out_dir / "meshes.pvd", series.meshes)
        if sim.bodies:
            series.bodies.append(body_rows(sim))

    bar = None
    start_steps = sim.step_count
    wall0 = time.perf_counter()
    try:
        if case.output.vtk:
            for sub, needed in (("meshes", has_meshes), ("walls", bool(sim.model.walls))):
                if needed:
                    ensure_writable_folder(out_dir / sub)
            write_paraview_script(out_dir / "paraview_scene.py", sim.domain, case.gravity,
                                  [w.name for w in sim.model.walls])
        monitor = None
        if check_stability:
            sim.prepare()  # loads of the state to check (done by the first output or step otherwise)
            monitor = StabilityMonitor(sim)
            diagnosis = monitor.check(sim, loads=True)
            if diagnosis is not None:
                raise_unstable(diagnosis)
        if not restart:
            write_outputs()
        bar = Progress(end_time, enabled=progress)
        while sim.step_count < end_step and stops.received is None:
            next_out = (sim.step_count // out_every + 1) * out_every
            next_stop = min(next_out, end_step)
            if ckpt_every:
                next_stop = min(next_stop, (sim.step_count // ckpt_every + 1) * ckpt_every)
            # Chunks of at most CHECK_EVERY steps (and 10 per output, for the progress display): the
            # checks and a stop request act within a few steps; chunking leaves results bit for bit.
            chunk = min(CHECK_EVERY, max(1, out_every // 10))
            chunk_end = min(next_stop, sim.step_count + chunk)
            try:
                (coupled or sim).step(chunk_end - sim.step_count)
            except Exception as err:
                # Outputs so far are complete files; record why the run stopped and report it.
                record(f"failed at t = {sim.time:.6g} s: {err}", exit_code=RunError.exit_code)
                raise RunError(f"run stopped at t = {sim.time:.6g} s (outputs up to then are kept in "
                               f"{str(out_dir)!r}; {latest_note()}): {err}") from err
            diagnosis = monitor.check(sim) if monitor is not None else None
            if diagnosis is not None:
                raise_unstable(diagnosis)
            if sim.step_count % out_every == 0 or sim.step_count == end_step:
                write_outputs()
            if ckpt_every and sim.step_count % ckpt_every == 0:
                save_checkpoint()
            bar.update(sim, sim.step_count - start_steps)
        if checkpoint["path"] is None or checkpoint["path"].name != f"checkpoint_{sim.step_count:09d}.npz":
            save_checkpoint()
        wall = time.perf_counter() - wall0
        steps = sim.step_count - start_steps
        fields = {"wall_seconds": wall, "threading_layer": numba.threading_layer() if steps else None,
                  "particles": sim.particles.count, "lost_particles": sim.lost_count}
        if stops.received is not None and sim.step_count < end_step:  # (a signal at the very end: finished)
            name = signal.Signals(stops.received).name
            code = 128 + stops.received
            plot_timeseries(out_dir)
            record(f"interrupted at t = {sim.time:.6g} s by {name}", signal=name, exit_code=code,
                   checkpoint=str(checkpoint["path"]), **fields)
            raise RunInterrupted(f"interrupted at t = {sim.time:.6g} s (step {sim.step_count}) by {name}: "
                                 f"checkpoint {str(checkpoint['path'])!r} and the outputs up to then are written; "
                                 "continue with `dembody run ... --restart`", name, code)
        plot_timeseries(out_dir)
        record("finished", exit_code=0, **fields)
    except RunError:
        raise
    except OSError as err:  # a write error (a full disk, a folder removed): a clean stop, no traceback
        record(f"failed at t = {sim.time:.6g} s: {err}", exit_code=RunError.exit_code)
        raise RunError(f"run stopped at t = {sim.time:.6g} s: an output could not be written: {err}. Outputs up "
                       f"to then are kept in {str(out_dir)!r}; {latest_note()} (continue from it with --restart "
                       "once the cause is fixed)") from err
    except BaseException as err:
        if stops.aborted is not None:
            name = signal.Signals(stops.aborted).name
            record(f"aborted at t = {sim.time:.6g} s by a second {name} (no checkpoint at the stop; "
                   f"{latest_note()})", signal=name, exit_code=128 + stops.aborted)
        else:
            record(f"failed at t = {sim.time:.6g} s: {type(err).__name__}: {err}", exit_code=RunError.exit_code)
        raise
    finally:
        if bar is not None:
            bar.close()
    return RunSummary(out_dir=out_dir, steps=steps, time=sim.time, particles=sim.particles.count, wall_seconds=wall,
                      steps_per_second=steps / wall if wall > 0 else 0.0, resumed_from=resumed_from)
