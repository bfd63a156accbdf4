"""Machine sections of a case (dembody.io.machine_spec) and the `dembody verify pendulum` command."""

from __future__ import annotations

import json

import pytest
import typer
from typer.testing import CliRunner

from dembody.cli.verify import app as verify_app
from dembody.io.build import build_machine
from dembody.io.machine_spec import MachineSpecError, parse_machine
from dembody.mbs import MachineMotorRotor, MachinePendulum
from dembody.mbs.integrators import IntegratorRK45


def test_machine_sections_build_the_models():
    p = build_machine(parse_machine({"type": "pendulum", "length": 2.0, "mass": 64.23,
                                     "integrator": {"method": "rk45", "rtol": 1e-8}}))
    assert isinstance(p, MachinePendulum) and p.length == 2.0 and p.mass == 64.23
    assert isinstance(p.integrator, IntegratorRK45) and p.integrator.rtol == 1e-8
    m = build_machine({"type": "motor_rotor", "ratio": 4.48, "ramp": {"f_end": 25.0, "ramp_time": 0.5}})
    assert isinstance(m, MachineMotorRotor) and m.ratio == 4.48 and m.ramp(1.0) == 25.0
    m.initialize(0.0)
    m.step(0.0, 0.1)
    assert m.signals()["rotor_speed_rad_per_s"] > 0


@pytest.mark.parametrize("data, message", [
    ({"type": "pendulm"}, "unknown machine type; allowed: pendulum, motor_rotor, fmu"),
    ({"length": 1.0}, "missing 'type'"),
    ({"type": "pendulum", "lenght": 1.0}, "machine.lenght = 1.0: unknown field"),
    ({"type": "pendulum", "length": -1.0}, "machine.length = -1.0"),
    ({"type": "pendulum", "integrator": {"method": "rk4", "rtol": 1e-6}}, "fixed-step: give 'step'"),
    ({"type": "pendulum", "integrator": {"method": "ode45"}}, "machine.integrator.method"),
    ({"type": "fmu", "fmu": "x.fmu", "variables": {"bodies": {"b": {"inputs": {"force_w": "f"}}}}},
     "machine.variables.bodies.b.inputs.force_w"),
    ({"type": "fmu", "fmu": "x.fmu", "integrator": {"method": "rk4"},
      "variables": {"bodies": {"b": {}}}}, "co-simulation FMU integrates itself"),
])
def test_bad_machine_sections_name_the_field(data, message):
    with pytest.raises(MachineSpecError) as err:
        parse_machine(data)
    assert message in str(err.value)


def cli():
    root = typer.Typer()
    root.add_typer(verify_app, name="verify")  # as dembody/cli/main.py registers it

    @root.command()
    def version() -> None:  # a second command keeps `verify` a sub-command
        pass

    return root


def test_verify_pendulum_cli_json_and_files(tmp_path):
    """`dembody verify pendulum --json --out DIR` (section 3.1.4, shortened to 5 s): JSON with the checks,
    pendulum.json and pendulum.png written, exit code 0."""
    r = CliRunner().invoke(cli(), ["verify", "pendulum", "--t-end", "5", "--json", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["checks"]["passed"] is True
    assert d["runs"][0]["final_relative_energy_change"] > 0.0
    assert d["runs"][1]["max_abs_relative_energy_change"] < 1e-3
    assert json.loads((tmp_path / "pendulum.json").read_text())["t_end"] == 5.0
    assert (tmp_path / "pendulum.png").stat().st_size > 10_000


def test_verify_pendulum_cli_fails_when_a_check_fails():
    """With MATLAB ode45's default tolerances (rtol 1e-3, atol 1e-6) the energy drifts by about 2 % over
    20 s, so the 0.1 % check fails: exit code 1 and FAILED."""
    r = CliRunner().invoke(cli(), ["verify", "pendulum", "--rtol", "1e-3", "--atol", "1e-6"])
    assert r.exit_code == 1, r.output
    assert "FAILED" in r.stdout


def test_verify_pendulum_cli_bad_option():
    r = CliRunner().invoke(cli(), ["verify", "pendulum", "--adaptive", "euler"])
    assert r.exit_code == 2
    assert "allowed: rk45, rk23, bdf" in r.output
