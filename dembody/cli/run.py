"""`dembody run / check / plot`: run a case file, check it, plot a finished run."""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Optional

import typer

from dembody.cli.common import fail, warn_to_stderr


def _checked_out(out: str) -> Path:
    # typer turns "" into Path("") == "." (the current folder): check the text as typed
    if not out.strip():
        fail(f"--out = {out!r}: an output folder is required; allowed: a non-empty path")
    return Path(out)


def _checked_until(until: float | None) -> None:
    if until is not None and not (math.isfinite(until) and until > 0):
        fail(f"--until = {until!r} is invalid; allowed: a finite time > 0 s")


def run(case_file: Path = typer.Argument(..., help="Case file (.yaml or .toml)."),
        out: str = typer.Option(..., "--out", "-o", metavar="PATH", help="Output folder."),
        restart: bool = typer.Option(False, "--restart", help="Continue from the latest checkpoint in --out."),
        overwrite: bool = typer.Option(False, "--overwrite", help="Replace a finished run in --out."),
        until: Optional[float] = typer.Option(None, "--until", help="Stop at this time [s] instead of time.end."),
        threads: Optional[int] = typer.Option(None, "--threads", "-t", min=1, help="Worker threads."),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress display.")) -> None:
    """Run a DEM case: VTK series for ParaView, time-series CSV and checkpoints in --out.

    Ctrl-C (SIGINT) or SIGTERM stops the run cleanly after the current steps: a checkpoint is
    written and run.json says "interrupted at t = ... s"; continue with --restart. A second signal
    stops at once. The run also stops when it becomes unstable (NaN or infinite values, kinetic
    energy above its bound, particles flung out of the domain), with a diagnosis in run.json.

    Exit codes: 0 finished; 2 bad input, an unusable output folder, a failed step or a write error
    (run.json: "failed"); 3 unstable (run.json: "unstable", the latest checkpoint is the last good
    state); 130 interrupted by SIGINT, 143 by SIGTERM.
    """
    from dembody.io.case import CaseError, load_case
    from dembody.io.files import OutputError
    from dembody.io.limits import run_length_problems
    from dembody.io.runner import RunError, RunInterrupted, run_case

    out_dir = _checked_out(out)
    _checked_until(until)
    warnings.showwarning = warn_to_stderr
    try:
        case = load_case(case_file)
        if until is not None:
            too_long = run_length_problems(case, until)
            if too_long:
                fail("\n".join(too_long))
        summary = run_case(case, out_dir, restart=restart, overwrite=overwrite, until=until, threads=threads,
                           progress=not quiet)
    except RunInterrupted as err:
        typer.echo(str(err), err=True)
        raise typer.Exit(code=err.exit_code)
    except RunError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(code=err.exit_code)
    except (CaseError, OutputError, ValueError) as err:
        fail(str(err))
    except KeyboardInterrupt:  # a second Ctrl-C: stopped at once, run.json says "aborted"
        typer.echo("aborted (no checkpoint at the stop)", err=True)
        raise typer.Exit(code=130)
    resumed = f" (resumed from {summary.resumed_from.name})" if summary.resumed_from else ""
    typer.echo(f"finished {case.name}: t = {summary.time:.6g} s, {summary.steps} steps in {summary.wall_seconds:.1f} s "
               f"({summary.steps_per_second:.0f} steps/s, {summary.particles} particles){resumed}; "
               f"results in {summary.out_dir} (open particles.pvd in ParaView)")


def check(case_file: Path = typer.Argument(..., help="Case file (.yaml or .toml).")) -> None:
    """Check a case: validate it and build everything a run would build (materials, particles,
    walls, meshes, the machine with its variable map and the coupling) without stepping; print every
    problem found, or the counts, the memory estimate and the time-step estimates."""
    from dembody.io.check import CaseCheckError, check_case

    warnings.showwarning = warn_to_stderr
    try:
        report = check_case(case_file)
    except CaseCheckError as err:
        fail(str(err))
    machine = f", machine {report.machine}" if report.machine else ""
    typer.echo(f"case {report.case.name}: {report.particles} particles, {report.wall_primitives} wall primitives, "
               f"{report.triangles} triangles{machine}; memory estimate {report.memory.describe()}")
    typer.echo(report.time_step)


def plot(run_dir: Path = typer.Argument(..., help="Output folder of a run."),
         frames: int = typer.Option(4, "--frames", min=1, help="Number of side views."),
         projection: str = typer.Option("xz", "--projection",
                                        help="Plane of the side views: xz, yz or xy (one range and one "
                                             "colour scale for all panels).")) -> None:
    """Plot a run: timeseries.png and side views of the particles (side_views.png)."""
    from dembody.io.output import read_collection
    from dembody.io.plots import PROJECTIONS, plot_side_views, plot_timeseries

    if projection not in PROJECTIONS:
        fail(f"--projection = {projection!r} is invalid; allowed: {', '.join(PROJECTIONS)}")
    if not (run_dir / "timeseries.csv").exists():
        fail(f"{str(run_dir)!r} holds no run (timeseries.csv missing)")
    typer.echo(plot_timeseries(run_dir))
    entries = read_collection(run_dir / "particles.pvd")
    if entries:
        picks = sorted({round(k * (len(entries) - 1) / max(frames - 1, 1)) for k in range(frames)})
        chosen = [entries[k] for k in picks]
        typer.echo(plot_side_views([run_dir / f for _, f in chosen], [t for t, _ in chosen],
                                   run_dir / "side_views.png", projection=projection))
