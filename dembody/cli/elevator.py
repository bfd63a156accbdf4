"""Command-line group `dembody elevator ...`."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer

from dembody.cli.common import HELP_MARKUP, echo_json, fail, output_folder

app = typer.Typer(
    rich_markup_mode=HELP_MARKUP, help="Bucket-elevator tools.", no_args_is_help=True)


@app.command()
def design(
    case: Path = typer.Argument(..., help="case file (YAML) with 'elevator:' and 'design:' sections"),
    as_json: bool = typer.Option(False, "--json", help="print the report as JSON instead of text"),
    plot: Optional[Path] = typer.Option(None, "--plot", help="write the one-page figure (PNG/PDF/SVG)"),
    simulated_wss: Optional[Path] = typer.Option(
        None, "--simulated-wss",
        help="JSON result of a scooping study (specific_scooping_work_J_per_kg, belt_speed_m_per_s); "
             "put into Eq. 34 and reported beside the handbook values"),
    output: Optional[Path] = typer.Option(None, "--output", "-o", help="write the report to this file"),
) -> None:
    """Design numbers by VDI 2324 / Beumer-Wehmeier / Dilefeld (Eq. 8-34) for CASE."""
    from dembody.elevator.case import CaseError, load_case
    from dembody.elevator.design import design_elevator
    from dembody.elevator.simulated import load_simulated_wss

    try:
        c = load_case(case)
        sim = load_simulated_wss(simulated_wss) if simulated_wss is not None else c.simulated_wss
        result = design_elevator(c.description, c.inputs, simulated_wss=sim, base_dir=c.base_dir,
                                 title=c.title)
    except (CaseError, ValueError) as exc:
        fail(str(exc))
    text = json.dumps(result.to_dict(), indent=2, ensure_ascii=False) if as_json else result.to_text()
    if output is not None:
        output.parent.mkdir(parents=True, exist_ok=True)
        output.write_text(text if text.endswith("\n") else text + "\n", encoding="utf-8")
    else:
        typer.echo(text.rstrip("\n"))
    if plot is not None:
        result.plot(plot)
        typer.echo(f"figure written to {plot}", err=True)


@app.command()
def buckets(
    check: bool = typer.Option(False, "--check", help="recompute r_T/r_a and theta of every row "
                                                      "(Eq. 32-33) and report rows that do not match"),
    size: Optional[str] = typer.Option(None, "--size", help="look up one size, e.g. 125x106 or 125x106-C"),
    as_json: bool = typer.Option(False, "--json", help="JSON output"),
) -> None:
    """The bucket series of Tables 2-4 to 2-7 (Dilefeld), a lookup, or the table check."""
    from dataclasses import asdict

    from dembody.elevator import buckets as bk

    if size is not None:
        try:
            rows = bk.lookup_bucket(size)
        except ValueError as exc:
            fail(str(exc))
        if not rows:
            fail(f"bucket size {size!r} is not in Tables 2-4 to 2-7; sizes there: "
                  f"{', '.join(bk.known_sizes())}")
        if as_json:
            echo_json([asdict(r) for r in rows])
        else:
            for r in rows:
                p = r.printed
                typer.echo(f"Table {r.table} row {r.row} ({r.series}): {r.designation}  "
                           f"V_b = {p['volume_dm3']} dm^3, D_T = {p['drum_diameter_m']} m, "
                           f"l_T = {p['pitch_m']} m, r_T/r_a = {p['rT_over_ra']}, theta = {p['theta']}")
        return
    if check:
        result = bk.check_bucket_tables()
        typer.echo(json.dumps(result.to_dict(), indent=2) if as_json else result.to_text())
        if result.mismatches:
            raise typer.Exit(code=1)
        return
    typer.echo(json.dumps(bk.tables_dict(), indent=2) if as_json else bk.tables_text().rstrip("\n"))


@app.command()
def speeds(
    as_json: bool = typer.Option(False, "--json", help="JSON output"),
) -> None:
    """Check Table 5-1 (test elevator speed series): Fr^2 by Eq. 9 and the class of Table 2-2."""
    from dembody.elevator.speeds import check_speed_table

    result = check_speed_table()
    typer.echo(json.dumps(result.to_dict(), indent=2) if as_json else result.to_text())


@app.command()
def discharge(
    ctx: typer.Context,
    out: Path = typer.Option(Path("runs/discharge"), "--out", "-o", help="output folder (result.json, discharge.png, "
                                                                          "case.yaml, VTK, command.txt); with --all "
                                                                          "one sub-folder per case"),
    speed: float = typer.Option(4.22, "--speed", help="belt speed v [m/s]"),
    stiffness: float = typer.Option(4e5, "--stiffness", help="bucket-belt joint stiffness k [N m/rad] (> 0)"),
    fill: float = typer.Option(0.7, "--fill", help="fill grade of the loaded buckets, 0 < fill <= 1 (of 0.9 dm^3)"),
    material: str = typer.Option("pvc", "--material", help="pvc (spheres) | wheat (WHEAT multisphere grains, scaled by F, Table 5-5)"),
    buckets: Optional[int] = typer.Option(None, "--buckets", help="loaded buckets (default 4; --quick 2)"),
    coarse_grain: Optional[float] = typer.Option(None, "--coarse-grain", help="grain scale factor F (default 2; --quick 3)"),
    dt: Optional[float] = typer.Option(None, "--dt", help="time step [s] (default: the engine's check for the grains)"),
    single_sphere: bool = typer.Option(False, "--single-sphere", help="one sphere per bucket instead of the fill "
                                                                      "(the closed-form checks: release, free flight)"),
    smooth: bool = typer.Option(False, "--smooth", help="grains frictionless on the steel (friction, rolling friction 0)"),
    open_head: bool = typer.Option(False, "--open-head", help="no head housing: nothing in the way of a throw"),
    case_file: Optional[Path] = typer.Option(None, "--case", help="discharge case file (YAML with a 'discharge:' "
                                                                   "section); options typed on the line override it"),
    quick: bool = typer.Option(False, "--quick", help="a first look: F = 3, 2 buckets, 0.3 s of flight (about a minute)"),
    all_cases: bool = typer.Option(False, "--all", help="the study: speeds 1, 2, 4, 4.22 m/s x k 5e4, 4e5, 4e6 x fill "
                                                        "0.5, 0.9 x pvc, wheat as independent Dask tasks"),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Dask scheduler address (default: a local cluster)"),
    workers: int = typer.Option(2, "--workers", min=1, help="local cluster worker processes (--all)"),
    fresh: bool = typer.Option(False, "--fresh", help="--all: run every case again (default: finished cases are kept)"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress lines"),
    as_json: bool = typer.Option(False, "--json", help="print the result as JSON on stdout"),
) -> None:
    """Discharge at the head (issue 24): filled buckets over the head drum into the head housing;
    where the bulk goes (chute, back down the strands, still in the bucket), the discharge angles,
    the throw band and the pole-height class (Eq. 8-9)."""
    import sys
    import time as _time

    from dembody.cli.common import command_line
    from dembody.elevator import discharge_run as dr
    from dembody.io.progress import RateWindow, format_eta
    from dembody.io.schema import CaseError

    given = {"speed_m_per_s": speed, "stiffness_n_m_per_rad": stiffness, "fill": fill, "material": material,
             "loaded_buckets": buckets, "coarse_grain": coarse_grain, "time_step_s": dt,
             "single_sphere": single_sphere or None, "smooth": smooth or None, "housing": False if open_head else None}
    with_default = {"speed_m_per_s": "speed", "stiffness_n_m_per_rad": "stiffness", "fill": "fill", "material": "material"}
    try:
        from dembody.studies.common import load_study_section
        fields = load_study_section(case_file, "discharge") if case_file is not None else {}
        if quick:
            fields = {**fields, **dr.QUICK}
        for k, v in given.items():
            typed = k not in with_default or ctx.get_parameter_source(with_default[k]).name == "COMMANDLINE"
            if v is None or (not typed and k in fields):
                continue
            fields[k] = v
        spec = dr.spec_from(fields)
        dr.check_spec(spec)
        specs = dr.study_specs(spec) if all_cases else None
    except (CaseError, ValueError) as err:
        fail(str(err))
    folder = output_folder(out)
    if specs is not None:
        study = dr.run_all(specs, folder, scheduler=scheduler, workers=workers, fresh=fresh, progress=not quiet,
                           command=command_line())
        if as_json:
            echo_json(study)
        else:
            typer.echo(dr.format_findings(study["findings"]))
        if study["failed"]:
            for label, err in study["failed"].items():
                typer.echo(f"failed: {label}: {err}", err=True)
            raise typer.Exit(code=1)
        typer.echo(f"results in {folder} (table.md, study.json)", err=True)
        return
    window, last = RateWindow(30.0), [-1e9]

    def progress(run) -> None:
        now = _time.perf_counter()
        window.add(run.time, now)
        if quiet or now - last[0] < 5.0:
            return
        last[0] = now
        print(f"  {spec.label()}: t = {run.time:.3f} / {run.end_time_s:.3f} s, {run.sim.particles.count} grains, "
              f"{format_eta(window.eta(run.end_time_s - run.time))}", file=sys.stderr, flush=True)
    result = dr.run_discharge(spec, folder, command=command_line(), progress=progress)
    if as_json:
        echo_json(result)
        return
    d = result["destinations"]
    typer.echo("destination      mass [kg]  fraction")
    for name, v in d.items():
        typer.echo(f"{name:15s} {v['mass_kg']:9.4f}  {v['fraction']:8.3f}")
    ph = result["pole_height"]
    start = result["discharge_start_deg_mean"]
    typer.echo(f"discharge start {'-' if start is None else f'{start:.1f}'} deg from the top (mean over the buckets); "
               f"pole height {ph['pole_height_m']:.3f} m, Fr^2 {ph['froude_squared']:.2f}: {ph['class']}")
    for k, sphere in enumerate(result.get("single_sphere", [])):
        lc, fl = sphere.get("last_contact"), sphere.get("flight")
        if lc:
            typer.echo(f"sphere {k}: last contact at {lc['drum_angle_deg']:.1f} deg, {1e3 * lc['distance_from_lip_m']:.1f} mm "
                       f"from the lip, {lc['speed_m_per_s']:.2f} m/s; off the parabola {fl['max_deviation_m']:.2e} m "
                       f"over {fl['path_m']:.3f} m")
    typer.echo(f"results in {folder}", err=True)


@app.command("scoop-table")
def scoop_table(
    folders: list[Path] = typer.Argument(..., help="scoop result folders (each with result.json)"),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="folder for table_5_3.md, table_5_3.json, command.txt"),
    as_json: bool = typer.Option(False, "--json", help="print the comparison as JSON on stdout"),
) -> None:
    """The 4.22 m/s scoop results beside Table 5-3: each column with its ratio, F_H / eta, and the
    order of m0 and W_SS across the cases."""
    from dembody.cli.common import command_line
    from dembody.elevator.scoop_result import format_table_5_3, table_5_3_comparison
    from dembody.io.files import atomic_write_text

    results = []
    for folder in folders:
        path = folder / "result.json"
        if not path.exists():
            fail(f"folder = {str(folder)!r}: no result.json; allowed: the --out folder of a scoop run")
        results.append(json.loads(path.read_text()))
    comparison = table_5_3_comparison(results)
    text = format_table_5_3(comparison)
    if out is not None:
        folder = output_folder(out)
        atomic_write_text(folder / "table_5_3.md", text + "\n")
        atomic_write_text(folder / "table_5_3.json", json.dumps(comparison | {"command": command_line()}, indent=2) + "\n")
        atomic_write_text(folder / "command.txt", command_line() + "\n")
    if as_json:
        echo_json(comparison)
    else:
        typer.echo(text)


@app.command()
def transition(
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="folder for transition.json, transition.png, command.txt"),
    as_json: bool = typer.Option(False, "--json", help="print the table as JSON on stdout"),
) -> None:
    """Clothoid boots: circle deviation Delta R and strand spacing against the tangent angle
    (Figure 6-2), and the variants I / II with their axis distance (the belt length kept)."""
    from dembody.cli.common import command_line
    from dembody.elevator.transition import plot_transition_table, transition_table
    from dembody.io.files import atomic_write_text

    table = transition_table()
    if out is not None:
        folder = output_folder(out)
        atomic_write_text(folder / "transition.json", json.dumps(table | {"command": command_line()}, indent=2) + "\n")
        atomic_write_text(folder / "command.txt", command_line() + "\n")
        plot_transition_table(table, folder / "transition.png")
        typer.echo(f"results in {folder}", err=True)
    if as_json:
        echo_json(table)
        return
    for name, row in table["variants"].items():
        tau = "-" if row["tau_deg"] is None else f"{row['tau_deg']:.0f} deg"
        typer.echo(f"{name:12s} tau {tau:>7s}  R {1e3 * row['apex_radius_m']:6.1f} mm  Delta R "
                   f"{1e3 * row['circle_shift_m']:5.1f} mm  strands {1e3 * row['strand_spacing_m']:6.1f} mm apart  "
                   f"H {row['axis_distance_m']:.4f} m  belt {row['belt_length_m']:.4f} m")


@app.command()
def kinematics(
    speed: float = typer.Option(..., "--speed", help="belt speed v [m/s], 0 < v <= 50"),
    stiffness: float = typer.Option(4e5, "--stiffness", help="joint torsion stiffness k [N m/rad], > 0"),
    damping: float = typer.Option(2e2, "--damping", help="joint torsion damping d [N m s/rad], >= 0"),
    bucket_mass: Optional[float] = typer.Option(None, "--bucket-mass",
                                                help="bucket mass m_B [kg], > 0 (default: the parametric bucket's "
                                                     "sheet, 0.361 kg)"),
    bucket_inertia: Optional[float] = typer.Option(None, "--bucket-inertia",
                                                   help="own inertia about the centre of mass [kg m^2], >= 0 "
                                                        "(default: the parametric bucket's, scaled with m_B)"),
    logger_x: float = typer.Option(0.0, "--logger-x", help="accelerometer along the belt travel from the joint [m]"),
    logger_z: Optional[float] = typer.Option(None, "--logger-z",
                                             help="accelerometer along the belt normal from the joint [m] "
                                                  "(default r_B)"),
    logger_plot: Optional[Path] = typer.Option(None, "--logger-plot",
                                               help="write the logger's specific force over the lap (PNG)"),
    as_json: bool = typer.Option(False, "--json", help="print the summary as JSON"),
    plot: Optional[Path] = typer.Option(None, "--plot", help="write Figs. 5-20 to 5-23 for this run (PNG/PDF/SVG)"),
    out: Optional[Path] = typer.Option(None, "--out", help="directory for summary.json and timeseries.csv"),
    vtk: Optional[Path] = typer.Option(None, "--vtk", help="directory for the VTK series of the whole belt"),
    vtk_frames: int = typer.Option(60, "--vtk-frames", help="frames over one revolution for --vtk, >= 1"),
    vtk_dt: float = typer.Option(5e-5, "--vtk-dt", help="machine-model step for --vtk [s], > 0"),
) -> None:
    """One bucket over one lap at belt speed --speed: deviation angle, angular velocities and
    accelerations, centre-of-mass speed, Fr^2 and discharge class (Figs. 5-20 to 5-23)."""
    import math

    def check(name, value, ok, allowed):
        if not (math.isfinite(value) and ok):
            fail(f"{name} = {value!r} is not allowed (allowed: {allowed})")

    check("--speed", speed, 0.0 < speed <= 50.0, "0 < v <= 50 m/s")
    check("--stiffness", stiffness, stiffness > 0.0, "k > 0 N m/rad")
    check("--damping", damping, damping >= 0.0, "d >= 0 N m s/rad")
    if bucket_mass is not None:
        check("--bucket-mass", bucket_mass, 0.0 < bucket_mass <= 1000.0, "0 < m_B <= 1000 kg")
    if bucket_inertia is not None:
        check("--bucket-inertia", bucket_inertia, bucket_inertia >= 0.0, "I >= 0 kg m^2")
    check("--logger-x", logger_x, abs(logger_x) <= 5.0, "|x| <= 5 m")
    if logger_z is not None:
        check("--logger-z", logger_z, abs(logger_z) <= 5.0, "|z| <= 5 m")
    if vtk is not None:
        if vtk_frames < 1:
            fail(f"--vtk-frames = {vtk_frames!r} is not allowed (allowed: integer >= 1)")
        check("--vtk-dt", vtk_dt, vtk_dt > 0.0, "dt > 0 s")

    from dembody.elevator.bucket_belt import BucketBeltParams, logger_specific_force
    from dembody.elevator.kinematics_report import export_vtk, kinematics_summary, plot_kinematics, plot_logger

    kw = dict(belt_speed_m_per_s=speed, stiffness_n_m_per_rad=stiffness, damping_n_m_s_per_rad=damping)
    if bucket_mass is not None:
        kw["bucket_mass_kg"] = bucket_mass
    if bucket_inertia is not None:
        kw["bucket_inertia_kg_m2"] = bucket_inertia
    from dembody.io.progress import ProgressLine

    try:
        params = BucketBeltParams(**kw)
        typer.echo(f"one lap of one bucket at {speed:g} m/s ...", err=True)
        logger_pos = (logger_x, params.com_offset_m if logger_z is None else logger_z)
        summary, kin = kinematics_summary(params, logger_position_body_m=logger_pos)
    except ValueError as exc:
        fail(str(exc))
    result = summary.to_dict()
    if out is not None:
        import numpy as np

        from dembody.io.files import atomic_write_text
        output_folder(out)
        atomic_write_text(out / "summary.json", json.dumps(result, indent=2) + "\n")
        cols = {"time_s": kin.time_s, "belt_position_m": kin.belt_position_m,
                "deviation_angle_rad": kin.deviation_angle_rad,
                "bucket_angular_velocity_rad_per_s": kin.bucket_angular_velocity_rad_per_s,
                "belt_angular_velocity_rad_per_s": kin.belt_angular_velocity_rad_per_s,
                "bucket_angular_acceleration_rad_per_s2": kin.bucket_angular_acceleration_rad_per_s2,
                "belt_angular_acceleration_rad_per_s2": kin.belt_angular_acceleration_rad_per_s2,
                "com_speed_m_per_s": kin.com_speed_m_per_s}
        f_log = logger_specific_force(kin, logger_pos)
        cols["logger_y_m_per_s2"], cols["logger_z_m_per_s2"] = f_log[:, 1], f_log[:, 2]
        np.savetxt(out / "timeseries.csv", np.column_stack(list(cols.values())), delimiter=",",
                   header=",".join(cols), comments="", fmt="%.9g")
    if plot is not None:
        plot_kinematics(kin, plot, summary)
        typer.echo(f"figure written to {plot}", err=True)
    if logger_plot is not None:
        plot_logger([kin], logger_plot, logger_pos)
        typer.echo(f"logger figure written to {logger_plot}", err=True)
    if vtk is not None:
        typer.echo(f"VTK series of the whole belt: {vtk_frames} frames at dt = {vtk_dt:g} s ...", err=True)
        info = export_vtk(params, vtk, frames=vtk_frames, dt=vtk_dt,
                          progress=ProgressLine("VTK frames", vtk_frames, "frames"))
        result["vtk"] = info
        typer.echo(f"VTK series written to {vtk} ({info['frames']} frames, {info['steps']} steps)", err=True)
    typer.echo(json.dumps(result, indent=2) if as_json else summary.to_text())


@app.command()
def belt(
    out: Path = typer.Option(Path("runs/elevator_belt"), "--out", "-o", help="output folder (VTK, CSV, summary.json)"),
    quick: bool = typer.Option(False, "--quick", help="buckets 41 and 42, 4 grains each, 0.35 s (a first look)"),
    until: Optional[float] = typer.Option(None, "--until", help="stop at this time [s] (default 0.4, --quick 0.35)"),
    speed: float = typer.Option(4.22, "--speed", help="belt speed v [m/s], 0 < v <= 50"),
    grains_per_bucket: Optional[int] = typer.Option(None, "--grains-per-bucket",
                                                    help="PVC grains (6 mm) per loaded bucket, 1 ... 15 "
                                                         "(default 8, --quick 4)"),
    threads: Optional[int] = typer.Option(None, "--threads", "-t", min=1, help="worker threads"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress lines"),
    as_json: bool = typer.Option(False, "--json", help="print the summary as JSON"),
) -> None:
    """The coupled bucket belt (89 steel buckets, DEM) carrying PVC grains over the head drum: loaded
    buckets start on the up-leg below the head; at 4.22 m/s the grains are thrown off round the head.
    Writes particles.pvd and meshes.pvd (ParaView), timeseries.csv, case.yaml and summary.json
    (expected results: cases/elevator/README.md)."""
    import math
    import warnings
    from dataclasses import replace

    from dembody.cli.common import warn_to_stderr
    from dembody.elevator.belt_example import QUICK_SETTINGS, BeltExampleSettings, run_belt_example
    from dembody.io.progress import ProgressLine, print_compile_notice_if_cold

    warnings.showwarning = warn_to_stderr
    if not (math.isfinite(speed) and 0.0 < speed <= 50.0):
        fail(f"--speed = {speed!r} is not allowed (allowed: 0 < v <= 50 m/s)")
    if until is not None and not (math.isfinite(until) and until > 0.0):
        fail(f"--until = {until!r} is not allowed (allowed: > 0 s)")
    try:
        settings = replace(QUICK_SETTINGS if quick else BeltExampleSettings(), belt_speed_m_per_s=speed)
        if grains_per_bucket is not None:
            settings = replace(settings, grains_per_bucket=grains_per_bucket)
    except ValueError as err:
        fail(str(err).replace("grains_per_bucket", "--grains-per-bucket"))
    output_folder(out)
    end = settings.end_time_s if until is None else until
    if not quiet:
        print_compile_notice_if_cold(meshes=True)
    line = ProgressLine("belt", end, "s", enabled=not quiet)
    try:
        summary = run_belt_example(out, settings, until=until, progress=line, threads=threads)
    except ValueError as err:
        fail(str(err))
    if as_json:
        echo_json(summary)
    else:
        typer.echo(f"belt at {summary['belt_speed_m_per_s']:g} m/s (Fr^2 = {summary['froude_squared']:.2f}): "
                   f"{summary['grains']} grains in buckets {summary['loaded_buckets']}; at t = "
                   f"{summary['simulated_time_s']:.3f} s {summary['grains_in_their_buckets_at_end']} still in their buckets, "
                   f"{summary['grains_thrown_off_at_end']} thrown off ({summary['grains_left_domain']} left the "
                   f"head region); highest grain {summary['highest_grain_m']:.3f} m (head axis "
                   f"{summary['head_drum_axis_m']:g} m); {summary['steps']} steps in {summary['wall_seconds']:.1f} s")
    typer.echo(f"results in {out} (open particles.pvd and meshes.pvd in ParaView)", err=True)


@app.command()
def scoop(
    ctx: typer.Context,
    out: Path = typer.Option(Path("runs/scoop"), "--out", "-o",
                             help="output folder (result.json, case.yaml, plots, VTK, checkpoint.npz); with --all one "
                                  "sub-folder per case"),
    speed: float = typer.Option(4.22, "--speed", help="belt speed v [m/s] (Table 5-2: 0.53, 1.19, 2.12, 4.22)"),
    feed: str = typer.Option("return", "--feed", help="feed side: return (down-going strand) | loaded (up-going)"),
    cohesion: str = typer.Option("none", "--cohesion", help="none (calibrated PVC) | high (SJKR 150,000 J/m^3)"),
    mass_flow: Optional[float] = typer.Option(None, "--mass-flow", help="feed [kg/s] (default: Table 5-2 at the speed)"),
    coarse_grain: Optional[float] = typer.Option(None, "--coarse-grain",
                                                 help="grain scale factor F, 1 ... 4 (default 2; --quick 3)"),
    cohesion_scaling: str = typer.Option("stress", "--cohesion-scaling",
                                         help="coarse-grained cohesion: stress (k kept) | bond (k x F)"),
    end_time: Optional[float] = typer.Option(None, "--end-time", help="simulated time at most [s] (default 6; --quick 0.8)"),
    until_steady: bool = typer.Option(False, "--until-steady", help="stop once the steady-state test holds"),
    dt: Optional[float] = typer.Option(None, "--dt", help="time step [s] (default 2.5e-5 s x F)"),
    friction_convention: str = typer.Option("dembody", "--friction-convention", help="dembody | liggghts"),
    bucket_mesh: str = typer.Option("coarse", "--bucket-mesh", help="coarse (512 triangles) | fine (2,372)"),
    boot_shape: str = typer.Option("circle", "--boot", help="belt line at the tail: circle | clothoid-I (tau 60 deg, "
                                                            "the drum kept) | clothoid-II (tau 90 deg, the strands kept) "
                                                            "| clothoid (--tau, --apex-radius)"),
    tau: Optional[float] = typer.Option(None, "--tau", help="tangent angle of each clothoid [deg], 0 < tau <= 90 "
                                                            "(--boot clothoid; default 60)"),
    apex_radius: Optional[float] = typer.Option(None, "--apex-radius", help="radius at the apex of a clothoid boot [m] "
                                                                             "(--boot clothoid; default r_T = 0.205)"),
    case_file: Optional[Path] = typer.Option(None, "--case", help="scoop case file (YAML with a 'scoop:' section); "
                                                                   "options given on the line override it"),
    quick: bool = typer.Option(False, "--quick", help="a first look: coarse grain 3, a 4 kg bed at the start, 0.8 s at 4.22 m/s (minutes)"),
    all_cases: bool = typer.Option(False, "--all", help="the 16 cases of Table 5-2 as independent Dask tasks"),
    sweep_tau: Optional[str] = typer.Option(None, "--sweep-tau", help="tangent angles [deg], e.g. 30,40,50,60,70,80,90: "
                                                                      "the circle and a clothoid boot at each as Dask "
                                                                      "tasks, sweep.json / sweep.png with the best"),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Dask scheduler address (default: a local cluster)"),
    workers: int = typer.Option(2, "--workers", min=1, help="local cluster worker processes (--all)"),
    threads: Optional[int] = typer.Option(None, "--threads", "-t", min=1, help="worker threads of one run"),
    fresh: bool = typer.Option(False, "--fresh", help="ignore a checkpoint in --out and start again"),
    report: bool = typer.Option(False, "--report", help="write the result of the checkpoint in --out as it stands "
                                                        "(a run going on elsewhere), without stepping"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress lines"),
    as_json: bool = typer.Option(False, "--json", help="print the result (summary) as JSON on stdout"),
) -> None:
    """Scooping resistance in the boot (Table 5-2 / 5-3): the coupled elevator fed with PVC.

    Runs resume from out/checkpoint.npz when started again on the same folder (--fresh starts anew);
    SIGINT / SIGTERM checkpoint and stop (exit 130 / 143)."""
    import warnings

    from dembody.cli.common import command_line
    from dembody.elevator import scoop as sc
    from dembody.io.schema import CaseError

    given = {"speed_m_per_s": speed, "feed": feed, "cohesion": cohesion, "mass_flow_kg_per_s": mass_flow,
             "coarse_grain": coarse_grain, "end_time_s": end_time, "until_steady": until_steady or None,
             "time_step_s": dt, "friction_convention": friction_convention, "bucket_mesh": bucket_mesh,
             "threads": threads, "boot_shape": boot_shape, "tau_deg": tau, "apex_radius_m": apex_radius,
             "cohesion_scaling": cohesion_scaling}
    # Options with a default value override the case file (and --quick) only when typed on the line.
    with_default = {"speed_m_per_s": "speed", "feed": "feed", "cohesion": "cohesion",
                    "friction_convention": "friction_convention", "bucket_mesh": "bucket_mesh",
                    "boot_shape": "boot_shape", "cohesion_scaling": "cohesion_scaling"}
    try:
        fields = sc.load_scoop_case(case_file) if case_file is not None else {}
        if quick:
            fields = {**fields, **sc.QUICK}
        for k, v in given.items():
            # compared by name: typer carries its own copy of click, with its own enum
            typed = k not in with_default or ctx.get_parameter_source(with_default[k]).name == "COMMANDLINE"
            if v is None or (not typed and k in fields):
                continue
            fields[k] = v
        spec = sc.spec_from(fields)
        if all_cases and sweep_tau:
            raise ValueError("--all and --sweep-tau: allowed: one of them")
        taus = None
        if sweep_tau:
            from dembody.elevator.transition import sweep_specs
            try:
                taus = [float(t) for t in sweep_tau.split(",") if t.strip()]
            except ValueError:
                raise ValueError(f"--sweep-tau = {sweep_tau!r}; allowed: angles in (0, 90] deg, comma separated") from None
            sweep_specs(spec, taus)   # checks the angles before anything runs
        if all_cases:
            specs = sc.table_5_2_specs(spec)
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("always", RuntimeWarning)
                sc.check_spec(spec)
    except (CaseError, ValueError) as err:
        fail(str(err))
    folder = output_folder(out)
    command = command_line()
    if taus is not None:
        from dembody.elevator.transition import tau_sweep
        sweep = tau_sweep(spec, taus, folder, scheduler=scheduler, workers=workers, fresh=fresh, progress=not quiet,
                          command=command)
        if as_json:
            echo_json(sweep)
        else:
            typer.echo(sc.format_table([r for r in json.loads((folder / "table.json").read_text())["cases"]]))
            best = sweep["best"]
            typer.echo(f"best: tau = {best['tau_deg']:g} deg, W_SS,mean {best['wss_mean_j_per_kg']:.1f} J/kg"
                       if best else "best: none (no clothoid case steady)")
            typer.echo(f"sweep: {folder / 'sweep.json'}, {folder / 'sweep.png'}", err=True)
        return
    if all_cases:
        outcome = sc.run_all(specs, folder, scheduler=scheduler, workers=workers, fresh=fresh, progress=not quiet,
                             command=command)
        if as_json:
            echo_json(outcome)
        else:
            typer.echo(sc.format_table(outcome["cases"]))
            typer.echo(f"table: {folder / 'table.md'}", err=True)
        if outcome["failed"]:
            raise typer.Exit(code=1)
        return
    from dembody.io.progress import print_compile_notice_if_cold

    if not quiet:
        print_compile_notice_if_cold(meshes=True)
    try:
        result = sc.run_scoop(spec, folder, command=command, progress=None if quiet else sc.ProgressReport(spec),
                              resume=not fresh, report_only=report)
    except ValueError as err:
        fail(str(err))
    summary = result.summary()
    if as_json:
        echo_json(summary)
    else:
        typer.echo(sc.format_table([summary]))
        typer.echo(f"results: {folder}", err=True)
    if result.signal is not None:
        import signal as signal_module
        raise typer.Exit(code=130 if result.signal == signal_module.SIGINT else 143)
