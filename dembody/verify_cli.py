"""Command-line group `dembody verify ...`: verification studies of the machine side."""

from __future__ import annotations

import shlex
import subprocess
from pathlib import Path
from typing import Optional

import typer

app = typer.Typer(help="Verification studies (closed-form checks of the machine models).", no_args_is_help=True)


@app.callback()
def _group() -> None:
    """Verification studies of the machine side (a group even with one command)."""


def _fail(msg: str) -> None:
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(code=2)


def _commit() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             cwd=Path(__file__).resolve().parent, timeout=5)
        return out.stdout.strip() or None if out.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        return None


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
        _fail(str(err))
        return
    command = (f"dembody verify pendulum --t-end {t_end:g} --euler-step {euler_step:g} --adaptive {adaptive} "
               f"--rtol {rtol:g} --atol {atol:g}")
    if out is not None:
        command += f" --out {shlex.quote(str(out))}"
    from dembody import __version__

    result.provenance = {"command": command, "commit": _commit(), "dembody_version": __version__}
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "pendulum.json").write_text(result.to_json() + "\n", encoding="utf-8")
        result.plot(out / "pendulum.png")
        typer.echo(f"wrote {out / 'pendulum.json'} and {out / 'pendulum.png'}", err=True)
    if plot is not None:
        result.plot(plot)
        typer.echo(f"figure written to {plot}", err=True)
    typer.echo(result.to_json() if as_json else result.to_text())
    if not result.passed:
        raise typer.Exit(code=1)
