"""The `dembody` command line: a thin layer over the Python API."""

from __future__ import annotations

import typer

from dembody.elevator.cli import app as elevator_app

app = typer.Typer(help="dembody: coupled DEM and multibody simulation of bulk-handling machines.",
                  no_args_is_help=True, add_completion=False)
app.add_typer(elevator_app, name="elevator")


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
