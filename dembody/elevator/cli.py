"""Command-line group `dembody elevator ...`."""

import typer

app = typer.Typer(help="Bucket-elevator tools.", no_args_is_help=True)
