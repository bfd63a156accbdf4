"""`--help` of every command and group shows its units, no `<bool>` metavar; `dembody --version`."""

from __future__ import annotations

import re

import typer
from typer.testing import CliRunner

from dembody._version import __version__
from dembody.cli import app

UNIT = re.compile(r"\[[^\]\s][^\]]*\]")   # "[m]", "[kg/m^3]", "[N m/rad]"


def _commands(command, path: tuple[str, ...] = ()):
    """(path, command) of `command` and everything below it (typer's vendored click: duck-typed)."""
    yield path, command
    if hasattr(command, "commands"):
        for name, sub in command.commands.items():
            yield from _commands(sub, path + (name,))


def _flat(text: str) -> str:
    return " ".join(text.split())


def _all_commands():
    return list(_commands(typer.main.get_command(app)))


def test_the_walk_covers_the_groups_and_their_commands():
    paths = {p for p, _ in _all_commands()}
    for expected in [(), ("run",), ("elevator",), ("elevator", "kinematics"), ("elevator", "belt"),
                     ("calibrate", "aor"), ("verify", "pendulum"), ("fmu", "build"), ("bucket",), ("rig",)]:
        assert expected in paths


def test_every_help_shows_its_units_and_no_bool_metavar():
    runner = CliRunner()
    checked_units = 0
    for path, command in _all_commands():
        result = runner.invoke(app, [*path, "--help"], terminal_width=100)
        assert result.exit_code == 0, (path, result.output)
        rendered = _flat(result.output)
        assert "<bool>" not in rendered, (path, result.output)
        sources = [command.help or ""] + [p.help or "" for p in command.params if p.param_type_name == "option"]
        for text in sources:
            for unit in UNIT.findall(text):
                if unit.startswith("[default"):
                    continue
                assert _flat(unit) in rendered, (path, unit, result.output)
                checked_units += 1
    assert checked_units >= 30  # the walk really saw the bracketed units ([m], [s], [deg], [kg/m^3], ...)


def test_units_that_rich_markup_used_to_swallow_are_printed():
    out = _flat(CliRunner().invoke(app, ["bucket", "--help"], terminal_width=100).output)
    for unit in ("[m]", "[deg]", "[kg/m^3]"):
        assert unit in out
    out = _flat(CliRunner().invoke(app, ["run", "--help"], terminal_width=100).output)
    assert "Stop at this time [s]" in out


def test_version_option_prints_the_package_version():
    result = CliRunner().invoke(app, ["--version"])
    assert result.exit_code == 0
    assert result.output.strip() == f"dembody {__version__}"
    assert re.fullmatch(r"dembody \d+\.\d+\.\d+\S*", result.output.strip())
