"""The coupled discharge run at the head (issue 24), quick mode (F = 3, two buckets): every grain
ends in exactly one destination and the masses add up; the discharge starts on the head drum;
the CLI writes its files and refuses bad input."""

import json

import pytest
from typer.testing import CliRunner

from dembody.cli.main import app

runner = CliRunner()


def test_quick_discharge_accounts_for_every_grain(tmp_path):
    """4.22 m/s (Fr^2 = 8.86, centrifugal): the masses of the destinations add up to the grains
    packed in (to rounding), none left in flight or in a bucket at the end (the run goes on 0.3 s
    after the last bucket leaves the head), each bucket starts to empty on the drum (between
    entering it, -90 deg, and leaving it, +90 deg); result.json, discharge.png, case.yaml written."""
    result = runner.invoke(app, ["elevator", "discharge", "--quick", "--out", str(tmp_path / "d"), "--json", "--quiet"])
    assert result.exit_code == 0, result.output
    r = json.loads(result.stdout)
    assert r["mass_balance"]["relative_error"] < 1e-12
    d = r["destinations"]
    assert sum(v["count"] for v in d.values()) == r["grains"] > 100
    assert d["in flight"]["fraction"] + d["in bucket"]["fraction"] < 0.02
    assert d["chute"]["fraction"] > 0.2
    for b in r["buckets"]:
        assert -90.0 < b["start_angle_deg"] < 90.0 and b["released"] == b["grains"]
    assert r["pole_height"]["class"] == "centrifugal"
    released = sum(b["released"] for b in r["buckets"])
    assert sum(sum(a["destinations"].values()) for a in r["by_release_angle"]) == released
    for name in ("result.json", "discharge.png", "case.yaml", "command.txt"):
        assert (tmp_path / "d" / name).exists()


@pytest.mark.parametrize("fill_method", ["settled", "packed"])
def test_wheat_grains_leave_the_buckets_whole_and_every_one_is_accounted_for(fill_method):
    """WHEAT multisphere grains (F = 3: 20 mm long) in one bucket at fill 0.3, settled in a resting
    bucket first or packed on a lattice: the bucket gets its fill grade's mass (0.3 x 0.9 dm^3 x
    743 kg/m^3; settled: to one grain below, packed: to one lattice row of five grains); at the end
    every member has a destination (less than 2 % still in flight after the run-on), the masses add
    up exactly, and the members of each grain share one destination (the deletion regions decide per grain at its centre of mass)."""
    import numpy as np

    from dembody.elevator.discharge_run import QUICK, DischargeRun, spec_from

    run = DischargeRun(spec_from({**QUICK, "material": "wheat", "loaded_buckets": 1, "fill": 0.3,
                                  "flight_time_s": 0.5, "fill_method": fill_method}))
    grain = run.sim.state.clumps.mass[0]
    if fill_method == "settled":
        assert run.fill_target_kg - grain - 1e-12 < run.fill_placed_kg[0] <= run.fill_target_kg + 1e-12
    else:
        assert abs(run.fill_placed_kg[0] - run.fill_target_kg) < 5 * grain + 1e-12
    clump = {int(i): int(c) for i, c in zip(run.sim.particles.ids, run.sim.particles.clump)}
    run.run_to_end()
    r = run.result()
    assert r["mass_balance"]["relative_error"] < 1e-12
    assert r["destinations"]["in bucket"]["count"] == 0
    assert r["destinations"]["in flight"]["fraction"] < 0.02
    dest = run.finish_destinations()
    by_grain: dict[int, set] = {}
    for pid, c in clump.items():
        by_grain.setdefault(c, set()).add(dest[pid])
    assert all(len(v) == 1 for v in by_grain.values())
    assert np.isfinite(r["discharge_start_deg_mean"])


def test_settled_fill_rests_inside_the_bucket_and_nothing_spills_on_the_way_up():
    """The settled fill (PVC, F = 3, fill 0.9, one bucket): rained into a resting bucket, at rest
    (every kept parcel slower than 0.05 m/s), the fill grade's mass to one largest parcel below, its
    top below the rim; copied into the moving bucket, nothing leaves it before the head drum, and the
    masses add up."""
    import math

    from dembody.elevator.discharge_run import QUICK, SETTLED_SPEED, DischargeRun, spec_from

    run = DischargeRun(spec_from({**QUICK, "loaded_buckets": 1, "fill": 0.9}))
    fill = run.settled_fill
    rho = run.sim.materials.materials[run.sim.materials.index("pvc")].density
    largest = rho * math.pi / 6 * run.spec.grain_diameters()[1] ** 3
    assert run.fill_target_kg - largest < run.fill_placed_kg[0] <= run.fill_target_kg
    assert fill["max_speed_m_per_s"] < SETTLED_SPEED
    k = run.buckets[0]
    rim = run.head.bucket_outlines(run.machine, [k])[0][:, 1].max() - run.machine.body_state_arrays()[0][k][2]
    assert fill["heap_top_m"] < rim
    run.run_to_end()
    r = run.result()
    assert r["buckets"][0]["spilled_before_head"] == 0
    assert r["mass_balance"]["relative_error"] < 1e-12


@pytest.mark.parametrize("args, words", [
    (["--fill", "0"], ["fill", "0", "greater than 0"]),
    (["--fill", "1.2"], ["fill", "1.2", "less than or equal to 1"]),
    (["--stiffness", "-5"], ["stiffness_n_m_per_rad", "-5"]),
    (["--material", "rice"], ["material", "rice", "'pvc' or 'wheat'"]),
])
def test_bad_discharge_input_is_refused_before_any_run(tmp_path, args, words):
    result = runner.invoke(app, ["elevator", "discharge", "--out", str(tmp_path / "d"), *args])
    assert result.exit_code != 0
    for w in words:
        assert w in result.output, result.output
    assert not (tmp_path / "d" / "result.json").exists()


@pytest.mark.parametrize("head, words", [
    ({"wall_clearance_m": -0.02}, ["head.wall_clearance_m = -0.02", "lip", "inside the bucket path", "> 0"]),
    ({"roof_m": 0.1}, ["discharge.head", "roof_m", "not known", "lip_drop_m"]),
    ({"chute_angle_deg": 85}, ["head.chute_angle_deg = 85", "10 < value <= 80"]),
])
def test_bad_head_in_a_case_file_is_refused_before_any_run(tmp_path, head, words):
    """The case-file form (`--case`, a 'discharge:' section): a chute lip inside the bucket path,
    an unknown head field, a chute angle out of range: clear errors, nothing written."""
    import yaml

    case = tmp_path / "discharge.yaml"
    case.write_text(yaml.safe_dump({"discharge": {"speed_m_per_s": 2.0, "head": head}}))
    result = runner.invoke(app, ["elevator", "discharge", "--case", str(case), "--out", str(tmp_path / "d")])
    assert result.exit_code != 0
    for w in words:
        assert w in result.output, result.output
    assert not (tmp_path / "d" / "result.json").exists()


def test_single_sphere_sits_at_the_bottom_of_its_bucket():
    """`single_sphere`: one sphere of the largest parcel size per loaded bucket, inside the bucket's
    outline with 1 mm clearance, at the lowest such place, moving with the bucket."""
    import numpy as np

    from dembody.elevator.boot import outside_convex
    from dembody.elevator.discharge_run import DischargeRun, spec_from

    run = DischargeRun(spec_from({"coarse_grain": 3.0, "loaded_buckets": 2, "single_sphere": True}))
    p = run.sim.particles
    assert p.count == 2
    for row, (k, poly) in enumerate(zip(run.buckets, run.head.bucket_outlines(run.machine, run.buckets))):
        xz = p.position[row, [0, 2]][None]
        assert not outside_convex(xz, poly, np.array([-p.radius[row]]))[0]
        assert xz[0, 1] < poly[:, 1].min() + p.radius[row] + 0.01
        assert np.allclose(p.velocity[row], run.machine.body_state_arrays()[2][k])


def test_case_file_runs_and_typed_options_override_it(tmp_path):
    """`--case` with a 'discharge:' section (one smooth single sphere, F = 3, an open head, speed
    2 m/s), `--speed 4.22` typed on the line: the run takes the file's fields and the typed speed,
    and stores them in result.json."""
    import yaml

    case = tmp_path / "discharge.yaml"
    case.write_text(yaml.safe_dump({"name": "one sphere", "discharge": {
        "speed_m_per_s": 2.0, "coarse_grain": 3.0, "loaded_buckets": 1, "single_sphere": True, "smooth": True,
        "housing": False, "flight_time_s": 0.2}}))
    result = runner.invoke(app, ["elevator", "discharge", "--case", str(case), "--speed", "4.22", "--quiet", "--json",
                                 "--out", str(tmp_path / "d")])
    assert result.exit_code == 0, result.output
    spec = json.loads(result.stdout)["spec"]
    assert spec["speed_m_per_s"] == 4.22 and spec["single_sphere"] and not spec["housing"]
    assert spec["flight_time_s"] == 0.2 and spec["loaded_buckets"] == 1
    assert json.loads((tmp_path / "d" / "result.json").read_text())["spec"] == spec
