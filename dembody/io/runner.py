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
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numba
import yaml

from dembody._version import __version__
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


def case_digest(case: Case) -> str:
    """Digest of everything in the case except its end time (a run may be extended)."""
    data = case.model_dump(mode="json", exclude={"time": {"end"}})
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


class RunError(RuntimeError):
    """A run that stopped on the way (the machine failed, ...); outputs so far are kept."""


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
             until: float | None = None, threads: int | None = None, progress: bool = True) -> RunSummary:
    """Run `case` into `out_dir` up to `until` [s] (default: the case's end), resuming from the latest
    checkpoint with `restart`. Writes outputs at `case.output.interval`, checkpoints at
    `case.output.checkpoint_interval` and always at the end."""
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
    if not end_time > 0:
        raise ValueError(f"until = {end_time} is invalid; allowed: > 0 s")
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
    atomic_write_text(out_dir / "case.yaml", yaml.safe_dump(case.model_dump(mode="json"), sort_keys=False))
    meta = {"dembody_version": __version__, "case": case.name, "case_digest": digest,
            "threads": numba.get_num_threads(), "threading_layer": None, "status": "running",
            "resumed_from": str(resumed_from) if resumed_from else None}
    atomic_write_text(out_dir / "run.json", json.dumps(meta, indent=2))

    dt = sim.dt
    end_step = int(round(end_time / dt))
    out_every = max(1, int(round(case.output.interval / dt)))
    ckpt_every = int(round(case.output.checkpoint_interval / dt)) if case.output.checkpoint_interval else None

    has_meshes = len(sim.meshes.tri_world) > 0
    if case.output.vtk:
        for sub, needed in (("meshes", has_meshes), ("walls", bool(sim.model.walls))):
            if needed:
                ensure_writable_folder(out_dir / sub)
        write_paraview_script(out_dir / "paraview_scene.py", sim.domain, case.gravity,
                              [w.name for w in sim.model.walls])

    def write_outputs() -> None:
        energy = machine_energy(coupled.machine) if with_machine_energy else None
        timeseries.append(diagnostics_row(sim.diagnostics(), energy))
        if case.output.vtk:
            name = f"particles/particles_{sim.step_count:09d}.vtu"
            write_particles_vtk(sim, out_dir / name)
            collection.append((sim.time, name))
            write_collection(out_dir / "particles.pvd", collection)
            if sim.model.walls:
                wall_name = f"walls/walls_{sim.step_count:09d}.vtu"
                names = write_walls_vtk(sim, out_dir / wall_name)
                wall_collection.append((sim.time, wall_name))
                write_collection(out_dir / "walls.pvd", wall_collection, comment=wall_legend(names))
            if has_meshes:
                mesh_name = f"meshes/meshes_{sim.step_count:09d}.vtu"
                write_meshes_vtk(sim, out_dir / mesh_name)
                mesh_collection.append((sim.time, mesh_name))
                write_collection(out_dir / "meshes.pvd", mesh_collection)
        if sim.bodies:
            body_series.append(body_rows(sim))

    def write_checkpoint_now() -> None:
        # A coupled run's checkpoint holds the machine's and the coupling's state beside the engine's.
        write_checkpoint(coupled or sim, out_dir / "checkpoints" / f"checkpoint_{sim.step_count:09d}.npz")

    if not restart:
        write_outputs()
    bar = Progress(end_time, enabled=progress)
    start_steps = sim.step_count
    wall0 = time.perf_counter()
    try:
        while sim.step_count < end_step:
            next_out = (sim.step_count // out_every + 1) * out_every
            next_stop = min(next_out, end_step)
            if ckpt_every:
                next_stop = min(next_stop, (sim.step_count // ckpt_every + 1) * ckpt_every)
            chunk_end = min(next_stop, sim.step_count + max(1, out_every // 10))  # progress at least 10x per output
            try:
                (coupled or sim).step(chunk_end - sim.step_count)
            except Exception as err:
                # Outputs so far are complete files; record why the run stopped and report it.
                meta.update({"status": f"failed at t = {sim.time:.6g} s: {err}", "steps": sim.step_count})
                atomic_write_text(out_dir / "run.json", json.dumps(meta, indent=2))
                raise RunError(f"run stopped at t = {sim.time:.6g} s (outputs up to then are kept in "
                               f"{str(out_dir)!r}): {err}") from err
            if sim.step_count % out_every == 0 or sim.step_count == end_step:
                write_outputs()
            if ckpt_every and sim.step_count % ckpt_every == 0:
                write_checkpoint_now()
            bar.update(sim, sim.step_count - start_steps)
        write_checkpoint_now()  # before the machine is closed: its state goes in too
    finally:
        bar.close()
        if coupled is not None:
            coupled.close()
    wall = time.perf_counter() - wall0
    steps = sim.step_count - start_steps
    meta.update({"status": "finished", "time": sim.time, "steps": sim.step_count, "wall_seconds": wall,
                 "threading_layer": numba.threading_layer() if steps else None,
                 "particles": sim.particles.count, "lost_particles": sim.lost_count})
    atomic_write_text(out_dir / "run.json", json.dumps(meta, indent=2))
    plot_timeseries(out_dir)
    return RunSummary(out_dir=out_dir, steps=steps, time=sim.time, particles=sim.particles.count, wall_seconds=wall,
                      steps_per_second=steps / wall if wall > 0 else 0.0, resumed_from=resumed_from)
