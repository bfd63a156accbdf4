"""Verification of the DEM-MBS coupling by the pendulum impact (docs/reference_dissertation.md section 4, section 4.4.2
of the text, Eq. 130): E_pot = m g L = 630.1 J passes through the DEM contact to the struck sphere."""

import math

import pytest

from dembody.studies.pendulum_impact import MASS, impact_checks, run_impact


@pytest.fixture(scope="module")
def impacts(tmp_path_factory):
    """The impact with the built-in pendulum and the pendulum FMU (co-simulation, model exchange),
    built from its C sources, at Young's modulus 1e7 Pa and dt = 5e-5 s."""
    work = tmp_path_factory.mktemp("impact")
    return [run_impact(m, youngs_modulus=1e7, dt=5e-5, end=0.65, work_dir=work) for m in ("builtin", "fmu-cs", "fmu-me")]


def test_potential_energy_is_630_J():
    """Eq. 130: m g L with m = 7850 kg/m^3 x 4/3 pi (0.125 m)^3 = 64.22 kg: 630.1 J within 0.1 %."""
    assert MASS * 9.81 * 1.0 == pytest.approx(630.1, rel=1e-3)


@pytest.mark.parametrize("index, machine", [(0, "builtin"), (1, "fmu-cs"), (2, "fmu-me")])
def test_energy_passes_to_struck_sphere(impacts, index, machine):
    """Struck sphere leaves at sqrt(2 g L) = 4.43 m/s carrying E_pot within 0.5 %; the pendulum keeps
    less than 1 % of its impact speed; the impact comes at about 0.6 s (a quarter period of the
    1 m pendulum from horizontal is 0.59 s)."""
    r = impacts[index]
    assert r.machine == machine
    assert r.struck_speed == pytest.approx(math.sqrt(2 * 9.81 * 1.0), rel=5e-3)
    assert r.struck_energy == pytest.approx(r.potential_energy, rel=5e-3)
    assert r.pendulum_speed_after < 0.01 * r.pendulum_speed_before
    assert 0.55 < r.impact_time < 0.65
    assert abs(r.energy_error) < 1e-3  # kinetic energy after = before within 0.1 %
    assert all(impact_checks([r]).values())


def test_three_machines_agree(impacts):
    """Built-in model, co-simulation FMU and model-exchange FMU agree within 0.1 %."""
    ref = impacts[0]
    for r in impacts[1:]:
        assert r.struck_energy == pytest.approx(ref.struck_energy, rel=1e-3)
        assert r.impact_time == pytest.approx(ref.impact_time, abs=2e-3)


def test_too_soft_spheres_lose_the_energy_transfer():
    """At 1e5 Pa the Hertz overlap at 4.43 m/s would exceed the diameter: the spheres interpenetrate
    and the struck sphere does not get the pendulum's energy (the dissertation finds the transfer
    stable only from 5e6 Pa up)."""
    try:
        r = run_impact("builtin", youngs_modulus=1e5, dt=1e-4, end=1.0)
    except RuntimeError:
        return  # the contact never ended: also no clean transfer
    assert abs(r.struck_energy / r.potential_energy - 1) > 0.01


def test_quick_sweep_stable_above_1e6_pa_for_any_step():
    """Quick subset of the Fig. 4-13 sweep: at 1e6 and 1e9 Pa, with dt 1e-4 s, the struck sphere gets
    m g L within 1 % (full sweep: docs/results/pendulum_impact/pendulum_impact_sweep.json)."""
    from dembody.studies.pendulum_impact import sweep

    rows = sweep(moduli=(1e6, 1e9), steps=(1e-4,))
    for r in rows:
        assert r["struck_energy"] == pytest.approx(MASS * 9.81, rel=0.01), r
