"""Series III of the test rig in quick mode (coarse PVC grains): the coupled scoop (issue 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dembody.rig.drive import RigDrive, run_drive
from dembody.rig.geometry import RigGeometry
from dembody.rig.scoop import QUICK_SETTINGS, bed_surface_height, make_bed, run_scoop


@pytest.fixture(scope="module")
def quick_bed():
    g = RigGeometry()
    sim = make_bed(g, QUICK_SETTINGS)
    return g, sim


def test_bed_is_cut_at_the_fill_height(quick_bed):
    """Pour, settle, cut at 115 mm (thesis section 4.4.3.5): the surface sits at the cut within one
    coarse grain diameter (24 mm) and below it (the cut removes centres above it), the bed mass is
    the bin volume below the cut at a bulk density 500-800 kg/m^3 (PVC 675, docs/reference_dissertation.md section 5)."""
    g, sim = quick_bed
    surface = bed_surface_height(sim, g)
    assert g.fill_height - 0.024 < surface < g.fill_height + 0.012
    density = sim.particles.mass.sum() / (g.bin_width * g.bin_depth * g.fill_height)
    assert 500.0 < density < 800.0
    assert sim.diagnostics().kinetic_energy < 0.05


def test_first_scoop_raises_the_power_and_the_bucket_leaves_with_bulk(quick_bed):
    """Coupled run at 15 Hz: the first scoop's peak power is above the no-load peak of the same drive
    at 15 Hz (series I), the bulk resists (torque on the cross against the turning), and the bucket
    rising past horizontal holds bulk, at most its water-fill volume at a solid density (1350)."""
    g, sim = quick_bed
    run = run_scoop(15.0, g, settings=QUICK_SETTINGS, bed=sim.state_dict())
    assert not run.stalled
    assert len(run.scoops) == 1
    first = run.scoops[0]
    no_load = run_drive(RigDrive(), 15.0, 15.0 / RigDrive().ramp_rate + 1.0).peak_power
    assert first["peak_power_W"] > 1.2 * no_load
    assert min(run.bucket_torque_N_m) < -1.0
    assert 0.02 < first["fill_leaving_kg"] < g.water_fill_volume() * 1350.0
    assert run.angle_rad[-1] >= 2.5 * math.pi
    assert len(run.snapshots) == 6


def test_points_in_bucket_follow_the_cross():
    """A point in the middle of the bucket's cavity is inside at the bucket's angle and outside a
    quarter turn later; a point on the axis never is."""
    g = RigGeometry()
    rot_b, shift = g.bucket_to_cross()
    inner_mid = np.array([0.5 * g.bucket.projection_m, 0.0, 0.0])   # bucket frame
    local = rot_b @ inner_mid + shift
    for theta in (0.0, 1.0, 4.0):
        c, s = math.cos(theta), math.sin(theta)
        rot = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
        world = rot @ local + g.center
        assert g.points_in_bucket(world[None, :], theta)[0]
        assert not g.points_in_bucket(world[None, :], theta + 0.5 * math.pi)[0]
    assert not g.points_in_bucket(g.center[None, :], 0.0)[0]


def test_builtin_and_fmu_machines_agree_in_the_coupled_scoop(quick_bed):
    """Series III for 0.2 revolutions at 15 Hz (drive start and entry into the bed) with the built-in drive and
    with the motor_rotor FMU on the same bed: cross speed and power agree within 0.5 % of their
    maxima (issue 4), and the bulk's torque on the cross was not zero (the bucket reached the bed)."""
    from dataclasses import replace

    g, sim = quick_bed
    settings = replace(QUICK_SETTINGS, revolutions=0.2)
    runs = [run_scoop(15.0, g, settings=settings, bed=sim.state_dict(), machine=m, snapshot_angles_deg=())
            for m in ("builtin", "fmu")]
    a, b = runs
    n = min(len(a.t), len(b.t))
    assert n > 100
    speed_a, speed_b = np.asarray(a.cross_speed_rpm[:n]), np.asarray(b.cross_speed_rpm[:n])
    power_a, power_b = np.asarray(a.power_W[:n]), np.asarray(b.power_W[:n])
    assert np.max(np.abs(speed_a - speed_b)) <= 5e-3 * speed_a.max()
    assert np.max(np.abs(power_a - power_b)) <= 5e-3 * power_a.max()
    assert min(a.bucket_torque_N_m) < -1.0
