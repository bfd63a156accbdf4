"""`dembody calibrate ...`: virtual calibration tests, sweeps and the calibration report."""

from __future__ import annotations

import sys
import warnings
from pathlib import Path
from typing import Optional

import typer

from dembody.cli.common import HELP_MARKUP, command_line, fail

app = typer.Typer(
    rich_markup_mode=HELP_MARKUP, help="Bulk calibration: virtual angle-of-repose, draw-down and trough tests; sweeps; report.",
                  no_args_is_help=True, add_completion=False)


def _params(friction, rolling_friction, youngs_modulus, restitution, wall_friction, friction_convention):
    from dembody.calibration.common import BulkParameters

    return BulkParameters(friction=friction, rolling_friction=rolling_friction, youngs_modulus=youngs_modulus,
                          restitution=restitution, wall_friction=wall_friction,
                          friction_convention=friction_convention)


class _Progress:
    """Progress lines of a single study (simulated time), after the compile notice on a cold cache."""

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self.last = -1.0
        if not quiet:
            from dembody.io.progress import print_compile_notice_if_cold

            print_compile_notice_if_cold(meshes=True)

    def __call__(self, phase: str, t: float) -> None:
        if self.quiet or t - self.last < 0.25:
            return
        self.last = t
        print(f"  {phase}: t = {t:.2f} s", file=sys.stderr, flush=True)


FRICTION = typer.Option(0.3, "--friction", help="Particle-particle sliding friction.")
ROLLING = typer.Option(0.4, "--rolling-friction", help="Rolling friction (EPSD2), particles and walls.")
YOUNG = typer.Option(1e7, "--youngs-modulus", help="Young's modulus [Pa].")
RESTITUTION = typer.Option(0.2, "--restitution", help="Coefficient of restitution.")
WALL = typer.Option(0.377, "--wall-friction", help="PVC-steel sliding friction.")
MODE = typer.Option("quick", "--mode", help="quick | reduced | full (see docs/calibration.md).")
OUT = typer.Option(None, "--out", "-o", help="Folder for result.json and plots.")
QUIET = typer.Option(False, "--quiet", "-q", help="No progress lines.")
DT = typer.Option(None, "--dt", help="Time step [s] (mode default 5e-5).")
CONVENTION = typer.Option("dembody", "--friction-convention",
                          help="dembody | liggghts: how the Coulomb and rolling limits apply (docs/architecture.md).")
HALVINGS = typer.Option(2, "--dt-halvings", help="Restarts at half the step when a run blows up (> 1 % of grains lost).")


@app.command()
def aor(ctx: typer.Context, mode: str = MODE, friction: float = FRICTION, rolling_friction: float = ROLLING,
        youngs_modulus: float = YOUNG, restitution: float = RESTITUTION, wall_friction: float = WALL,
        cylinder_diameter: Optional[float] = typer.Option(None, "--cylinder-diameter", help="[m] (mode default)."),
        fill_ratio: Optional[float] = typer.Option(None, "--fill-ratio", help="Fill height / cylinder diameter."),
        lift_speed: Optional[float] = typer.Option(None, "--lift-speed", help="[m/s] (mode default)."),
        domain_factor: Optional[float] = typer.Option(None, "--domain-factor",
                                                      help="domain half-width over a 25 deg heap's foot radius "
                                                           "(default 1.5; wider for bulk that rolls far)"),
        seed: int = typer.Option(1, "--seed", help="Packing seed."),
        min_diameter: Optional[float] = typer.Option(None, "--min-diameter", help="[m] smallest sphere (mode default)."),
        max_diameter: Optional[float] = typer.Option(None, "--max-diameter",
                                                     help="[m] largest sphere, or the grains' length (mode default)."),
        grain_aspect: Optional[float] = typer.Option(None, "--grain-aspect",
                                                     help="multisphere grains of this aspect ratio (length / width, "
                                                          ">= 1), --max-diameter long, instead of spheres"),
        grain_members: int = typer.Option(3, "--grain-members", help="spheres per grain (with --grain-aspect)"),
        material: str = typer.Option("pvc", "--material",
                                     help="pvc (spheres, the calibrated set) | wheat (WHEAT multisphere grains, Table "
                                          "5-5: friction 0.5, rolling 0.3, wall 0.47; options typed on the line win)"),
        dt: Optional[float] = DT, dt_halvings: int = HALVINGS, friction_convention: str = CONVENTION,
        out: Optional[Path] = OUT, quiet: bool = QUIET) -> None:
    """Cylinder-lift test: heap angle over 32 directions (spheres, or multisphere grains with --grain-aspect)."""
    from dembody.calibration.cylinder_lift import config_for, run_cylinder_lift

    warnings.simplefilter("ignore")
    changes = {k: v for k, v in (("cylinder_diameter", cylinder_diameter), ("fill_ratio", fill_ratio),
                                 ("lift_speed", lift_speed), ("dt", dt), ("min_diameter", min_diameter),
                                 ("domain_factor", domain_factor),
                                 ("max_diameter", max_diameter), ("grain_aspect", grain_aspect)) if v is not None}
    if grain_aspect is not None:
        changes["grain_members"] = grain_members
    if material not in ("pvc", "wheat"):
        fail(f"--material = {material!r}; allowed: pvc, wheat")
    if material == "wheat":
        from dembody.calibration.common import BulkParameters
        from dembody.particles.multisphere import WHEAT

        typed = {name: value for name, value in (("friction", friction), ("rolling_friction", rolling_friction),
                                                 ("youngs_modulus", youngs_modulus), ("restitution", restitution),
                                                 ("wall_friction", wall_friction))
                 if ctx.get_parameter_source(name).name == "COMMANDLINE"}
        length = WHEAT.extent(0)
        changes = {"grain": "wheat", "min_diameter": length, "max_diameter": length} | changes
        try:
            params = BulkParameters.wheat(friction_convention=friction_convention, **typed)
            config = config_for(mode, seed=seed, **changes)
        except ValueError as err:
            fail(str(err))
    else:
        params, config = _study_inputs(config_for, mode, seed, changes, dt_halvings, friction, rolling_friction,
                                       youngs_modulus, restitution, wall_friction, friction_convention)
    result = run_cylinder_lift(params, mode=mode, config=config, progress=_Progress(quiet), dt_halvings=dt_halvings)
    typer.echo(f"cylinder lift ({mode}): angle {result.angle:.2f} +- {result.angle_std:.2f} deg over "
               f"{len(result.fit.angles)} directions; {result.particles} particles, heap {result.heap_height * 1e3:.1f} mm "
               f"high, column packing {result.column_packing:.3f}; {result.simulated_time:.2f} s simulated in "
               f"{result.wall_seconds:.0f} s at dt = {result.config['dt']:g} s")
    if out is not None:
        typer.echo(f"results in {result.save(out, command=command_line())}")


def _study_inputs(config_for, mode: str, seed: int, changes: dict, dt_halvings: int, *bulk):
    """(BulkParameters, study config) from the command line, or a clear error naming the bad value."""
    try:
        if dt_halvings < 0:
            raise ValueError(f"--dt-halvings = {dt_halvings} is invalid; allowed: 0, 1, 2, ...")
        return _params(*bulk), config_for(mode, seed=seed, **changes)
    except ValueError as err:
        fail(str(err))


@app.command()
def refit(folder: Path = typer.Argument(..., help="Folder of a stored cylinder-lift result (heap.npz, result.json)."),
          low: float = typer.Option(0.15, "--low", help="Window start, fraction of the heap height."),
          high: float = typer.Option(0.85, "--high", help="Window end, fraction of the heap height.")) -> None:
    """Fit the heap angle of a stored cylinder-lift result again with the current method: refit.json, heap_refit.png."""
    from dembody.calibration.cylinder_lift import refit_stored

    try:
        fit = refit_stored(folder, low=low, high=high, command=command_line())
    except (ValueError, OSError) as err:
        fail(str(err))
    typer.echo(f"refit ({fit.summary()['method']}): {fit.angle:.2f} +- {fit.angle_std:.2f} deg over "
               f"{len(fit.angles)} directions, window {fit.windows[0][0] * 1e3:.1f}-{fit.windows[0][1] * 1e3:.1f} mm, "
               f"heap height {fit.heap_height * 1e3:.1f} mm; written to {folder / 'refit.json'}")


@app.command()
def drawdown(mode: str = MODE, friction: float = FRICTION, rolling_friction: float = ROLLING,
             youngs_modulus: float = YOUNG, restitution: float = RESTITUTION, wall_friction: float = WALL,
             orifice: Optional[float] = typer.Option(None, "--orifice", help="Slot width [m] (mode default)."),
             seed: int = typer.Option(1, "--seed", help="Packing seed."),
             dt: Optional[float] = DT, dt_halvings: int = HALVINGS, friction_convention: str = CONVENTION,
             out: Optional[Path] = OUT, quiet: bool = QUIET) -> None:
    """Draw-down test: shear angle (upper box), angle of repose (lower box), mass flow, lower-box mass."""
    from dembody.calibration.drawdown import config_for, run_drawdown

    warnings.simplefilter("ignore")
    changes = {k: v for k, v in (("orifice", orifice), ("dt", dt)) if v is not None}
    params, config = _study_inputs(config_for, mode, seed, changes, dt_halvings, friction, rolling_friction,
                                   youngs_modulus, restitution, wall_friction, friction_convention)
    r = run_drawdown(params, mode=mode, config=config, progress=_Progress(quiet), dt_halvings=dt_halvings)
    typer.echo(f"draw-down ({mode}): shear angle {r.shear_angle:.2f} deg {[round(a, 2) for a in r.shear_angles]}, "
               f"lower box {r.lower_angle:.2f} deg {[round(a, 2) for a in r.lower_angles]}, mass flow "
               f"{r.mass_flow:.4g} kg/s, lower box {r.mass_lower:.4g} kg of {r.mass_initial:.4g} kg; "
               f"{r.particles} particles, {r.simulated_time:.2f} s simulated in {r.wall_seconds:.0f} s")
    if out is not None:
        typer.echo(f"results in {r.save(out, command=command_line())}")


@app.command()
def trough(mode: str = MODE, friction: float = FRICTION, rolling_friction: float = ROLLING,
           youngs_modulus: float = YOUNG, restitution: float = RESTITUTION, wall_friction: float = WALL,
           speeds: Optional[str] = typer.Option(None, "--speeds", help="Comma-separated rpm (mode default)."),
           run_time: Optional[float] = typer.Option(None, "--run-time", help="Seconds per speed (mode default)."),
           friction_convention: str = CONVENTION, out: Optional[Path] = OUT, quiet: bool = QUIET) -> None:
    """Rotating trough (1000 mm) with a fixed blade: blade force and dynamic angle over speed."""
    from dembody.calibration.trough import config_for, run_trough

    warnings.simplefilter("ignore")
    changes: dict = {}
    try:
        if speeds:
            changes["speeds"] = tuple(float(s) for s in speeds.split(","))
        if run_time is not None:
            changes["run_time"] = run_time
        params = _params(friction, rolling_friction, youngs_modulus, restitution, wall_friction, friction_convention)
        config = config_for(mode, **changes)
    except ValueError as err:
        fail(str(err) if "invalid" in str(err) or "unknown" in str(err) else f"--speeds = {speeds!r} is invalid; "
              "allowed: comma-separated numbers [rpm]")
    r = run_trough(params, mode=mode, config=config, progress=_Progress(quiet))
    for s in r.speeds:
        typer.echo(f"{s.rpm:5.1f} rpm: blade force {s.blade_force:.3f} N (|F| {s.blade_force_magnitude:.3f} N), "
                   f"dynamic angle {s.angle:.2f} +- {s.angle_std:.2f} deg, pile {s.pile_height * 1e3:.1f} mm")
    typer.echo(f"fits: force {r.force_fit[0]:.4g} N/rpm, angle {r.angle_fit[0]:.4g} deg/rpm")
    if out is not None:
        typer.echo(f"results in {r.save(out, command=command_line())}")


@app.command()
def sweep(folder: Path = typer.Argument(..., help="Sweep folder (one JSON per grid point; resumes)."),
          study: str = typer.Option("aor", "--study", help="aor | drawdown | synthetic."),
          mode: str = typer.Option("reduced", "--mode", help="Mode of the study (aor: quick | reduced | full)."),
          friction_range: str = typer.Option("0.1:0.7:0.1", "--friction", help="start:stop:step, within 0 ... 1.5."),
          rolling_range: str = typer.Option("0.1:0.7:0.1", "--rolling-friction", help="start:stop:step, within 0 ... 1.5."),
          youngs_modulus: float = YOUNG, restitution: float = RESTITUTION, wall_friction: float = WALL,
          scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Address of a running Dask scheduler."),
          workers: int = typer.Option(2, "--workers", help="Local cluster worker processes (1 thread each)."),
          timeout: float = typer.Option(10.0, "--timeout", help="Seconds to wait for --scheduler."),
          serial: bool = typer.Option(False, "--serial", help="Run in this process, without Dask."),
          max_runs: Optional[int] = typer.Option(None, "--max-runs", help="Stop after this many new points."),
          friction_convention: str = CONVENTION, quiet: bool = QUIET) -> None:
    """Sweep particle friction x rolling friction on Dask; finished points are kept and skipped."""
    from dembody.calibration.sweep import SweepError, SweepSpec, parameter_grid, run_sweep

    warnings.simplefilter("ignore")
    try:
        mus = parameter_grid(*_range(friction_range, "--friction"), "friction")
        murs = parameter_grid(*_range(rolling_range, "--rolling-friction"), "rolling_friction")
        base = {"youngs_modulus": youngs_modulus, "restitution": restitution, "wall_friction": wall_friction}
        if friction_convention != "dembody":  # only then: sweeps stored before the option still resume
            base["friction_convention"] = friction_convention
        spec = SweepSpec(study=study, mode=mode, frictions=mus, rolling_frictions=murs, base=base)
        outcome = run_sweep(spec, folder, scheduler=scheduler, workers=workers, serial=serial, timeout=timeout,
                            max_runs=max_runs, progress=not quiet)
    except (ValueError, SweepError) as err:
        fail(str(err))
    typer.echo(f"sweep {folder}: {len(outcome.ran)} run now, {len(outcome.skipped)} found done, "
               f"{len(outcome.failed)} failed")
    for name, err in outcome.failed.items():
        typer.echo(f"  failed {name}: {err}", err=True)


def _range(text: str, option: str) -> tuple[float, float, float]:
    parts = text.split(":")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) == 1:
        values = [values[0], values[0], 1.0]
    if len(values) != 3:
        raise ValueError(f"{option} = {text!r} is invalid; allowed: start:stop:step or one value")
    return values[0], values[1], values[2]


@app.command()
def report(folders: list[Path] = typer.Argument(..., help="Sweep folders (aor and/or drawdown)."),
           out: Path = typer.Option(..., "--out", "-o", help="Folder for report.png/json/md.")) -> None:
    """Calibration report: contour maps, target bands, intersection, chosen pair (Fig. 4-16, Table 4-3)."""
    from dembody.calibration.report import build_report
    from dembody.calibration.sweep import SweepError

    try:
        build_report(folders, out)
    except (ValueError, SweepError) as err:
        fail(str(err))
    typer.echo((Path(out) / "report.md").read_text())


class _RunsProgress(_Progress):
    """Progress lines of a study of several runs: the simulated time starts again with each run."""

    def __call__(self, phase: str, t: float) -> None:
        if t < self.last:
            self.last = -1.0
        super().__call__(phase, t)


@app.command("coarse-grain")
def coarse_grain(quick: bool = typer.Option(False, "--quick", help="Quick mode (seconds per factor; for tests)."),
                 factors: str = typer.Option("1,1.5,2", "--factors",
                                             help="Comma-separated grain scale factors, 1 among them."),
                 seed: int = typer.Option(1, "--seed", help="Packing seed."),
                 friction: float = FRICTION, rolling_friction: float = ROLLING, youngs_modulus: float = YOUNG,
                 restitution: float = RESTITUTION, wall_friction: float = WALL, dt_halvings: int = HALVINGS,
                 friction_convention: str = CONVENTION, out: Optional[Path] = OUT,
                 as_json: bool = typer.Option(False, "--json", help="Print the result as JSON."),
                 quiet: bool = QUIET) -> None:
    """Coarse-graining validation: cylinder-lift angle and slot-discharge mass flow per factor (docs/coarse_graining.md)."""
    from dembody.calibration.coarse_grain import check_factors, run_coarse_grain_validation
    from dembody.cli.common import echo_json, output_folder

    warnings.simplefilter("ignore")
    mode = "quick" if quick else "full"
    try:
        try:
            values = tuple(float(f) for f in factors.split(","))
        except ValueError:
            raise ValueError(f"--factors = {factors!r} is invalid; allowed: comma-separated numbers 1 ... 4, "
                             "1 among them") from None
        values = check_factors(values)
        if dt_halvings < 0:
            raise ValueError(f"--dt-halvings = {dt_halvings} is invalid; allowed: 0, 1, 2, ...")
        params = _params(friction, rolling_friction, youngs_modulus, restitution, wall_friction, friction_convention)
    except ValueError as err:
        fail(str(err))
    folder = output_folder(out) if out is not None else None
    command = command_line()
    done: set = set()

    def on_run_done(result) -> None:
        for r in result.runs:
            for test, value in (("cylinder", r.cylinder_angle), ("drawdown", r.mass_flow)):
                if value is None or (r.factor, test) in done:
                    continue
                done.add((r.factor, test))
                text = (f"heap angle {r.cylinder_angle:.2f} deg, {r.cylinder_particles} spheres, "
                        f"{r.cylinder_wall_seconds:.0f} s" if test == "cylinder" else
                        f"mass flow {r.mass_flow:.4g} kg/s, lower heap {r.drawdown_lower_angle:.2f} deg, "
                        f"{r.drawdown_particles} spheres, {r.drawdown_wall_seconds:.0f} s")
                print(f"factor {r.factor:g} {test}: {text}", file=sys.stderr, flush=True)
        if folder is not None:  # partial results survive an interrupted run
            result.save(folder, command=command)

    try:
        result = run_coarse_grain_validation(values, mode=mode, params=params, seed=seed,
                                             progress=_RunsProgress(quiet), on_run_done=on_run_done,
                                             dt_halvings=dt_halvings)
    except ValueError as err:
        fail(str(err))
    if folder is not None:
        result.save(folder, command=command)
    if as_json:
        echo_json(result.to_dict())
        return
    typer.echo(f"coarse-graining validation ({mode}), {result.wall_seconds:.0f} s:")
    typer.echo(result.table())
    if folder is not None:
        typer.echo(f"results in {folder}")
