"""The coupled boot run of issue 18 (dembody/elevator/scoop.py), small and coarse: parcels of
F = 3 (7.5-18 mm), a loose bed packed into the boot at t = 0, fractions of a second.

What is checked against what:
- a bucket digging through a resting bed meets resistance: F_S = -F_B . v/|v| (Eq. 134) > 0 on
  the drum's bottom (s = -0.15 ... 0.25 m), and more bed gives more work there (a bucket that
  passes over an almost empty floor meets almost nothing);
- mass: initial bed + fed = resting + carried out + removed elsewhere (an exact balance of the
  engine's own counts: nothing may vanish), and the feed keeps up with its mass flow;
- a run stopped at a checkpoint and resumed continues bit for bit.
"""

import numpy as np
import pytest

from dembody.elevator import scooping
from dembody.elevator.scoop import ScoopRun, ScoopSpec

DIG = (-0.15, 0.25)    # s range on the drum's bottom where the buckets cut through the bed [m]


def _dig_work(run: ScoopRun) -> tuple[float, float]:
    """(largest work [J] over DIG of an open pass that covers DIG, that pass's mean F_S there [N])."""
    best = (-np.inf, 0.0)
    for s, f_s in run.open_pass_resistance().values():
        if s.min() <= DIG[0] and s.max() >= DIG[1]:
            w = scooping.scooping_work(s, f_s, DIG)
            inside = (s >= DIG[0]) & (s <= DIG[1])
            best = max(best, (w, float(f_s[inside].mean())))
    return best


def _bed_run(bed_kg: float, seconds: float = 0.42, bucket_mesh: str = "coarse") -> ScoopRun:
    run = ScoopRun(ScoopSpec(coarse_grain=3.0, speed_m_per_s=2.12, mass_flow_kg_per_s=0.0, initial_bed_kg=bed_kg,
                             end_time_s=1.0, bucket_mesh=bucket_mesh))
    run.advance(seconds)
    return run


@pytest.fixture(scope="module")
def beds():
    return {kg: _bed_run(kg) for kg in (2.0, 8.0)}


def test_a_bucket_digging_through_a_resting_bed_meets_resistance(beds):
    """8 kg of loose PVC parcels (settled some 90 mm deep at the drum's bottom): the bucket that cuts
    through it pushes against the bulk, mean F_S > 0.2 N over the dig (the bucket's own weight is
    carried by the belt, so F_S is the bulk's alone; an empty bucket sees 0)."""
    work, mean_f = _dig_work(beds[8.0])
    assert np.isfinite(work)
    assert mean_f > 0.2
    assert work > 0.0


def test_more_bed_means_more_scooping_work(beds):
    """The same bucket path through 8 kg against 2 kg of bed: at least twice the work over the dig
    (measured over seeds 1-3: 0.50-0.66 J through 8 kg, 0 J over 2 kg, which lies below the path)."""
    w_low, _ = _dig_work(beds[2.0])
    w_high, _ = _dig_work(beds[8.0])
    assert w_high > 2.0 * max(w_low, 0.0) + 0.05


#: Seed-to-seed scatter of the dig work on the 8 kg bed, measured here over seeds 1-3: 512-triangle
#: bucket 0.659, 0.513, 0.497 J (mean 0.556, standard deviation 0.089 J); 2,372-triangle bucket
#: 0.530, 0.814, 0.435 J (mean 0.593, standard deviation 0.197 J): the means agree (0.037 J apart,
#: 0.125 J standard error). Pooled standard deviation of one run:
DIG_WORK_SCATTER_J = 0.153


def test_the_fine_and_the_coarse_bucket_mesh_scoop_alike(beds):
    """The 2,372-triangle bucket against the 512-triangle one on the same bed (seed 1): the dig work
    agrees within three standard deviations of the difference of two single runs,
    3 sqrt(2) x 0.153 J = 0.65 J. One run each cannot tell more (the seed scatter is 16-33 % of the
    mean); the three-seed means above agree within 7 %. What this guards: the fine mesh runs (its
    contact storage grows) and meets the bulk as the coarse one does, not twice or not at all."""
    w_coarse, _ = _dig_work(beds[8.0])
    w_fine, _ = _dig_work(_bed_run(8.0, bucket_mesh="fine"))
    assert np.isfinite(w_fine) and w_fine > 0.0
    assert abs(w_fine - w_coarse) < 3.0 * np.sqrt(2.0) * DIG_WORK_SCATTER_J


@pytest.mark.parametrize("kg", [2.0, 8.0])
def test_the_bed_run_keeps_its_mass(beds, kg):
    """No feed: the initial bed = resting + carried out + removed elsewhere, to rounding."""
    m = beds[kg].masses()
    assert m["fed_kg"] == pytest.approx(kg, rel=2e-3)
    balance = scooping.mass_balance(m["fed_kg"], m["resting_kg"], m["carried_out_kg"], m["removed_elsewhere_kg"])
    assert balance["relative_error"] < 1e-12


def _fingerprint(run: ScoopRun) -> tuple:
    p = run.sim.particles
    order = np.argsort(p.ids)
    return (p.position[order].tobytes(), p.velocity[order].tobytes(), run.machine.theta.tobytes(),
            run.sim.time, len(run.finished_passes), run.carried_out_kg)


def test_fed_run_balances_its_mass_and_resumes_exactly(tmp_path):
    """4.22 m/s, 9.15 kg/s fed on the return strand onto a 3 kg bed: after 0.16 s the feed has
    delivered its mass flow (within 5 %: batches run ahead by at most one interval), the balance
    closes, and a run checkpointed at 0.08 s and resumed in a new process object ends bit for bit
    where the uninterrupted run ends."""
    spec = ScoopSpec(coarse_grain=3.0, initial_bed_kg=3.0, end_time_s=1.0)
    straight = ScoopRun(spec)
    straight.advance(0.16)
    m = straight.masses()
    fed = m["fed_kg"] - straight.initial_kg
    interval = straight.sim.insertions[0].interval
    assert 9.15 * straight.time * 0.95 < fed < 9.15 * (straight.time + interval) * 1.05
    balance = scooping.mass_balance(m["fed_kg"], m["resting_kg"], m["carried_out_kg"], m["removed_elsewhere_kg"])
    assert balance["relative_error"] < 1e-12

    first = ScoopRun(spec)
    first.advance(0.08)
    path = tmp_path / "checkpoint.npz"
    first.save_checkpoint(path)
    from dembody.io.output import read_checkpoint
    resumed = ScoopRun(spec)
    resumed.load_state_dict(read_checkpoint(path))
    resumed.advance(0.08)
    assert _fingerprint(resumed) == _fingerprint(straight)


def test_a_checkpoint_of_another_case_is_refused(tmp_path):
    run = ScoopRun(ScoopSpec(coarse_grain=3.0, end_time_s=1.0))
    run.advance(0.002)
    run.save_checkpoint(tmp_path / "c.npz")
    from dembody.io.output import read_checkpoint
    other = ScoopRun(ScoopSpec(coarse_grain=3.0, end_time_s=1.0, feed="loaded"))
    with pytest.raises(ValueError, match="another scoop case .*feed"):
        other.load_state_dict(read_checkpoint(tmp_path / "c.npz"))


def test_culling_far_buckets_changes_nothing():
    """Buckets out of the grains' reach are neither posed nor binned (`BodyMeshes.cull_far_bodies`):
    the run is the same bit for bit as with every bucket posed every step, and the meshes written for
    ParaView are posed where the machine says."""
    spec = ScoopSpec(coarse_grain=3.0, initial_bed_kg=2.0, end_time_s=1.0)
    culled, full = ScoopRun(spec), ScoopRun(spec, cull_far_bodies=False)
    for run in (culled, full):
        run.advance(0.06)
    assert _fingerprint(culled) == _fingerprint(full)
    assert culled.sim.body_load_arrays()[0].tobytes() == full.sim.body_load_arrays()[0].tobytes()
    culled.sim.meshes.pose_all()
    assert np.array_equal(culled.sim.meshes.tri_world, full.sim.meshes.tri_world)


def test_cases_run_as_dask_tasks_and_are_skipped_once_done(tmp_path):
    """`run_all` (what `--all` runs) on a local Dask cluster of one worker process: two short cases
    each write their folder and the table; started again, both are found done and skipped."""
    from dembody.elevator.scoop import run_all
    specs = [ScoopSpec(coarse_grain=3.0, end_time_s=0.003, feed=feed) for feed in ("return", "loaded")]
    first = run_all(specs, tmp_path, workers=1, progress=False, command="test")
    assert not first["failed"] and len(first["cases"]) == 2 and first["skipped"] == []
    for s in specs:
        assert (tmp_path / s.label() / "result.json").exists()
    assert "v4.22_loaded_none" in (tmp_path / "table.md").read_text()
    again = run_all(specs, tmp_path, workers=1, progress=False, command="test")
    assert sorted(again["skipped"]) == sorted(s.label() for s in specs)


def test_tau_sweep_runs_the_circle_and_each_clothoid_as_dask_tasks(tmp_path):
    """`--sweep-tau` (`transition.tau_sweep`): the circle and one clothoid boot, each a coupled run
    (3 ms here) on a local cluster; sweep.json holds both rows with their geometry and no best (no
    case is steady after 3 ms), sweep.png is written."""
    import json

    from dembody.elevator.transition import tau_sweep
    sweep = tau_sweep(ScoopSpec(coarse_grain=3.0, end_time_s=0.003), [60.0], tmp_path, workers=1, progress=False,
                      command="test")
    assert [r["boot_shape"] for r in sweep["rows"]] == ["circle", "clothoid"]
    assert sweep["best"] is None and all(r["failed"] is None for r in sweep["rows"])
    stored = json.loads((tmp_path / "sweep.json").read_text())
    assert stored["rows"][1]["tau_deg"] == 60.0 and stored["rows"][1]["housing_width_m"] > stored["rows"][0]["housing_width_m"]
    assert (tmp_path / "sweep.png").stat().st_size > 0
    assert (tmp_path / "v4.22_return_none_clothoid_tau60_F3" / "result.json").exists()
