"""Clothoid boots of chapter 6 (issue 23): the transition curve against its closed forms (Eq. 135-145,
exact Fresnel integrals), tangent and curvature continuity of variants I and II, the belt length kept,
variant II's defining points, and the bucket's angular velocity without the circle's jump."""

import math

import numpy as np
import pytest

from dembody.elevator.bucket_belt import BucketBeltParams, revolution_kinematics
from dembody.elevator.trajectory import (
    Clothoid,
    TransitionTrajectory,
    apex_radius_for_half_spacing,
    boot_trajectory,
    circle_shift,
    clothoid_end,
    elevator_trajectory,
    lowest_point_s,
)

R_T, H = 0.205, 5.5


def _series(tau: float, r: float, terms: int = 12) -> tuple[float, float]:
    """Eq. 139-140 summed to `terms` terms: X = L sum (-1)^n t^(2n+1) / ((2n+1)! (4n+3)),
    Z = L sum (-1)^n t^(2n) / ((2n)! (4n+1)), t = L / (2 R) = tau, L = 2 tau R."""
    length = 2.0 * tau * r
    x = sum((-1) ** n * tau ** (2 * n + 1) / (math.factorial(2 * n + 1) * (4 * n + 3)) for n in range(terms))
    z = sum((-1) ** n * tau ** (2 * n) / (math.factorial(2 * n) * (4 * n + 1)) for n in range(terms))
    return length * x, length * z


@pytest.mark.parametrize("tau_deg", [10.0, 30.0, 60.0, 90.0])
def test_clothoid_end_is_the_series_of_eq_139_140_and_the_segment_end(tau_deg):
    """The exact Fresnel form, the series Eq. 139-140 (12 terms) and the Clothoid segment's quadrature
    give the same end point to 1e-12 m (R = 0.205 m)."""
    tau = math.radians(tau_deg)
    x, z = clothoid_end(tau, R_T)
    xs, zs = _series(tau, R_T)
    assert x == pytest.approx(xs, abs=1e-12) and z == pytest.approx(zs, abs=1e-12)
    seg = Clothoid("c", (0.0, 0.0), 0.0, 2.0 * tau * R_T, 0.0, 1.0 / R_T)   # along +x, turning down
    end = seg.end
    assert end[0] == pytest.approx(z, abs=1e-12) and -end[1] == pytest.approx(x, abs=1e-12)
    assert seg.end_angle == pytest.approx(tau, abs=1e-14)                    # Eq. 138: tau = L / (2 R)


def test_circle_shift_small_angle_limit_and_growth():
    """Delta R -> L^2 / (24 R) = tau^2 R / 6 for small tau (the classic shift of a transition curve),
    and it grows with tau (Fig. 6-2)."""
    tau = math.radians(1.0)
    assert circle_shift(tau, R_T) == pytest.approx(tau ** 2 * R_T / 6.0, rel=1e-3)
    shifts = [circle_shift(math.radians(a), R_T) for a in range(5, 91, 5)]
    assert np.all(np.diff(shifts) > 0)


def _tail_segments(tr):
    return [seg for seg in tr.segments if seg.name.startswith("tail")]


@pytest.mark.parametrize("shape", ["clothoid-I", "clothoid-II"])
def test_variants_are_tangent_and_curvature_continuous_with_the_belt_length_kept(shape):
    """Every tail junction (line -> clothoid -> arc -> clothoid -> line) has the same tangent angle
    and curvature on both sides (0 at a line, 1/R at the arc) to 1e-12; the closed belt is as long
    as the circle's (89 buckets of the same pitch fit); the strands stand vertical at x = +-w."""
    tr = boot_trajectory(shape, R_T, H)
    circle = elevator_trajectory(R_T, H)
    assert tr.length == pytest.approx(circle.length, abs=1e-9)
    names = tr.names
    for i, seg in enumerate(tr.segments):
        prev = tr.segments[i - 1]
        if not (seg.name.startswith("tail") or prev.name.startswith("tail")):
            continue
        assert float(seg.curvature(np.asarray(0.0))) == pytest.approx(
            float(prev.curvature(np.asarray(prev.length))), abs=1e-12), (prev.name, seg.name)
        assert tr.curvature_jumps[i] == pytest.approx(0.0, abs=1e-12)
    k = 1.0 / tr.apex_radius_m
    tail = _tail_segments(tr)
    assert float(tail[0].curvature(np.asarray(0.0))) == 0.0
    assert float(tail[0].curvature(np.asarray(tail[0].length))) == pytest.approx(k, rel=1e-14)
    assert float(tail[-1].curvature(np.asarray(tail[-1].length))) == pytest.approx(0.0, abs=1e-12)
    up = tr.segments[names.index("up_straight")]
    assert up.start[0] == pytest.approx(-tr.half_spacing_m, abs=1e-12)
    assert float(up.curvature(np.asarray(0.0))) == 0.0


def test_variant_i_keeps_the_drum_and_widens_the_strands_by_the_circle_shift():
    """Variant I (tau = 60 deg, R = r_T): the arc turns 60 deg about the drum centre (0, 0), the apex
    is the drum's bottom (0, -r_T), the strands lie at r_T + Delta R (Delta R = 36.0 mm)."""
    tr = boot_trajectory("clothoid-I", R_T, H)
    assert isinstance(tr, TransitionTrajectory) and tr.tau_rad == pytest.approx(math.radians(60.0))
    arc = tr.segments[tr.names.index("tail_arc")]
    assert arc.length == pytest.approx(math.radians(60.0) * R_T, rel=1e-12)
    assert np.allclose(arc.centre, (0.0, 0.0), atol=1e-12)
    assert np.allclose(tr.point(lowest_point_s(tr)), (0.0, -R_T), atol=1e-9)
    shift = circle_shift(math.radians(60.0), R_T)
    assert tr.half_spacing_m == pytest.approx(R_T + shift, abs=1e-12)
    assert shift == pytest.approx(0.0360, abs=5e-5)


def test_variant_ii_points_and_apex_radius():
    """Variant II (Eq. 142-145): two clothoids of tau = 90 deg, no arc; strands at x = +-0.2 m; apex
    P = (0, -0.2) m with R = 0.145 m (exact: 0.14526 m; the series Eq. 145 gives 0.14516 m).
    The text's start point P0 = (0.2, 0.2) m cannot hold with both: the clothoid runs Z = pi R C(1) =
    0.356 m along the strand, so the curve leaves the strand at z = 0.156 m (we keep the apex)."""
    tr = boot_trajectory("clothoid-II", R_T, H)
    assert "tail_arc" not in tr.names
    r = apex_radius_for_half_spacing(0.2)
    assert tr.apex_radius_m == pytest.approx(r) and r == pytest.approx(0.145, abs=5e-4)
    s_apex = tr.s_tail_bottom
    assert np.allclose(tr.point(s_apex), (0.0, -0.2), atol=1e-12)
    assert np.allclose(tr.point(lowest_point_s(tr)), (0.0, -0.2), atol=1e-9)
    assert float(tr.curvature(s_apex)) == pytest.approx(1.0 / r, rel=1e-12)
    p0 = np.asarray(tr.segments[0].start)
    assert p0[0] == pytest.approx(0.2, abs=1e-12)
    _, z_run = clothoid_end(0.5 * math.pi, r)
    assert p0[1] == pytest.approx(-0.2 + z_run, abs=1e-12) and z_run == pytest.approx(0.356, abs=1e-3)


@pytest.mark.parametrize("shape", ["clothoid-I", "clothoid-II"])
def test_bucket_angular_velocity_has_no_jump_at_the_tail(shape):
    """Through the tail (0.3 revolutions from the down strand) the circle has two tangent points
    where the belt direction's angular velocity jumps by v / r_T = 20.6 rad/s; the clothoid boots
    have none, and the bucket's angular velocity changes between samples by less than 5 % of it."""
    p = BucketBeltParams()
    circle = revolution_kinematics(p, elevator_trajectory(R_T, H), revolutions=0.3)
    assert circle.jump_time_s.size == 2
    assert np.abs(circle.jump_delta_omega_rad_per_s) == pytest.approx(p.belt_speed_m_per_s / R_T, rel=1e-9)
    kin = revolution_kinematics(p, boot_trajectory(shape, R_T, H), revolutions=0.3)
    assert kin.jump_time_s.size == 0
    step = np.max(np.abs(np.diff(kin.belt_angular_velocity_rad_per_s)))
    assert step < 0.05 * p.belt_speed_m_per_s / R_T


def test_bad_boot_shapes_and_angles_are_refused():
    with pytest.raises(ValueError, match=r"boot = 'oval'.*allowed: circle, clothoid-I, clothoid-II, clothoid"):
        boot_trajectory("oval")
    for tau in (0.0, -5.0, 95.0, math.nan):
        with pytest.raises(ValueError, match=r"tau_deg = .*allowed: 0 < tau_deg <= 90"):
            boot_trajectory("clothoid", tau_deg=tau)
    with pytest.raises(ValueError, match="tau_deg = 45.*clothoid-I"):
        boot_trajectory("clothoid-I", tau_deg=45.0)
    with pytest.raises(ValueError, match="not allowed with boot = 'circle'"):
        boot_trajectory("circle", tau_deg=60.0)
    with pytest.raises(ValueError, match=r"apex_radius_m = -0.1"):
        boot_trajectory("clothoid", tau_deg=60.0, apex_radius_m=-0.1)


def test_transition_table_is_fig_6_2_with_the_belt_length_kept():
    """Delta R rises with tau (Fig. 6-2); the strand spacing is 2 (r_T + Delta R); every curve keeps the
    circle's belt length by its axis distance; variant I's strands are 72 mm farther apart than the
    circle's, variant II's at 0.4 m."""
    from dembody.elevator.transition import transition_table
    t = transition_table(taus_deg=[10, 30, 60, 90])
    assert np.all(np.diff(t["circle_shift_m"]) > 0)
    assert t["strand_spacing_m"][2] == pytest.approx(2 * (R_T + circle_shift(math.radians(60), R_T)), abs=1e-12)
    v = t["variants"]
    lengths = {row["belt_length_m"] for row in v.values()}
    assert max(lengths) - min(lengths) < 1e-9
    assert v["clothoid-I"]["strand_spacing_m"] - v["circle"]["strand_spacing_m"] == pytest.approx(0.0721, abs=2e-4)
    assert v["clothoid-II"]["strand_spacing_m"] == pytest.approx(0.4, abs=1e-12)


def test_sweep_geometry_rows_show_the_circles_jump_and_the_wider_housing():
    """Per sweep case: the circle has two angular-velocity jumps of v / r_T in the tail, a clothoid
    none and a finite peak acceleration; the clothoid-I housing is wider than the circle's by the
    strand spacing's growth (within the wall-offset difference, 5 mm)."""
    from dembody.elevator.scoop import ScoopSpec
    from dembody.elevator.transition import geometry_row, sweep_specs
    base = ScoopSpec(coarse_grain=3.0)
    specs = sweep_specs(base, [60.0])
    assert [s.boot_shape for s in specs] == ["circle", "clothoid"] and specs[1].tau_deg == 60.0
    circle, clothoid = geometry_row(specs[0]), geometry_row(specs[1])
    v = base.speed_m_per_s
    assert len(circle["angular_velocity_jumps_rad_per_s"]) == 2
    assert np.abs(circle["angular_velocity_jumps_rad_per_s"]) == pytest.approx(v / R_T, rel=1e-9)
    assert clothoid["angular_velocity_jumps_rad_per_s"] == []
    assert 0 < clothoid["peak_belt_angular_acceleration_rad_per_s2"] < math.inf
    grow = clothoid["strand_spacing_m"] - circle["strand_spacing_m"]
    assert clothoid["housing_width_m"] - circle["housing_width_m"] == pytest.approx(grow, abs=5e-3)
