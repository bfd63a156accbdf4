"""Command-line group `dembody verify ...`: verification studies of the machine side."""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Optional

import typer

from dembody.cli.common import HELP_MARKUP, echo_json, fail, output_folder, provenance
from dembody.io.files import atomic_write_text

app = typer.Typer(
    rich_markup_mode=HELP_MARKUP, help="Verification studies (closed-form checks of the machine models).", no_args_is_help=True)


@app.callback()
def _group() -> None:
    """Verification studies of the machine side (a group even with one command)."""


@app.command()
def pendulum(
    t_end: float = typer.Option(20.0, "--t-end", min=1e-6, help="simulated time [s]"),
    euler_step: float = typer.Option(1e-3, "--euler-step", min=1e-9, help="explicit Euler step h [s]"),
    adaptive: str = typer.Option("rk45", "--adaptive", help="adaptive method: rk45, rk23 or bdf"),
    rtol: float = typer.Option(1e-6, "--rtol", min=1e-14, help="relative tolerance of the adaptive method"),
    atol: float = typer.Option(1e-9, "--atol", min=1e-16, help="absolute tolerance of the adaptive method"),
    as_json: bool = typer.Option(False, "--json", help="print the result as JSON (with time series)"),
    plot: Optional[Path] = typer.Option(None, "--plot", help="write the energy/angle figure (PNG/PDF/SVG)"),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="folder for pendulum.json and pendulum.png"),
) -> None:
    """Plane pendulum of section 3.1.4 (l = 1 m, phi0 = pi/2, 20 s): explicit Euler gains energy, the
    adaptive method keeps it within 0.1 %. Exit code 1 when a check fails."""
    from dembody.mbs.verify import verify_pendulum

    try:
        result = verify_pendulum(t_end=t_end, euler_step=euler_step, adaptive=adaptive, rtol=rtol, atol=atol)
    except ValueError as err:
        fail(str(err))
    command = (f"dembody verify pendulum --t-end {t_end:g} --euler-step {euler_step:g} --adaptive {adaptive} "
               f"--rtol {rtol:g} --atol {atol:g}")
    if out is not None:
        command += f" --out {shlex.quote(str(out))}"
    result.provenance = provenance(command, version=True)
    if out is not None:
        output_folder(out)
        atomic_write_text(out / "pendulum.json", result.to_json() + "\n")
        result.plot(out / "pendulum.png")
        typer.echo(f"wrote {out / 'pendulum.json'} and {out / 'pendulum.png'}", err=True)
    if plot is not None:
        result.plot(plot)
        typer.echo(f"figure written to {plot}", err=True)
    typer.echo(result.to_json() if as_json else result.to_text())
    if not result.passed:
        raise typer.Exit(code=1)


@app.command("pendulum-impact")
def pendulum_impact(
    machine: str = typer.Option("builtin", "--machine",
                                help="builtin, fmu-cs, fmu-me (FMI 2.0), fmu3-cs, fmu3-me (FMI 3.0) or all"),
    youngs_modulus: float = typer.Option(1e7, "--youngs-modulus", min=1.0, help="Young's modulus of both spheres [Pa]"),
    dt: float = typer.Option(5e-5, "--dt", min=1e-9, help="DEM step = coupling interval [s]"),
    t_end: float = typer.Option(0.7, "--t-end", min=0.1, help="simulated time [s]"),
    sweep: bool = typer.Option(False, "--sweep", help="struck-sphere energy over modulus x step (Fig. 4-13)"),
    quick: bool = typer.Option(False, "--quick", help="with --sweep: a small subset"),
    as_json: bool = typer.Option(False, "--json", help="print the result as JSON"),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="folder for the JSON and the figures"),
) -> None:
    """Pendulum impact of section 4.4.2: a 1 m MBS pendulum from horizontal carries a DEM steel sphere
    (r = 0.125 m, 64.23 kg) into a resting equal sphere. The pendulum's m g L = 630.1 J must pass to
    the struck sphere (4.43 m/s). Exit code 1 when a check fails."""
    import json

    from dembody.studies import pendulum_impact as study

    machines = study.MACHINES if machine == "all" else (machine,)
    if any(m not in study.MACHINES for m in machines):
        fail(f"--machine = {machine!r} is unknown; allowed: {', '.join(study.MACHINES)}, all")
    if out is not None:
        output_folder(out)
    command = "dembody verify pendulum-impact " + " ".join(
        [f"--machine {machine}", f"--youngs-modulus {youngs_modulus:g}", f"--dt {dt:g}", f"--t-end {t_end:g}"]
        + (["--sweep"] if sweep else []) + (["--quick"] if quick else []))
    stamp = provenance(command)
    if sweep:
        from dembody.io.progress import print_compile_notice_if_cold

        print_compile_notice_if_cold()
        moduli = (1e5, 1e6, 5e6, 1e7, 1e9) if quick else (1e4, 1e5, 1e6, 5e6, 1e7, 1e8, 1e9, 1e10)
        steps = (1e-4, 5e-5) if quick else (1e-4, 5e-5, 1e-5)
        rows = study.sweep(moduli, steps, machine=machines[0],
                           progress=lambda r: typer.echo(f"  Y = {r['youngs_modulus']:.0e} Pa, dt = {r['dt']:.0e} s: "
                                                         f"struck energy {r['struck_energy']:.1f} J", err=True))
        e_pot = study.MASS * study.G * study.LENGTH
        for r in rows:
            r["within_1_percent"] = abs(r["struck_energy"] / e_pot - 1.0) < 0.01
        data = {"potential_energy": e_pot, "machine": machines[0], "rows": rows, "provenance": stamp}
        if out is not None:
            atomic_write_text(out / "pendulum_impact_sweep.json", json.dumps(data, indent=2) + "\n")
            study.plot_sweep(rows, e_pot, out / "pendulum_impact_sweep.png")
        typer.echo(json.dumps(data, indent=2) if as_json else "\n".join(
            f"Y = {r['youngs_modulus']:8.0e} Pa  dt = {r['dt']:7.0e} s  struck energy {r['struck_energy']:8.2f} J  "
            f"{'ok' if r['within_1_percent'] else 'off by more than 1 %'}" for r in rows))
        return
    results = []
    from dembody.io.progress import print_compile_notice_if_cold

    print_compile_notice_if_cold()
    for m in machines:
        typer.echo(f"  pendulum impact, {m} machine: {t_end:g} s at dt = {dt:g} s ...", err=True)
        try:
            results.append(study.run_impact(m, youngs_modulus=youngs_modulus, dt=dt, end=t_end))
        except (ValueError, RuntimeError) as err:
            fail(str(err))
    checks = study.impact_checks(results)
    data = {"results": [r.to_dict() for r in results], "checks": checks, "provenance": stamp}
    if out is not None:
        atomic_write_text(out / "pendulum_impact.json", json.dumps(data, indent=2) + "\n")
        study.plot_impact(results, out / "pendulum_impact.png")
    if as_json:
        echo_json(data)
    else:
        for r in results:
            typer.echo(f"{r.machine:8s} E_pot {r.potential_energy:.2f} J, kinetic before {r.kinetic_energy_before:.2f} J, "
                       f"after {r.kinetic_energy_after:.2f} J; struck sphere {r.struck_speed:.3f} m/s "
                       f"({r.struck_energy:.2f} J); pendulum after {r.pendulum_speed_after:.4f} m/s; "
                       f"impact at {r.impact_time:.3f} s")
        for name, ok in checks.items():
            typer.echo(f"  {'ok  ' if ok else 'FAIL'} {name}")
    if not all(checks.values()):
        raise typer.Exit(code=1)
