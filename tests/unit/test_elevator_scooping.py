"""Per-bucket scooping measures (Eq. 134, Fig. 5-24, Table 5-3) on synthetic force histories against
hand-computed integrals; quadrants, steady state, mass balance, feed check. Pure numpy."""

import json
import math
import warnings

import numpy as np
import pytest

from dembody.elevator import scooping as sc
from dembody.geometry.bucket import BucketGeometry, water_fill_volume

R_T = 0.205
Q = 0.5 * math.pi * R_T          # quarter arc of the tail drum, 0.322 m


def _up(n):
    """Unit velocity straight up, n samples (the direction is all that matters)."""
    return np.c_[np.zeros(n), np.ones(n)]


def test_sign_convention():
    """A force against the motion gives a positive resistance, along it a negative one, across it
    zero; the speed's magnitude does not matter; 2D and 3D input agree."""
    v = np.array([[3.0, 0.0], [0.0, -2.0], [1.0, 1.0]])
    f = np.array([[-5.0, 0.0], [0.0, -4.0], [1.0, -1.0]])
    assert sc.scooping_resistance(f, v) == pytest.approx([5.0, -4.0, 0.0])
    f3 = np.c_[f[:, 0], [7.0, 7.0, 7.0], f[:, 1]]
    v3 = np.c_[v[:, 0], np.zeros(3), v[:, 1]]
    assert sc.scooping_resistance(f3, v3) == pytest.approx([5.0, -4.0, 0.0])


def test_constant_resistance_gives_force_times_length():
    """F_S = 3 N over s = -0.5 ... 1.5 m: W_S = 3 N * 2 m = 6 J, whatever the sampling (samples
    beyond the range are cut, the range ends interpolated)."""
    s = np.sort(np.r_[-0.7, np.random.default_rng(1).uniform(-0.6, 1.6, 57), 1.7])
    f = np.c_[np.zeros(len(s)), np.full(len(s), -3.0)]
    assert sc.scooping_work(s, sc.scooping_resistance(f, _up(len(s)))) == pytest.approx(6.0, rel=1e-12)
    m = sc.bucket_measures(s, f, _up(len(s)))
    assert m.work_j == pytest.approx(6.0, rel=1e-12)
    assert m.work_curve_j[-1] == pytest.approx(6.0, rel=1e-12)
    assert m.work_curve_s_m[0] == -0.5 and m.work_curve_s_m[-1] == 1.5


def test_linear_resistance_gives_the_exact_trapezoid():
    """F_S(s) = a + b s on uneven samples: the trapezoid is exact, 2 a + b (1.5^2 - 0.5^2) / 2."""
    a, b = 4.0, -2.5
    s = np.r_[-0.8, -0.31, 0.02, 0.4, 1.13, 1.49, 1.9]
    f_s = a + b * s
    assert sc.scooping_work(s, f_s) == pytest.approx(2 * a + b * (1.5 ** 2 - 0.5 ** 2) / 2, rel=1e-12)


def test_it_is_the_trapezoid_rule():
    """F_S = s^2 at s = -0.5, 0.5, 1.5: trapezoid 0.5 (0.25 + 0.25) + 0.5 (0.25 + 2.25) = 1.5 J
    (the exact integral would be 7/6)."""
    s = np.array([-0.5, 0.5, 1.5])
    assert sc.scooping_work(s, s ** 2) == pytest.approx(1.5, rel=1e-14)
    ss, w = sc.cumulative_work(s, s ** 2)
    assert ss.tolist() == [-0.5, 0.5, 1.5]
    assert w.tolist() == pytest.approx([0.0, 0.25, 1.5], rel=1e-14)


def test_quadrant_boundaries_and_work_by_quadrant():
    """Default belt line: the boundaries are -+pi r_T / 2; a boundary belongs to the next quadrant;
    a constant F_S splits into F_S times each quadrant's share of the range."""
    s_a, s_b = sc.quadrant_boundaries()
    assert (s_a, s_b) == pytest.approx((-Q, Q), abs=1e-12)
    assert sc.quadrant([-0.5, -Q, -0.1, 0.0, 0.2, Q, 1.4], (s_a, s_b)).tolist() == [1, 2, 2, 3, 3, 4, 4]
    s = np.linspace(-0.6, 1.6, 221)
    m = sc.bucket_measures(s, np.c_[np.zeros(221), np.full(221, -2.0)], _up(221))
    expect = [2.0 * (-Q + 0.5), 2.0 * Q, 2.0 * Q, 2.0 * (1.5 - Q)]
    assert m.work_by_quadrant_j == pytest.approx(expect, rel=1e-12)
    assert sum(m.work_by_quadrant_j) == pytest.approx(m.work_j)


def test_quadrants_on_a_clothoid_belt_line():
    """Variant I moves the straights outward; the drum-centre crossings move out along the path."""
    from dembody.elevator.trajectory import smoothed_elevator_trajectory
    tr = smoothed_elevator_trajectory(R_T, 5.5, 0.15)
    s_a, s_b = sc.quadrant_boundaries(tr)
    assert s_a == pytest.approx(-s_b, abs=1e-6)
    assert s_b > Q
    from dembody.elevator.trajectory import lowest_point_s
    s0 = lowest_point_s(tr)
    assert tr.point(tr.wrap(s0 + s_b))[1] == pytest.approx(0.0, abs=1e-9)
    assert tr.point(tr.wrap(s0 + s_a))[1] == pytest.approx(0.0, abs=1e-9)


def test_lift_mass_fill_grade_and_specific_work():
    """A bucket carrying 0.4 kg up the straight: F_S = m g in the lift window gives F_H = 3.924 N,
    m0 = 0.4 kg, eta = 0.4 / (675 * 0.9033e-3) = 0.656, W_SS = W_S / m0. A counted mass overrides
    F_H / g."""
    s = np.linspace(-0.6, 1.6, 441)
    f_s = np.where(s > 0.9, 0.4 * 9.81, 10.0)          # digging, then lifting
    f = np.c_[np.zeros_like(s), -f_s]
    m = sc.bucket_measures(s, f, _up(len(s)))
    assert m.lifting_resistance_n == pytest.approx(0.4 * 9.81, rel=1e-12)
    assert m.carried_mass_kg == pytest.approx(0.4, rel=1e-12)
    assert m.fill_grade == pytest.approx(0.4 / (675.0 * 0.9033167e-3), rel=1e-6)
    assert m.specific_work_j_per_kg == pytest.approx(m.work_j / 0.4)
    assert m.peak_resistance_n == 10.0
    counted = sc.bucket_measures(s, f, _up(len(s)), carried_mass_kg=0.38)
    assert counted.carried_mass_kg == 0.38 and counted.carried_mass_from_lift_kg == pytest.approx(0.4)
    assert counted.mass_source == "counted at removal"
    assert counted.specific_work_j_per_kg == pytest.approx(counted.work_j / 0.38)


def test_bucket_volume_is_the_parametric_buckets():
    """V_bucket = the parametric bucket's water fill, 0.9033 dm^3 (the dissertation's fill grades
    imply 0.900 dm^3)."""
    assert sc.BUCKET_VOLUME_M3 == water_fill_volume(BucketGeometry())
    assert sc.BUCKET_VOLUME_M3 * 1e3 == pytest.approx(0.9033, abs=1e-4)


def test_bad_histories_raise():
    s = np.linspace(-0.6, 1.6, 11)
    f = np.c_[np.zeros(11), -np.ones(11)]
    v = _up(11)
    v0 = v.copy()
    v0[3] = 0.0
    with pytest.raises(ValueError, match=r"velocity_m_per_s\[3\]"):
        sc.scooping_resistance(f, v0)
    with pytest.raises(ValueError, match="strictly increasing"):
        sc.scooping_work(s[::-1], np.ones(11))
    with pytest.raises(ValueError, match="covering -0.5 ... 1.5"):
        sc.scooping_work(np.linspace(-0.4, 1.6, 11), np.ones(11))
    with pytest.raises(ValueError, match="m0"):
        sc.bucket_measures(s, np.zeros((11, 2)), v)          # empty bucket: W_SS undefined
    with pytest.raises(ValueError, match="shapes"):
        sc.scooping_resistance(f[:, :1], v[:, :1])


def test_steady_state_detects_convergence_not_drift():
    """A converging series (W_S -> 20 J, m0 -> 0.4 kg, scatter 1 %) is steady with the default
    criterion; a drifting one (+0.5 J per bucket) is not; too few buckets are not. The criterion
    and its numbers are in the result."""
    k = np.arange(80)
    noise = 0.01 * np.sin(1.7 * k)
    w_conv = 20.0 * (1.0 - np.exp(-k / 6.0)) * (1.0 + noise)
    m_conv = 0.4 * (1.0 - np.exp(-k / 6.0)) * (1.0 - noise) + 1e-3
    st = sc.steady_state(w_conv, m_conv)
    assert st.steady and st.first_steady_bucket is not None and 20 <= st.first_steady_bucket < 80
    assert "last 10 buckets" in st.criterion and "0.05" in st.criterion
    assert st.work_change < 0.05 and st.mass_change < 0.05
    # last 10 (k = 70 ... 79): mean 57.25; the 10 before: 52.25; change 5 / 57.25 = 8.7 % > 5 %
    drift = sc.steady_state(20.0 + 0.5 * k, np.full(80, 0.4))
    assert not drift.steady and drift.work_change == pytest.approx(5.0 / 57.25, rel=1e-12)
    assert drift.mass_change == 0.0
    few = sc.steady_state(w_conv[:15], m_conv[:15])
    assert not few.steady and few.work_change is None
    with pytest.raises(ValueError, match="window"):
        sc.steady_state(w_conv, m_conv, window=0)


def test_result_means_and_json():
    """Means over the last N buckets; W_SS,mean both ways; to_dict is JSON."""
    s = np.linspace(-0.6, 1.6, 45)
    measures = []
    for i in range(25):
        f_s = np.where(s > 0.9, 0.3 * 9.81, 12.0 + 0.01 * (i % 3))
        measures.append(sc.bucket_measures(s, np.c_[np.zeros(45), -f_s], _up(45), bucket=i))
    res = sc.scooping_result(measures)
    assert res.steady.steady and res.mean_over == "last 10 buckets"
    w = np.array([b.work_j for b in measures[-10:]])
    m = np.array([b.carried_mass_kg for b in measures[-10:]])
    assert res.work_mean_j == pytest.approx(w.mean())
    assert res.wss_mean_of_means_j_per_kg == pytest.approx(w.mean() / m.mean())
    assert res.wss_mean_of_ratios_j_per_kg == pytest.approx(np.mean(w / m))
    d = json.loads(json.dumps(res.to_dict()))
    assert d["bucket_volume_dm3"] == pytest.approx(0.9033, abs=1e-4)
    assert d["steady_state"]["criterion"].startswith("steady when")
    assert len(json.loads(json.dumps(res.to_dict(curves=True)))["buckets"][0]["work_curve_j"]) > 2


def test_mass_balance():
    """fed = resting + carried out + removed elsewhere; 0.4 % off passes 0.5 %, 1 % off does not."""
    ok = sc.mass_balance(100.0, 60.0, 39.6, 0.0)
    assert ok["ok"] and ok["relative_error"] == pytest.approx(0.004) and ok["residual_kg"] == pytest.approx(0.4)
    bad = sc.mass_balance(100.0, 60.0, 39.0, 0.0)
    assert not bad["ok"] and bad["relative_error"] == pytest.approx(0.01)
    with pytest.raises(ValueError, match="resting_kg"):
        sc.mass_balance(1.0, -1.0, 0.0, 0.0)


def test_feed_check_capacity_warning_and_errors():
    """Capacity v / pitch * V * rho: 4.22 / 0.138 * 0.9033e-3 * 675 = 18.65 kg/s; Table 5-2 offers
    about 0.3 kg per bucket at all four speeds; an overload warns with the number; speed <= 0 and
    an unknown feed side raise."""
    cap = 4.22 / 0.138 * sc.BUCKET_VOLUME_M3 * 675.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for v, m in ((0.53, 1.15), (1.19, 2.59), (2.12, 4.6), (4.22, 9.15)):
            out = sc.check_feed(v, m, "loaded")
            assert out["offered_per_bucket_kg"] == pytest.approx(0.3, abs=0.01)
    assert sc.check_feed(4.22, 9.15)["capacity_kg_per_s"] == pytest.approx(cap)
    with pytest.warns(RuntimeWarning, match=r"above what the buckets can carry at 4.22 m/s: 18.6\d kg/s"):
        sc.check_feed(4.22, 20.0)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="belt_speed_m_per_s"):
            sc.check_feed(bad, 1.0)
    with pytest.raises(ValueError, match="feed_side"):
        sc.check_feed(4.22, 1.0, "middle")


def test_carried_rate_and_assignment():
    """At steady state m0,mean v / pitch equals the feed; grains go to the bucket whose span holds them."""
    r = sc.carried_rate_check(0.3, 4.22, 9.15)
    assert r["carried_rate_kg_per_s"] == pytest.approx(0.3 * 4.22 / 0.138) and r["ok"]
    assert not sc.carried_rate_check(0.2, 4.22, 9.15)["ok"]
    joints = np.array([1.0, 1.138, 1.276])
    grains = np.array([1.0, 1.04, 1.10, 1.25, 1.4, 0.5])
    assert sc.assign_to_buckets(grains, joints).tolist() == [0, 0, 1, 2, 2, 0]


def test_boot_fill_trend_slope_and_verdicts():
    """The held mass's least-squares slope over the last second against the feed (exact on a line):
    a boot keeping 3 kg/s of a 9.15 kg/s feed is filling, a flat one in balance, a short run too short."""
    t = np.linspace(0.0, 3.0, 301)
    feed = 9.15
    flat = np.where(t < 1.0, 2.0 + 2.0 * t, 4.0)
    rising = 1.0 + 3.0 * t
    r = sc.boot_fill_trend(t, rising, feed)
    assert r["growth_kg_per_s"] == pytest.approx(3.0, rel=1e-9)
    assert r["share_of_feed"] == pytest.approx(3.0 / feed, rel=1e-9) and r["verdict"] == "filling"
    assert sc.boot_fill_trend(t, flat, feed)["verdict"] == "in balance"
    assert sc.boot_fill_trend(t, 5.0 - 2.0 * t, feed)["verdict"] == "emptying"
    assert sc.boot_fill_trend(t, 1.0 + 1.0 * t, feed)["verdict"] == "filling"   # 1/9.15 = 0.11 of the feed
    assert sc.boot_fill_trend(t[:50], rising[:50], feed)["verdict"] == "too short"
    with pytest.raises(ValueError, match="held_kg"):
        sc.boot_fill_trend(t, rising[:-1], feed)


def test_boot_fill_trend_finds_the_chute_choking():
    """Fed mass rising at the 9.15 kg/s asked until 1.5 s, then at 3 kg/s (the stream backs up): the
    verdict is 'chute choked', the feed's slope 3 kg/s exactly, choked since the 1.5 s bin; a feed at
    the full rate is never choked."""
    t = np.linspace(0.0, 3.0, 301)
    feed = 9.15
    fed = np.where(t < 1.5, feed * t, feed * 1.5 + 3.0 * (t - 1.5))
    held = np.where(t < 1.5, 2.0 * t, 3.0)
    r = sc.boot_fill_trend(t, held, feed, fed_kg=fed)
    assert r["verdict"] == "chute choked"
    assert r["fed_in_kg_per_s"] == pytest.approx(3.0, rel=1e-9)
    assert r["choked_since_s"] == pytest.approx(1.5, abs=1e-9)
    full = sc.boot_fill_trend(t, held, feed, fed_kg=feed * t)
    assert full["choked_since_s"] is None and full["verdict"] == "in balance"
