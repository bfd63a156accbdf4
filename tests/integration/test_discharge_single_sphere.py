"""A single sphere in a bucket over the head drum (issue 24's closed-form checks), F = 3 (an 18 mm
sphere), one bucket, an open head (no housing in the way of the throw), the sphere frictionless on
the steel (`smooth`: it slides out as a bead on the bucket wall, no rolling resistance holding it):

- at 4.22 m/s (Fr^2 = 8.86, centrifugal) it leaves over the outer lip before the top of the drum,
  and then flies the free-flight parabola x0 + v0 t + g t^2 / 2 from its release state within
  1 mm over 0.3 m of path (the issue's tolerance; nothing touches it);
- on its way out it slides up the bucket's front wall as the closed form of a frictionless bead on a
  wall turning with the drum says (`discharge.bead_on_turning_wall`): along the wall within 0.5 mm
  over the slide (measured: 0.17 mm over 50 deg of drum), leaving the wall within 0.5 deg of the
  closed form's angle (measured 0.07 deg);
- at 0.5 m/s (Fr^2 = 0.12, gravity) it leaves after the top, over the inner edge (by the belt);
- the study runner (`--all`) on a local Dask cluster writes each case, the table and the findings,
  and skips the cases already done when started again.
"""

import json
import math

import numpy as np
import pytest

from dembody.elevator import discharge as dg
from dembody.elevator.coupled_belt import COUPLED_BUCKET_GEOMETRY
from dembody.elevator.discharge_run import DischargeRun, run_all, run_discharge, spec_from

ONE = {"coarse_grain": 3.0, "loaded_buckets": 1, "single_sphere": True, "smooth": True, "housing": False,
       "flight_time_s": 0.3}


@pytest.fixture(scope="module")
def fast_run():
    """The smooth sphere at 4.22 m/s, run to its end (about 15 s)."""
    run = DischargeRun(spec_from(ONE | {"speed_m_per_s": 4.22}))
    run.run_to_end()
    return run, run.result()


def test_smooth_sphere_leaves_over_the_lip_before_the_top_at_4_22_and_flies_the_parabola(fast_run):
    _, r = fast_run
    (sphere,) = r["single_sphere"]
    contact, flight = sphere["last_contact"], sphere["flight"]
    assert -90.0 < contact["drum_angle_deg"] < 0.0
    radius = 0.5 * r["coarse_grain"]["diameters_m"][1]
    # last touched at the lip: its centre within a radius, the wall and 2 mm of the lip's edge
    assert contact["distance_from_lip_m"] < radius + COUPLED_BUCKET_GEOMETRY.wall_thickness_m + 2e-3
    assert flight["path_m"] >= 0.3 and flight["max_deviation_m"] < 1e-3
    assert flight["pushed_steps"] == 0


def test_smooth_sphere_slides_up_the_front_wall_as_the_closed_form_says(fast_run):
    run, r = fast_run
    track = np.array(run.tracks[0])
    omega = run.spec.speed_m_per_s / run.head.r_t
    beta = math.radians(COUPLED_BUCKET_GEOMETRY.front_angle_deg)       # the wall against the back wall (e_t)
    along, normal = np.array([math.cos(beta), math.sin(beta)]), np.array([-math.sin(beta), math.cos(beta)])
    rho, rel = dg.turning_frame(track, run.head.centre, omega)
    s, n, s_dot = rho @ along, rho @ normal, rel @ along
    last = int(np.searchsorted(track[:, 0], r["single_sphere"][0]["last_contact"]["time_s"] - 1e-12))
    # on the wall: on the head arc, at the wall's distance (taken just before the lip) within 0.2 mm
    n_wall = float(np.median(n[last - 12:last - 4]))
    on = (track[:, 5] > -0.5 * math.pi + 0.02) & (np.abs(n - n_wall) < 2e-4) & (np.arange(len(n)) < last)
    k0 = int(np.flatnonzero(on)[0])
    assert math.degrees(track[last, 5] - track[k0, 5]) > 30.0          # a slide of some length
    t = track[k0:last + 1, 0] - track[k0, 0]
    s_cf, _ = dg.bead_on_turning_wall(s[k0], s_dot[k0], 0.0, omega, track[k0, 5], beta, t)
    assert np.abs(s_cf[:-3] - s[k0:last - 2]).max() < 5e-4              # the last samples: round the lip
    fine = np.linspace(0.0, 0.2, 200_001)
    s_fine, _ = dg.bead_on_turning_wall(s[k0], s_dot[k0], 0.0, omega, track[k0, 5], beta, fine)
    psi_exit = track[k0, 5] + omega * fine[np.argmax(s_fine >= s[last])]
    assert abs(math.degrees(psi_exit - track[last, 5])) < 0.5


def test_smooth_sphere_leaves_over_the_inner_edge_after_the_top_at_0_5():
    r = run_discharge(spec_from(ONE | {"speed_m_per_s": 0.5}))
    (sphere,) = r["single_sphere"]
    contact = sphere["last_contact"]
    assert 0.0 < contact["drum_angle_deg"] < 90.0
    assert contact["distance_from_lip_m"] > 0.5 * COUPLED_BUCKET_GEOMETRY.projection_m
    assert r["pole_height"]["class"] == "gravity"


def test_study_cases_run_as_dask_tasks_and_are_skipped_once_done(tmp_path):
    specs = [spec_from(ONE | {"speed_m_per_s": 4.22, "stiffness_n_m_per_rad": k}) for k in (5e4, 4e6)]
    first = run_all(specs, tmp_path, workers=1, progress=False, command="test")
    assert not first["failed"] and first["skipped"] == [] and len(first["cases"]) == 2
    for s in specs:
        assert (tmp_path / s.label() / "result.json").exists()
    study = json.loads((tmp_path / "study.json").read_text())
    assert study["findings"]["soft_vs_4e+06"]["pairs"] == 1 and study["command"] == "test"
    assert "## Findings" in (tmp_path / "table.md").read_text()
    again = run_all(specs, tmp_path, workers=1, progress=False, command="test")
    assert sorted(again["skipped"]) == sorted(s.label() for s in specs)
