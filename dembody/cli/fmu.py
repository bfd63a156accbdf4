"""Command-line group `dembody fmu ...`: build the example FMUs, show an FMU's variables."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from dembody.cli.common import HELP_MARKUP, fail

app = typer.Typer(
    rich_markup_mode=HELP_MARKUP, help="FMUs: build the example FMUs from their C sources, inspect an FMU.", no_args_is_help=True)


@app.command()
def build(
    out: Path = typer.Option(Path("fmus"), "--out", "-o", help="output folder for the .fmu files"),
    model: Optional[list[str]] = typer.Option(None, "--model", "-m", help="build only these (pendulum, motor_rotor)"),
    cc: Optional[str] = typer.Option(None, "--cc", help="C compiler command (default: $CC or gcc)"),
    fmi: str = typer.Option("2", "--fmi", help="FMI version: 2 (<id>.fmu), 3 (<id>_fmi3.fmu) or both"),
) -> None:
    """Compile the example FMUs (FMI 2.0 or 3.0, model exchange + co-simulation) with gcc against FMPy's
    FMI headers: dembody_pendulum.fmu and dembody_motor_rotor.fmu (FMI 3.0: *_fmi3.fmu)."""
    from dembody.fmi.build import FmuBuildError, build_fmus

    versions = {"2": (2,), "3": (3,), "both": (2, 3)}.get(fmi)
    if versions is None:
        fail(f"--fmi = {fmi!r} is not known; allowed: 2, 3, both")
    try:
        for version in versions:
            built = build_fmus(out, models=model or None, cc=cc, fmi_version=version)
            for name, path in built.items():
                typer.echo(f"{name} (FMI {version}.0): {path}")
    except FmuBuildError as err:
        fail(str(err))


@app.command()
def info(fmu: Path = typer.Argument(..., help="an .fmu file")) -> None:
    """Interfaces and variables (name, causality, type, start, unit) of an FMU."""
    from dembody.fmi.machine import FmuError, _interfaces, open_model_description

    try:
        md = open_model_description(fmu)
    except FmuError as err:
        fail(str(err))
    typer.echo(f"{md.modelName} (FMI {md.fmiVersion}, {', '.join(_interfaces(md))}): {md.description or ''}")
    for v in md.modelVariables:
        start = "" if v.start is None else f" start={v.start}"
        unit = f" [{v.unit}]" if getattr(v, "unit", None) else ""
        typer.echo(f"  {v.name:<20} {v.causality:<10} {v.type:<8}{start}{unit}  {v.description or ''}")
