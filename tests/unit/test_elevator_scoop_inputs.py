"""Bad input to the scooping study is refused before any simulation runs, naming the field, the
value and what is allowed (issue 18); the Table 5-2 cases and the time step follow their rules."""

import pytest
from typer.testing import CliRunner

from dembody.cli.main import app
from dembody.elevator import scoop as sc

runner = CliRunner()


@pytest.mark.parametrize("args, words", [
    (["--speed", "0"], ["speed_m_per_s", "0", "greater than 0"]),
    (["--speed", "-1"], ["speed_m_per_s", "-1"]),
    (["--feed", "sideways"], ["feed", "sideways", "return", "loaded"]),
    (["--cohesion", "some"], ["cohesion", "some", "none", "high"]),
    (["--coarse-grain", "5"], ["coarse_grain", "5", "4"]),
    (["--boot", "oval"], ["boot_shape", "oval", "circle", "clothoid-II"]),
    (["--boot", "clothoid", "--tau", "95"], ["tau_deg", "95", "0 < tau_deg <= 90"]),
    (["--boot", "clothoid-I", "--tau", "45"], ["tau_deg", "45", "clothoid-I"]),
    (["--sweep-tau", "30,120"], ["tau = 120", "0 < tau <= 90"]),
    (["--sweep-tau", "30,abc"], ["--sweep-tau", "abc", "comma separated"]),
])
def test_bad_options_end_with_a_clear_error(tmp_path, args, words):
    result = runner.invoke(app, ["elevator", "scoop", "--out", str(tmp_path / "o"), *args])
    assert result.exit_code == 2, result.output
    text = result.output
    for w in words:
        assert w in text, text
    assert not (tmp_path / "o" / "checkpoint.npz").exists()


def test_a_chute_into_the_bucket_path_is_refused():
    spec = sc.ScoopSpec(boot={"chute_lip_protrusion_m": 0.12})
    with pytest.raises(ValueError, match="chute_lip_protrusion_m.*0.12"):
        sc.check_spec(spec)


def test_an_unknown_boot_dimension_is_named():
    with pytest.raises(ValueError, match="scoop.boot: chute_colour is not a boot dimension"):
        sc.check_spec(sc.ScoopSpec(boot={"chute_colour": 1.0}))


def test_a_feed_above_the_bucket_capacity_warns_with_the_numbers():
    """0.53 m/s carries at most 0.53 / 0.138 * 0.9033 dm^3 * 675 kg/m^3 = 2.34 kg/s."""
    with pytest.warns(RuntimeWarning, match=r"5 kg/s is above what the buckets can carry at 0.53 m/s: 2.342 kg/s"):
        sc.check_spec(sc.ScoopSpec(speed_m_per_s=0.53, mass_flow_kg_per_s=5.0))


def test_a_case_file_with_an_unknown_key_is_refused(tmp_path):
    path = tmp_path / "scoop.yaml"
    path.write_text("scoop:\n  speed_m_per_s: 4.22\n  colour: red\n")
    result = runner.invoke(app, ["elevator", "scoop", "--case", str(path), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    assert "colour" in result.output


def test_table_5_2_has_sixteen_cases_with_its_mass_flows():
    specs = sc.table_5_2_specs(sc.ScoopSpec())
    assert len(specs) == 16 and len({s.label() for s in specs}) == 16
    flows = {(s.speed_m_per_s, s.mass_flow()) for s in specs}
    assert flows == {(0.53, 1.15), (1.19, 2.59), (2.12, 4.6), (4.22, 9.15)}


def test_the_default_time_step_grows_with_the_parcel_size():
    """Rayleigh time, contact time and the sticking limit all scale with the grain size at a fixed
    impact speed (Hertz), so the suggested step doubles from F = 1 to F = 2 (to its two digits)."""
    dt1 = sc.default_time_step(sc.ScoopSpec(coarse_grain=1.0))
    dt2 = sc.default_time_step(sc.ScoopSpec(coarse_grain=2.0))
    assert dt2 / dt1 == pytest.approx(2.0, rel=0.06)
    assert dt1 <= 2.5e-5   # below the step at which the 3.5-4.5 mm hopper bed would not come to rest


def test_the_example_case_file_is_the_documented_run():
    """cases/elevator/scoop_v4.22_return_none.yaml reads as the command it documents."""
    from pathlib import Path
    path = Path(__file__).resolve().parents[2] / "cases" / "elevator" / "scoop_v4.22_return_none.yaml"
    spec = sc.spec_from(sc.load_scoop_case(path))
    assert spec == sc.ScoopSpec(speed_m_per_s=4.22, feed="return", cohesion="none", mass_flow_kg_per_s=9.15,
                                coarse_grain=2.0, end_time_s=6.0, until_steady=True)


def test_the_wss_file_goes_into_the_design_command(tmp_path):
    """A run's wss.json is a `dembody.elevator.simulated` file that `elevator design --simulated-wss`
    reads: W_SS,mean = mean(W_S) / mean(m0), the speed and feed of the run."""
    from types import SimpleNamespace

    from dembody.elevator.simulated import load_simulated_wss
    result = SimpleNamespace(
        label="v4.22_return_none", spec={"speed_m_per_s": 4.22, "feed": "return", "cohesion": "none"},
        coarse_grain={"factor": 2.0}, simulated_time_s=3.0,
        scooping={"buckets": [{}], "steady_state": {"steady": True}, "wss_mean_of_means_j_per_kg": 51.96,
                  "work_mean_j": 18.19, "carried_mass_mean_kg": 0.35, "fill_grade_mean": 0.57,
                  "mean_over": "last 10 buckets"})
    path = sc.write_wss_file(result, tmp_path / "wss.json")
    wss = load_simulated_wss(path)
    assert wss.specific_scooping_work_J_per_kg == 51.96 and wss.belt_speed_m_per_s == 4.22
    assert wss.feed == "return" and wss.metadata["steady"] is True
    result.scooping["buckets"] = []
    assert sc.write_wss_file(result, tmp_path / "none.json") is None


def _run_with_passes(masses, works, spec):
    """A ScoopRun shell holding finished passes (no simulation), for the steady-state rule."""
    from types import SimpleNamespace

    from dembody.elevator.bucket_belt import BucketBeltParams
    run = object.__new__(sc.ScoopRun)
    run.spec = spec
    run.machine = SimpleNamespace(params=BucketBeltParams())
    run.finished = [SimpleNamespace(work_j=w, carried_mass_kg=m) for w, m in zip(works, masses)]
    return run


def test_an_early_plateau_of_empty_buckets_is_not_steady():
    """20 passes of W_S = 3 J and m0 = 0.067 kg are flat, but at 4.22 m/s they carry 2.05 kg/s of the
    9.15 kg/s fed: the boot is filling, so not steady; at m0 = 0.295 kg (9.02 kg/s, 1.4 % short) it is."""
    spec = sc.ScoopSpec()
    early = _run_with_passes([0.067] * 20, [3.0] * 20, spec).steady()
    assert not early.steady and "2.05 of 9.15 kg/s" in early.criterion
    late = _run_with_passes([0.295] * 20, [17.0] * 20, spec).steady()
    assert late.steady
    no_feed = _run_with_passes([0.067] * 20, [3.0] * 20, sc.ScoopSpec(mass_flow_kg_per_s=0.0)).steady()
    assert no_feed.steady


def test_options_typed_on_the_line_override_the_case_file(tmp_path, monkeypatch):
    """A case file says loaded feed at 2.12 m/s; `--feed return` typed on the line wins, the speed
    not typed stays the file's (even though the option's default is another value)."""
    path = tmp_path / "scoop.yaml"
    path.write_text("scoop:\n  speed_m_per_s: 2.12\n  feed: loaded\n")
    seen = {}

    def fake_check(spec):
        seen["spec"] = spec
        raise ValueError("stop here")
    monkeypatch.setattr(sc, "check_spec", fake_check)
    result = runner.invoke(app, ["elevator", "scoop", "--case", str(path), "--feed", "return",
                                 "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and "stop here" in result.output
    assert seen["spec"].feed == "return" and seen["spec"].speed_m_per_s == 2.12


def test_scoop_table_sets_stored_results_beside_table_5_3(tmp_path):
    """`dembody elevator scoop-table` on the two stored cohesionless 4.22 m/s results: each ratio is
    ours over the dissertation's, F_H / eta is the mean lifting resistance over the mean fill grade,
    the m0 order is return > loaded in both; the files are written; a folder without a result is named."""
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "docs" / "results" / "scoop"
    folders = [str(root / "v4.22_return_none"), str(root / "v4.22_loaded_none")]
    result = runner.invoke(app, ["elevator", "scoop-table", *folders, "--out", str(tmp_path / "t"), "--json"])
    assert result.exit_code == 0, result.output
    comparison = json.loads(result.stdout)
    for row, folder in zip(comparison["rows"], folders):
        stored = json.loads((Path(folder) / "result.json").read_text())
        sc = stored["scooping"]
        assert row["ratio"]["carried_mass_kg"] == sc["carried_mass_mean_kg"] / row["dissertation"]["carried_mass_kg"]
        assert row["fh_over_eta_n"] == sc["lifting_resistance_mean_n"] / sc["fill_grade_mean"]
    assert comparison["order"]["carried_mass_kg"]["dembody"] == ["v4.22_return_none", "v4.22_loaded_none"]
    assert comparison["order"]["carried_mass_kg"]["same"]
    assert (tmp_path / "t" / "table_5_3.md").read_text().startswith("| case |")
    bad = runner.invoke(app, ["elevator", "scoop-table", str(tmp_path)])
    assert bad.exit_code != 0 and "no result.json" in bad.output
