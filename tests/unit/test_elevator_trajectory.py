"""Belt trajectory of the elevator (docs/reference_dissertation.md section 7, Fig. 5-5): geometry checks."""

import math

import numpy as np
import pytest

from dembody.elevator.description import ElevatorDescription
from dembody.elevator.trajectory import Arc, Line, Trajectory, elevator_trajectory

R, H = 0.205, 5.5


def stadium_distance(p, r=R, h=H):
    """Distance of points (x, z) to the belt line, computed independently of the trajectory code."""
    x, z = p[..., 0], p[..., 1]
    d = np.full(x.shape, np.inf)
    straight = (z >= 0.0) & (z <= h)
    d = np.where(straight, np.minimum(d, np.abs(np.abs(x) - r)), d)
    d = np.where(z <= 0.0, np.minimum(d, np.abs(np.hypot(x, z) - r)), d)
    d = np.where(z >= h, np.minimum(d, np.abs(np.hypot(x, z - h) - r)), d)
    return d


def test_length_is_2h_plus_2_pi_r():
    """Belt length = 2 H + 2 pi r_T = 12.288 m for the test elevator, the same as
    ElevatorDescription.belt_length_m."""
    tr = elevator_trajectory(R, H)
    assert tr.length == pytest.approx(2 * H + 2 * math.pi * R, rel=1e-14)
    assert tr.length == pytest.approx(ElevatorDescription().belt_length_m, rel=1e-14)


def test_bucket_count_times_pitch_within_one_pitch():
    """89 buckets x 0.138 m = 12.282 m vs belt length 12.288 m: within one pitch."""
    tr = elevator_trajectory(R, H)
    assert abs(89 * 0.138 - tr.length) < 0.138
    assert 89 * 0.138 <= tr.length


def test_points_on_the_curve_and_state_machine_order():
    """Every point(s) lies on the stadium (distance < 1e-12 m); the states run tail arc -> up
    straight -> head arc -> down straight; the tail-drum bottom is (0, -r_T)."""
    tr = elevator_trajectory(R, H)
    s = np.linspace(-tr.length, 2 * tr.length, 20001)
    assert np.max(stadium_distance(tr.point(s))) < 1e-12
    assert tr.names == ["tail_arc", "up_straight", "head_arc", "down_straight"]
    bounds = [0.0, math.pi * R, math.pi * R + H, 2 * math.pi * R + H]
    for i, b in enumerate(bounds):
        assert tr.segment_at(b + 1e-9) == i
    assert np.allclose(tr.point(tr.s_tail_bottom), [0.0, -R], atol=1e-15)
    assert np.allclose(tr.point(0.0), [R, 0.0]) and np.allclose(tr.point(bounds[2]), [-R, H])


def test_tangent_is_derivative_of_point_and_curvature():
    """tangent(s) = d point/ds (central differences), unit length; curvature = 1/r_T on the drums,
    0 on the straights; the normal points away from the drum centre on the drums."""
    tr = elevator_trajectory(R, H)
    s = np.linspace(0.01, tr.length - 0.01, 997)
    s = s[np.min(np.abs(s[:, None] - tr.starts[None, :]), axis=1) > 1e-5]  # not across a kink
    e = 1e-6
    fd = (tr.point(s + e) - tr.point(s - e)) / (2 * e)
    t = tr.tangent(s)
    assert np.max(np.abs(fd - t)) < 1e-8
    assert np.allclose(np.linalg.norm(t, axis=-1), 1.0)
    seg = tr.segment_at(s)
    kap = tr.curvature(s)
    assert np.allclose(kap[(seg == 0) | (seg == 2)], 1 / R) and np.all(kap[(seg == 1) | (seg == 3)] == 0)
    tail = s[seg == 0]
    assert np.allclose(tr.point(tail) + 0.0, R * tr.normal(tail), atol=1e-14)   # centre (0, 0)
    assert np.allclose(tr.curvature_jumps, [1 / R, -1 / R, 1 / R, -1 / R])


def test_vectorised_shapes():
    """point/tangent take arrays of any shape; angle is unwrapped (2 pi over a lap)."""
    tr = elevator_trajectory(R, H)
    s = np.zeros((3, 4))
    assert tr.point(s).shape == (3, 4, 2) and tr.curvature(s).shape == (3, 4)
    assert tr.angle(tr.length - 1e-12) - tr.angle(0.0) == pytest.approx(2 * math.pi)


def test_bad_input_names_field_value_and_range():
    """r_t <= 0 and axis_distance <= 2 r_t are refused with the field, the value and the range;
    an open chain of segments is refused."""
    with pytest.raises(ValueError, match=r"r_t = -0.1 m .*allowed: finite, > 0"):
        elevator_trajectory(-0.1, H)
    with pytest.raises(ValueError, match=r"axis_distance = 0.3 m .*> 2 r_t = 0.41"):
        elevator_trajectory(R, 0.3)
    with pytest.raises(ValueError, match="closed"):
        Trajectory([Line("a", (0.0, 0.0), 0.0, 1.0), Arc("b", (1.0, 0.0), 0.0, 1.0, 1.0)])


def test_clothoid_transitions_close_with_continuous_curvature():
    """smoothed_elevator_trajectory: 8 segments, closed with a continuous tangent (checked by the
    constructor), no curvature jumps, clothoid tangent = d point/ds, curvature 0 -> 1/r_T linear
    over the transition length, the arc about the drum centre (0, 0) at radius r_T."""
    from dembody.elevator.trajectory import Clothoid, smoothed_elevator_trajectory
    tr = smoothed_elevator_trajectory(R, H, 0.1)
    assert len(tr.segments) == 8 and np.allclose(tr.curvature_jumps, 0.0, atol=1e-12)
    c = tr.segments[0]
    assert isinstance(c, Clothoid)
    u = np.linspace(1e-3, 0.1 - 1e-3, 50)
    e = 1e-6
    fd = (c.point(u + e) - c.point(u - e)) / (2 * e)
    assert np.max(np.abs(fd - np.stack([np.cos(c.angle(u)), -np.sin(c.angle(u))], -1))) < 1e-8
    assert c.end_angle - c.angle0 == pytest.approx(0.1 / (2 * R))        # tau = L / (2 R), Eq. 138
    arc = tr.segments[1]
    assert np.allclose(arc.centre, [0.0, 0.0], atol=1e-12)
    assert np.allclose(tr.curvature(tr.starts[1] + 0.01), 1 / R)
    assert tr.curvature_rate(0.05) == pytest.approx(1 / R / 0.1)
    with pytest.raises(ValueError, match=r"transition_length = 1.0 m .*pi r_t"):
        smoothed_elevator_trajectory(R, H, 1.0)
