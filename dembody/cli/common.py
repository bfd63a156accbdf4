"""What the command groups share: the error exit, warnings on stderr, the command line and provenance
stamp, output-folder preparation and JSON printing."""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path
from typing import NoReturn

import typer

from dembody.io.provenance import git_commit

__all__ = ["HELP_MARKUP", "fail", "warn_to_stderr", "command_line", "git_commit", "provenance", "output_folder", "echo_json"]

#: Help formatting of every Typer app: click's plain formatter. Rich markup would swallow the units in
#: brackets ("[m]", "[kg/m^3]") and show a "<bool>" type on every flag; the plain formatter prints both
#: as written (units in brackets, flags without a metavar).
HELP_MARKUP = None

ERROR_EXIT_CODE = 2  # bad input or an unusable output folder; 1 is kept for "a check failed"


def fail(message: str) -> NoReturn:
    """Print `error: message` on stderr and leave with exit code 2."""
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code=ERROR_EXIT_CODE)


def warn_to_stderr(message, category, filename, lineno, file=None, line=None) -> None:
    """`warnings.showwarning` replacement: one `warning: ...` line on stderr, no source line."""
    print(f"warning: {message}", file=sys.stderr)


def command_line() -> str:
    """The running `dembody ...` command as typed (shell-quoted), for result files."""
    return "dembody " + " ".join(shlex.quote(a) for a in sys.argv[1:])


def provenance(command: str, version: bool = False) -> dict:
    """{"command", "commit"} (and "dembody_version" if `version`) for a result file."""
    stamp = {"command": command, "commit": git_commit()}
    if version:
        from dembody import __version__

        stamp["dembody_version"] = __version__
    return stamp


def output_folder(path: Path) -> Path:
    """Create `path` (with parents) and check it is writable; an unusable folder ends the command
    through `fail` with the folder and the reason."""
    from dembody.io.files import OutputError, ensure_writable_folder

    try:
        return ensure_writable_folder(path)
    except OutputError as err:
        fail(str(err))


def echo_json(data, indent: int = 2) -> None:
    """Print `data` as JSON on stdout."""
    typer.echo(json.dumps(data, indent=indent))
