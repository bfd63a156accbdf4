"""The `dembody` command line: a thin layer over the Python API. The root app gathers the groups."""

from __future__ import annotations

import typer

from dembody.cli.bucket import bucket_command
from dembody.cli.calibrate import app as calibrate_app
from dembody.cli.common import HELP_MARKUP
from dembody.cli.elevator import app as elevator_app
from dembody.cli.fmu import app as fmu_app
from dembody.cli.rig import rig_command
from dembody.cli.run import check, plot, run
from dembody.cli.verify import app as verify_app

app = typer.Typer(
    rich_markup_mode=HELP_MARKUP, help="dembody: coupled DEM and multibody simulation of bulk-handling machines.",
                  no_args_is_help=True, add_completion=False)
# Registration order is the order of `dembody --help` (commands first, then groups).
app.add_typer(elevator_app, name="elevator")
app.add_typer(verify_app, name="verify")
app.add_typer(fmu_app, name="fmu")
app.command("bucket")(bucket_command)
app.command("rig")(rig_command)
app.add_typer(calibrate_app, name="calibrate")
app.command()(run)
app.command()(check)
app.command()(plot)


def _print_version(value: bool) -> None:
    """`--version`: print `dembody X.Y.Z` and stop."""
    if value:
        from dembody._version import __version__

        typer.echo(f"dembody {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", is_eager=True, callback=_print_version,
                                       help="Print `dembody X.Y.Z` and exit.")) -> None:
    """dembody: coupled DEM and multibody simulation of bulk-handling machines."""


@app.command()
def version() -> None:
    """Print the dembody version."""
    from dembody import __version__
    typer.echo(__version__)


def main() -> None:
    """Console-script entry point."""
    app()


if __name__ == "__main__":
    main()
