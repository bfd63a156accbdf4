"""Calibration toolkit (issue 9): heap-angle fit, sweep runner (resume, Dask = serial), bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from dembody.calibration.common import BulkParameters
from dembody.calibration.cylinder_lift import CylinderLiftConfig, config_for
from dembody.calibration.heap import heap_angle
from dembody.calibration.sweep import SweepError, SweepSpec, load_results, parameter_grid, point_name, run_sweep


def synthetic_heap(angle_deg: float, foot: float = 0.1, radius: float = 0.002, flat_top: float = 0.0,
                   count: int = 30000, seed: int = 3):
    """Spheres of one radius filling a cone (optionally truncated at radius `flat_top`) of the given
    angle: half of them with their tops on the cone surface (up to 0.2 mm below), half inside."""
    rng = np.random.default_rng(seed)
    t = math.tan(math.radians(angle_deg))
    height = (foot - flat_top) * t
    rho = foot * np.sqrt(rng.random(count))
    phi = 2 * np.pi * rng.random(count)
    surface = np.where(rho < flat_top, height, height - (rho - flat_top) * t)
    depth = np.where(np.arange(count) % 2 == 0, 0.2e-3 * rng.random(count), surface * rng.random(count))
    z = np.maximum(surface - depth - radius, radius)
    x = np.c_[rho * np.cos(phi), rho * np.sin(phi), z]
    return x, np.full(count, radius)


@pytest.mark.parametrize("angle", [20.0, 32.25, 40.0])
def test_heap_fit_recovers_cone_angle(angle):
    # Known cone: the fit (32 directions, surface = highest particle top per radial bin, window
    # 15-85 % of the height) must give the cone's angle within 0.5 deg (issue 9).
    x, r = synthetic_heap(angle)
    fit = heap_angle(x, r, directions=32, bin_width=0.004)
    assert len(fit.angles) == 32
    assert abs(fit.angle - angle) < 0.5
    assert fit.angle_std < 1.5


def test_heap_fit_ignores_flat_top_and_off_centre_noise():
    # A truncated cone (flat top of 30 mm radius, as a heap with material left on top) reads its slope.
    x, r = synthetic_heap(32.0, flat_top=0.03)
    fit = heap_angle(x, r, directions=32, bin_width=0.004)
    assert abs(fit.angle - 32.0) < 0.5
    assert min(w[0] for w in fit.windows) >= 0.03 - 0.004


def test_heap_fit_rejects_bad_window_and_empty():
    x, r = synthetic_heap(30.0, count=2000)
    with pytest.raises(ValueError, match="fit window"):
        heap_angle(x, r, low=0.9, high=0.5)
    with pytest.raises(ValueError, match="no particles"):
        heap_angle(np.zeros((0, 3)), np.zeros(0))


def test_cylinder_smaller_than_ten_diameters_refused():
    with pytest.raises(ValueError, match=r"cylinder_diameter = 0.05 m is invalid; allowed: at least 10 particle"):
        CylinderLiftConfig(cylinder_diameter=0.05, max_diameter=0.006)
    CylinderLiftConfig(cylinder_diameter=0.06, max_diameter=0.006)  # exactly ten diameters is allowed
    with pytest.raises(ValueError, match="mode = 'huge' is unknown"):
        config_for("huge")


@pytest.mark.parametrize("start,stop,message", [(-0.1, 0.7, "start = -0.1"), (0.1, 1.6, "stop = 1.6"),
                                                (0.1, 2.0, "stop = 2.0")])
def test_sweep_range_outside_0_to_1p5_refused(start, stop, message):
    with pytest.raises(ValueError, match=rf"friction range {message} is invalid; allowed: 0 \.\.\. 1.5"):
        parameter_grid(start, stop, 0.1, "friction")


def test_sweep_grid_and_spec_checks():
    assert parameter_grid(0.1, 0.7, 0.1, "friction") == [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]
    with pytest.raises(ValueError, match="rolling_friction = 1.7 is invalid"):
        SweepSpec("synthetic", "quick", [0.3], [1.7])
    with pytest.raises(ValueError, match="study = 'bogus' is unknown"):
        SweepSpec("bogus", "quick", [0.3], [0.4])
    with pytest.raises(ValueError, match="friction = 2.0 is invalid"):
        BulkParameters(friction=2.0)


def test_scheduler_that_does_not_answer(tmp_path):
    # Nothing listens on this port: a clear SweepError after the timeout, not a hang.
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    spec = SweepSpec("synthetic", "quick", [0.3], [0.4])
    with pytest.raises(SweepError, match=rf"scheduler 'tcp://127.0.0.1:{port}' did not answer within 1 s"):
        run_sweep(spec, tmp_path / "sweep", scheduler=f"tcp://127.0.0.1:{port}", timeout=1.0, progress=False)


def test_interrupted_sweep_resumes_without_redoing_points(tmp_path):
    counter = tmp_path / "calls.txt"
    folder = tmp_path / "sweep"
    spec = SweepSpec("synthetic", "quick", [0.1, 0.2, 0.3], [0.3, 0.4], config={"counter_file": str(counter)})
    first = run_sweep(spec, folder, serial=True, max_runs=4, progress=False)  # "broken" after 4 of 6 runs
    assert len(first.ran) == 4 and not first.skipped
    stamps = {p.name: p.stat().st_mtime_ns for p in folder.glob("mu*.json")}
    contents = {p.name: p.read_text() for p in folder.glob("mu*.json")}
    assert len(stamps) == 4
    second = run_sweep(spec, folder, serial=True, progress=False)
    assert sorted(second.skipped) == sorted(stamps)
    assert len(second.ran) == 2 and not set(second.ran) & set(stamps)
    assert len(counter.read_text().splitlines()) == 6  # every point ran exactly once
    for name, stamp in stamps.items():
        assert (folder / name).stat().st_mtime_ns == stamp
        assert (folder / name).read_text() == contents[name]
    third = run_sweep(spec, folder, serial=True, progress=False)
    assert third.ran == [] and len(third.skipped) == 6
    _, results = load_results(folder)
    assert len(results) == 6
    # No temporary files are left behind by the atomic writes.
    assert sorted(p.name for p in folder.iterdir() if p.name.startswith(".")) == []


def test_folder_holding_another_sweep_refused(tmp_path):
    run_sweep(SweepSpec("synthetic", "quick", [0.3], [0.4]), tmp_path, serial=True, progress=False)
    with pytest.raises(SweepError, match="holds another sweep"):
        run_sweep(SweepSpec("synthetic", "full", [0.3], [0.4]), tmp_path, serial=True, progress=False)


def test_two_worker_local_cluster_equals_serial(tmp_path):
    spec = SweepSpec("synthetic", "quick", [0.1, 0.4, 0.7], [0.2, 0.5])
    serial = run_sweep(spec, tmp_path / "serial", serial=True, progress=False)
    cluster = run_sweep(spec, tmp_path / "cluster", workers=2, progress=False)
    assert not serial.failed and not cluster.failed
    _, a = load_results(tmp_path / "serial")
    _, b = load_results(tmp_path / "cluster")
    assert a.keys() == b.keys() and len(a) == 6
    for key in a:
        assert a[key]["angle"] == b[key]["angle"]  # bit for bit
        assert a[key]["shear_angle"] == b[key]["shear_angle"]
    workers = {r["worker"]["pid"] for r in b.values()}
    assert len(workers) == 2  # ran on two worker processes
    assert all(r["worker"]["numba_threads"] == 1 for r in b.values())
    assert json.loads((tmp_path / "cluster" / point_name(0.4, 0.5)).read_text())["point"] == \
        {"friction": 0.4, "rolling_friction": 0.5}


def test_report_bands_and_intersection(tmp_path):
    from dembody.calibration.report import build_report

    spec = SweepSpec("synthetic", "quick", [0.1, 0.3, 0.5, 0.7], [0.1, 0.4, 0.7])
    run_sweep(spec, tmp_path / "s", serial=True, progress=False)
    s = build_report([tmp_path / "s"], tmp_path / "r")
    _, results = load_results(tmp_path / "s")
    expect = sorted((mu, mur) for (mu, mur), r in results.items() if abs(r["angle"] - 20.0) <= 2.0)
    assert sorted((p["friction"], p["rolling_friction"]) for p in s["intersection"]) == expect
    c = s["chosen"]
    best = min(expect, key=lambda k: abs(results[k]["angle"] - 20.0))
    assert (c["friction"], c["rolling_friction"]) == best
    assert (tmp_path / "r" / "report.png").stat().st_size > 10000
    md = (tmp_path / "r" / "report.md").read_text()
    assert len(s["points"][str(tmp_path / "s")]) == 12 and "| 0.7 | 0.7 |" in md
    here = results[(0.3, 0.4)]["angle"]
    assert not s["intersection_contains_0.3_0.4"] and here < 18.0  # below the band: the report says by how much
    assert "Why (0.3, 0.4) is not in the intersection" in md and f"{18.0 - here:.2f} deg below the band" in md


def test_spinning_plane_drags_a_resting_sphere_along_its_surface_velocity():
    # The trough floor is a plane spinning about its normal through its point: a sphere resting on it at
    # x = 0.1 m is dragged along omega x r = +y (the surface speed there is 0.1 m/s for 1 rad/s).
    from dembody.engine.walls import WallMotion, WallPlane
    from tests.conftest import single_material_sim

    for spin, sign in ((1.0, 1.0), (-1.0, -1.0)):
        sim = single_material_sim(walls=[WallPlane((0, 0, 0), (0, 0, 1), "m",
                                                   motion=WallMotion(angular_velocity=spin))],
                                  dt=2e-5, gravity=(0, 0, -9.81))
        sim.insert_spheres([[0.1, 0.0, 0.002 - 1e-6]], [0.004], "m")
        sim.step(5000)
        v = sim.particles.velocity[0]
        assert sign * v[1] > 0.01 and sign * v[1] < 0.1 + 1e-9
        assert abs(v[2]) < 1e-3


def test_drawdown_and_trough_configs_refuse_bad_geometry():
    from dembody.calibration.drawdown import DrawdownConfig
    from dembody.calibration.trough import TroughConfig

    with pytest.raises(ValueError, match="orifice = 0.01 m is invalid; allowed: >= 3 particle diameters"):
        DrawdownConfig(orifice=0.01)
    with pytest.raises(ValueError, match="width = 0.02 m is invalid"):
        TroughConfig(width=0.02)
    with pytest.raises(ValueError, match=r"speeds = \[0.0\] rpm are invalid"):
        TroughConfig(speeds=(0.0,))


def test_cli_bad_input_gives_clear_errors(tmp_path):
    from typer.testing import CliRunner

    from dembody.cli import app

    runner = CliRunner()
    r = runner.invoke(app, ["calibrate", "sweep", str(tmp_path / "s"), "--study", "synthetic",
                            "--friction", "0.1:1.6:0.1"])
    assert r.exit_code == 2 and "friction range stop = 1.6 is invalid; allowed: 0 ... 1.5" in r.output
    r = runner.invoke(app, ["calibrate", "aor", "--mode", "full", "--cylinder-diameter", "0.05"])
    assert r.exit_code == 2 and "at least 10 particle diameters" in r.output
    r = runner.invoke(app, ["calibrate", "aor", "--dt", "0"])
    assert r.exit_code == 2 and "dt = 0.0 is invalid; allowed: > 0" in r.output
    r = runner.invoke(app, ["calibrate", "drawdown", "--dt", "-1e-5"])
    assert r.exit_code == 2 and "dt = -1e-05 is invalid; allowed: > 0" in r.output
    r = runner.invoke(app, ["calibrate", "drawdown", "--dt-halvings", "-1"])
    assert r.exit_code == 2 and "--dt-halvings = -1 is invalid" in r.output
    for study in ("aor", "drawdown", "trough", "sweep"):
        args = [str(tmp_path / "conv"), "--study", "synthetic", "--serial"] if study == "sweep" else []
        r = runner.invoke(app, ["calibrate", study, *args, "--friction-convention", "edem"])
        assert r.exit_code == 2 and "friction_convention = 'edem' is unknown; allowed: dembody, liggghts" in r.output
    r = runner.invoke(app, ["calibrate", "sweep", str(tmp_path / "s"), "--study", "synthetic", "--scheduler",
                            "tcp://127.0.0.1:9", "--timeout", "1"])
    assert r.exit_code == 2 and "did not answer within 1 s" in r.output
    r = runner.invoke(app, ["calibrate", "sweep", str(tmp_path / "ok"), "--study", "synthetic", "--serial", "-q",
                            "--friction", "0.2:0.3:0.1", "--rolling-friction", "0.4"])
    assert r.exit_code == 0 and "2 run now, 0 found done" in r.output
    held = json.loads((tmp_path / "ok" / "sweep.json").read_text())
    assert "friction_convention" not in held["base"]  # the default leaves sweeps stored before it resumable
    r = runner.invoke(app, ["calibrate", "sweep", str(tmp_path / "lig"), "--study", "synthetic", "--serial", "-q",
                            "--friction", "0.2", "--rolling-friction", "0.4", "--friction-convention", "liggghts"])
    assert r.exit_code == 0
    assert json.loads((tmp_path / "lig" / "sweep.json").read_text())["base"]["friction_convention"] == "liggghts"
    r = runner.invoke(app, ["calibrate", "report", str(tmp_path / "ok"), "-o", str(tmp_path / "rep")])
    assert r.exit_code == 0 and "Chosen pair" in r.output


def test_report_drops_runs_that_blew_up():
    """A sweep point that lost more than 1 % of its particles (the engine blew up at mu >= 0.5 with the
    dissertation's dt in the reduced cylinder lift) is no measurement: `failed` marks it."""
    from dembody.calibration.report import failed

    assert failed({"particles": 1331, "particles_lost": 2970})
    assert not failed({"particles": 4300, "particles_lost": 1})
    assert not failed({"particles": 4301})


def test_blown_up_run_restarts_at_half_the_time_step():
    """A study attempt that raises StudyUnstable runs again at dt/2, up to DT_HALVINGS times; the
    result lists the steps tried, and a run unstable at every step names each attempt."""
    from dataclasses import dataclass as _dc

    from dembody.calibration.common import StudyUnstable, run_with_time_step_fallback

    @_dc(frozen=True)
    class Cfg:
        dt: float

    class Res:
        pass

    tried = []

    def run_once(cfg, last_attempt):
        tried.append((cfg.dt, last_attempt))
        if cfg.dt > 2e-5:  # stable only below 2e-5 s
            raise StudyUnstable(f"lost grains at dt = {cfg.dt:g} s")
        return Res()

    res = run_with_time_step_fallback(run_once, Cfg(dt=5e-5), halvings=2)
    assert tried == [(5e-5, False), (2.5e-5, False), (1.25e-5, True)]
    assert [a["dt"] for a in res.dt_attempts] == [dt for dt, _ in tried]
    assert res.dt_attempts[-1]["unstable"] is None and "2.5e-05" in res.dt_attempts[1]["unstable"]
    with pytest.raises(StudyUnstable, match="5e-05.*2.5e-05"):
        run_with_time_step_fallback(run_once, Cfg(dt=5e-5), halvings=1)
    with pytest.raises(ValueError, match="dt_halvings = -1"):
        run_with_time_step_fallback(run_once, Cfg(dt=5e-5), halvings=-1)


def test_check_stable_trips_above_one_percent_lost():
    """check_stable lets a run lose up to 1 % of its grains (a few escape the open heap domain in a
    normal run) and stops it beyond that."""
    from types import SimpleNamespace

    from dembody.calibration.common import StudyUnstable, check_stable

    check_stable(SimpleNamespace(lost_count=43, time=0.1, dt=5e-5), 4301)
    with pytest.raises(StudyUnstable, match="44 of 4301 grains .* dt = 5e-05 s"):
        check_stable(SimpleNamespace(lost_count=44, time=0.1, dt=5e-5), 4301)


def test_report_flags_runs_that_never_came_to_rest():
    """A point whose settle and rest phases both ran to their maxima (the (0.5, 0.2) run at dt = 5e-5 s,
    on the edge of the time-step instability) reads 'no' in the report's 'came to rest' column."""
    from dembody.calibration.report import _at_rest

    cfg = {"settle_max": 1.5, "rest_max": 3.0}
    assert _at_rest({"config": cfg, "lift_time": 5.56, "simulated_time": 10.06}) is False
    assert _at_rest({"config": cfg, "lift_time": 5.74, "simulated_time": 7.30}) is True
    assert _at_rest({"column_at_rest": True, "heap_at_rest": False}) is False
    assert _at_rest({}) is None


def test_friction_convention_reaches_the_contact_model():
    """The studies' contact model carries the chosen convention; an unknown one is refused by name."""
    assert BulkParameters().contact_settings().friction_convention == "dembody"
    settings = BulkParameters(friction_convention="liggghts").contact_settings()
    assert (settings.friction_convention, settings.rolling) == ("liggghts", "epsd2")
    with pytest.raises(ValueError, match="friction_convention = 'edem' is unknown; allowed: dembody, liggghts"):
        BulkParameters(friction_convention="edem")
