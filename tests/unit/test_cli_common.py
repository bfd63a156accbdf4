"""The helpers the command groups share (dembody/cli/common.py)."""

import json

import pytest
import typer
from typer.testing import CliRunner

from dembody.cli import app
from dembody.cli.common import command_line, fail, provenance

runner = CliRunner()


def test_fail_prints_error_and_exits_with_code_2(capsys):
    with pytest.raises(typer.Exit) as exc:
        fail("--speed = -1 is not allowed")
    assert exc.value.exit_code == 2
    assert capsys.readouterr().err == "error: --speed = -1 is not allowed\n"


def test_unusable_output_folder_is_an_error_naming_it(tmp_path):
    """An --out that is a file ends the command with exit code 2 and the folder's name, no traceback."""
    blocker = tmp_path / "taken"
    blocker.write_text("a file, not a folder")
    res = runner.invoke(app, ["elevator", "kinematics", "--speed", "2", "--out", str(blocker / "sub")])
    assert res.exit_code == 2
    assert "error: output folder" in res.stderr and str(blocker / "sub") in res.stderr


def test_provenance_stamp_holds_command_and_commit(monkeypatch):
    monkeypatch.setattr("sys.argv", ["dembody", "calibrate", "aor", "--out", "a b"])
    assert command_line() == "dembody calibrate aor --out 'a b'"
    stamp = provenance(command_line(), version=True)
    assert list(stamp) == ["command", "commit", "dembody_version"]
    assert stamp["command"] == "dembody calibrate aor --out 'a b'"
    assert stamp["commit"] is None or isinstance(stamp["commit"], str)
    json.dumps(stamp)
