"""Boot housing around the tail drum (issue 18 foundation): geometry, clearances, chute, feed region,
removal height, meshes and bad input. Pure numpy, no DEM run."""

import math
import warnings

import numpy as np
import pytest

from dembody.elevator.boot import BootParams, build_boot, convex_hull_2d, points_to_polyline_distance, removal_height
from dembody.elevator.trajectory import smoothed_elevator_trajectory
from dembody.geometry.bucket import BucketGeometry

R_T = 0.205


@pytest.fixture(scope="module")
def boot():
    return build_boot()


@pytest.fixture(scope="module")
def boot_loaded():
    return build_boot(BootParams(feed_side="loaded"))


@pytest.fixture(scope="module")
def boot_clothoid():
    return build_boot(trajectory=smoothed_elevator_trajectory(R_T, 5.5, 0.15))


def _swept(b, ds=0.002):
    """Bucket outline points of poses every ds over the whole boot, with the pitching allowance."""
    s = np.arange(b.s_top[0] - 0.1, b.s_top[1] + 0.1, ds)
    return b.bucket_points(s).reshape(-1, 2)


def _normals(mesh):
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    return n / np.linalg.norm(n, axis=1)[:, None], (a + b + c) / 3.0


def _inside(points, polygon):
    """Even-odd ray casting: points [n, 2] inside the closed polygon [m, 2]."""
    x, z = points[:, 0:1], points[:, 1:2]
    a, b = polygon, np.roll(polygon, -1, axis=0)
    crosses = ((a[None, :, 1] > z) != (b[None, :, 1] > z))
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = a[None, :, 0] + (z - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (b[None, :, 1] - a[None, :, 1])
    return (np.sum(crosses & (x < x_at), axis=1) % 2) == 1


def _check_orientation(mesh):
    """Every edge in at most two triangles, and no directed edge twice (consistent normals)."""
    t = mesh.triangles
    directed = np.r_[t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]
    assert len(np.unique(directed, axis=0)) == len(directed), f"{mesh.name}: inconsistent orientation"
    _, counts = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
    assert counts.max() <= 2, f"{mesh.name}: an edge in {counts.max()} triangles"


def test_envelope_offset_matches_the_circle_by_hand(boot):
    """On the drum of radius r_T a bucket point (x_b along the tangent, z_b along the normal),
    pitched by delta, lies at |(x', r_T + z')| from the centre: the largest over the outline and
    delta = +-1 deg, minus r_T, is E (0.1109 m, more than the projection e1 = 0.106 m: the rim's
    front corner swings out on the drum)."""
    hull = boot.outline_body
    best = 0.0
    for d in np.radians([-1.0, 0.0, 1.0]):
        x = hull[:, 0] * math.cos(d) + hull[:, 1] * math.sin(d)
        z = -hull[:, 0] * math.sin(d) + hull[:, 1] * math.cos(d)
        best = max(best, float(np.max(np.hypot(x, R_T + z))) - R_T)
    assert boot.envelope_offset_m == pytest.approx(best, abs=1e-5)
    assert boot.envelope_offset_m > BucketGeometry().projection_m


def test_outline_is_the_bucket_section():
    """The outline spans the bucket: back plate on the belt (z_body = 0) to the projection e1, from
    the bottom (mount height behind the joint) to the rim (h - mount ahead)."""
    b = build_boot()
    g = BucketGeometry()
    m = g.resolved_mount_height()
    lo, hi = b.outline_body.min(axis=0), b.outline_body.max(axis=0)
    assert lo[0] == pytest.approx(-m, abs=1e-9) and hi[0] == pytest.approx(g.height_m - m, abs=1e-9)
    assert lo[1] == pytest.approx(0.0, abs=1e-9) and hi[1] == pytest.approx(g.projection_m, abs=1e-9)
    square = convex_hull_2d(np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]]))
    assert len(square) == 4


@pytest.mark.parametrize("which", ["boot", "boot_loaded", "boot_clothoid"])
def test_bucket_path_clear_of_every_wall_by_the_clearance(which, request):
    """Every bucket point on its way through the boot keeps at least the clearance (0.03 m) from the
    strand walls, the floor, and min_chute_gap_m from the chute (sampled at 2 mm; chords of the
    3-deg wall polyline lose < 0.2 mm)."""
    b = request.getfixturevalue(which)
    pts = _swept(b)
    p = b.params
    for wall in (b.lower_wall, b.upper_wall):
        assert points_to_polyline_distance(pts, wall).min() >= min(p.wall_clearance_m, p.floor_clearance_m) - 2e-4
    assert points_to_polyline_distance(pts, b.chute_floor).min() >= p.min_chute_gap_m
    # inside the housing: every point below the wall top lies inside the side-wall outline
    below = pts[pts[:, 1] < b.wall_top_m - 1e-3]
    assert len(below) > 1000 and np.all(_inside(below, b.side_outline()))
    assert pts[:, 1].min() >= b.lower_wall[:, 1].min() + p.floor_clearance_m - 2e-4
    # the bucket width fits between the side walls with the side clearance
    assert b.inner_half_width_m - 0.5 * p.bucket.width_m == pytest.approx(p.side_clearance_m)


def test_walls_follow_the_belt_line(boot_clothoid, boot):
    """The wall is the offset of the belt line by E + clearance, for the circular and the clothoid
    belt line (distance of each wall vertex to the belt polyline)."""
    for b in (boot, boot_clothoid):
        line = b.belt_point(np.linspace(b.s_top[0] - 0.2, b.s_top[1] + 0.2, 20001))
        d = points_to_polyline_distance(b.lower_wall, line)
        expect = b.envelope_offset_m + b.params.wall_clearance_m
        assert np.allclose(d, expect, atol=2e-5)
    # circular boot: the strand walls are vertical at x = +-(r_T + E + c), the floor an arc about the centre
    r_wall = R_T + boot.envelope_offset_m + boot.params.wall_clearance_m
    straight = boot.lower_wall[boot.lower_wall[:, 1] > 1e-9]
    assert np.allclose(np.abs(straight[:, 0]), r_wall, atol=1e-9)
    trough = boot.lower_wall[boot.lower_wall[:, 1] < -1e-9]
    assert np.allclose(np.hypot(trough[:, 0], trough[:, 1]), r_wall, atol=1e-9)
    # the clothoid's lowest point is (0, -r_T) (variant I keeps the drum)
    assert boot_clothoid.belt_point(0.0) == pytest.approx([0.0, -R_T], abs=1e-8)


def test_floor_clearance_is_its_own_parameter():
    """A deeper floor moves the lowest wall point down by the difference, the strand walls stay."""
    b = build_boot(BootParams(floor_clearance_m=0.06))
    r = R_T + b.envelope_offset_m
    assert b.lower_wall[:, 1].min() == pytest.approx(-(r + 0.06), abs=1e-9)
    straight = b.lower_wall[b.lower_wall[:, 1] > 1e-9]
    assert np.allclose(np.abs(straight[:, 0]), r + 0.03, atol=1e-9)


def test_chute_on_the_chosen_strand_outside_the_envelope(boot, boot_loaded):
    """Return feed: chute at x > 0 (the down-going strand), loaded feed: x < 0; the outlet on the
    wall at the outlet height, the floor rising outward at the chute angle, every chute point outside
    the wall line."""
    for b, sign in ((boot, 1.0), (boot_loaded, -1.0)):
        p = b.params
        x_wall = R_T + b.envelope_offset_m + p.wall_clearance_m
        assert b.chute_outlet == pytest.approx([sign * x_wall, p.chute_outlet_height_m], abs=1e-9)
        d = b.chute_inlet - b.chute_outlet
        assert math.degrees(math.atan2(d[1], abs(d[0]))) == pytest.approx(p.chute_angle_deg)
        assert np.linalg.norm(d) == pytest.approx(p.chute_length_m)
        assert np.all(sign * b.chute_floor[:, 0] >= x_wall - 1e-12)
        assert b.chute_gap_m >= p.wall_clearance_m - 1e-3


def test_meshes_consistent_normals_towards_the_grains(boot, boot_loaded):
    """Each mesh part: no edge in more than two triangles, consistent orientation; walls and floor
    face the belt (towards the drum centre), the chute floor faces up, side walls inwards, the belt
    outwards. The welded housing (walls, chute, side walls) is consistently oriented too."""
    for b in (boot, boot_loaded):
        parts = b.meshes()
        for name, mesh in parts.items():
            _check_orientation(mesh)
            n, c = _normals(mesh)
            if name in ("boot_lower_wall", "boot_upper_wall"):
                assert np.all(np.einsum("ij,ij->i", n[:, [0, 2]], -c[:, [0, 2]]) > 0.0), name
                assert np.all(np.abs(n[:, 1]) < 1e-12)
            elif name == "boot_belt":
                assert np.all(np.einsum("ij,ij->i", n[:, [0, 2]], c[:, [0, 2]]) > 0.0)
            elif name == "boot_chute":
                assert np.all(n[:, 2] > 0.0)
            else:
                assert np.allclose(n[:, 1], -np.sign(c[:, 1])), name
        _check_orientation(b.housing_mesh(include_side_walls=True))
        # side walls sit at +-(b/2 + side clearance), the belt band at +-belt width / 2
        assert parts["boot_side_plus_y"].vertices[:, 1] == pytest.approx(b.inner_half_width_m)
        assert np.abs(parts["boot_belt"].vertices[:, 1]).max() == pytest.approx(0.5 * b.params.belt_width_m)


def test_side_wall_planes(boot):
    """The analytic side walls: planes y = +-w with inward normals."""
    walls = boot.side_walls("steel")
    assert [w.point[1] for w in walls] == [boot.inner_half_width_m, -boot.inner_half_width_m]
    assert [w.normal[1] for w in walls] == [-1.0, 1.0]


def test_feed_region_box_velocity_and_speed(boot, boot_loaded):
    """The feed box lies outside the housing wall over the chute floor (above it by the gap), inside
    the width; the velocity points down the chute; its speed is that of a grain sliding from the
    inlet, sqrt(2 g l (sin a - mu cos a)), computed here by hand for the defaults."""
    a = math.radians(55.0)
    u_mid = 0.006 + 0.03
    run = 0.30 - u_mid / math.cos(a)
    v_hand = math.sqrt(2 * 9.81 * run * (math.sin(a) - 0.377 * math.cos(a)))
    for b, sign in ((boot, 1.0), (boot_loaded, -1.0)):
        fr = b.feed_region(4.6)
        lo, hi = np.array(fr.lower), np.array(fr.upper)
        x_wall = abs(b.chute_outlet[0])
        assert np.all(sign * np.r_[lo[0], hi[0]] > x_wall)
        far = max(sign * lo[0], sign * hi[0]) - x_wall
        assert lo[2] == pytest.approx(b.chute_outlet[1] + far * math.tan(a) + 0.006)
        assert hi[2] - lo[2] == pytest.approx(0.06)
        assert hi[1] == pytest.approx(b.inner_half_width_m - 0.006) and lo[1] == pytest.approx(-hi[1])
        assert fr.speed_m_per_s == pytest.approx(v_hand, rel=1e-12)
        assert fr.velocity[2] < 0.0 and sign * fr.velocity[0] < 0.0      # down and towards the strand
        assert fr.velocity[2] / abs(fr.velocity[0]) == pytest.approx(-math.tan(a))
        assert fr.mass_flow_kg_per_s == 4.6 and fr.feed_side == b.params.feed_side
        assert fr.to_dict()["speed_m_per_s"] == pytest.approx(v_hand)
    assert build_boot(BootParams(feed_speed_m_per_s=2.0)).feed_region(1.0).speed_m_per_s == pytest.approx(2.0)


def test_feed_region_checks_the_feed(boot):
    """An overload warns with the capacity, a speed <= 0 or a negative flow raises."""
    with pytest.warns(RuntimeWarning, match=r"2\.34\d* kg/s"):
        boot.feed_region(9.15, belt_speed_m_per_s=0.53)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        boot.feed_region(9.15, belt_speed_m_per_s=4.22)        # Table 5-2: fine
    with pytest.raises(ValueError, match="belt_speed_m_per_s"):
        boot.feed_region(1.15, belt_speed_m_per_s=0.0)
    with pytest.raises(ValueError, match="mass_flow_kg_per_s"):
        boot.feed_region(-1.0)


def test_removal_height_and_classification(boot):
    """Removal height = joint height at s = 1.5 m on the straight (1.5 - pi r_T / 2 above the drum
    centre) + the rim ahead of the joint (h - mount) + 0.05 m; the walls reach 0.1 m higher.
    Grains above it on the loaded side are 'lifted', on the return side 'elsewhere'."""
    g = BucketGeometry()
    expect = (1.5 - 0.5 * math.pi * R_T) + (g.height_m - g.resolved_mount_height()) + 0.05
    assert removal_height(boot) == pytest.approx(expect, abs=1e-9)
    assert boot.wall_top_m == pytest.approx(expect + 0.1)
    assert boot.lower_wall[:, 1].max() == pytest.approx(boot.wall_top_m, abs=1e-9)
    pts = np.array([[-0.25, 0.0, expect + 0.01], [-0.25, 0.0, expect - 0.01], [0.25, 0.0, expect + 0.01],
                    [-0.25, 0.2, 0.5]])
    lifted, elsewhere = boot.removed(pts)
    assert lifted.tolist() == [True, False, False, False]
    assert elsewhere.tolist() == [False, False, True, True]


def test_path_coordinate_and_projection(boot):
    """s_boot = 0 at (0, -r_T); the tangent points at -+pi r_T / 2; projection of points on the
    strands gives their height plus the quarter arc."""
    assert boot.belt_point(0.0) == pytest.approx([0.0, -R_T], abs=1e-12)
    assert boot.belt_point(0.5 * math.pi * R_T) == pytest.approx([-R_T, 0.0], abs=1e-12)
    assert boot.belt_point(-0.5 * math.pi * R_T) == pytest.approx([R_T, 0.0], abs=1e-12)
    s = boot.project(np.array([[-0.3, 0.7], [0.3, 0.4]]))
    assert s == pytest.approx([0.7 + 0.5 * math.pi * R_T, -(0.4 + 0.5 * math.pi * R_T)], abs=1e-3)
    v = boot.belt_surface_velocity(np.array([[-0.3, 0.7]]), 4.22)
    assert v[0] == pytest.approx([0.0, 4.22], abs=1e-9)


@pytest.mark.parametrize("changes, field", [
    ({"feed_side": "side"}, "feed_side"),
    ({"wall_clearance_m": 0.0}, "wall_clearance_m"),
    ({"floor_clearance_m": -0.01}, "floor_clearance_m"),
    ({"side_clearance_m": 0.0}, "side_clearance_m"),
    ({"min_chute_gap_m": 0.0}, "min_chute_gap_m"),
    ({"chute_angle_deg": 15.0}, "chute_angle_deg"),
    ({"chute_angle_deg": float("nan")}, "chute_angle_deg"),
    ({"belt_width_m": 0.3}, "belt_width_m"),
    ({"chute_lip_protrusion_m": -0.01}, "chute_lip_protrusion_m"),
])
def test_bad_parameters_raise_with_the_field(changes, field):
    with pytest.raises(ValueError, match=field) as err:
        BootParams(**changes)
    assert "allowed" in str(err.value)


def test_chute_into_the_bucket_path_raises():
    """A lip protruding 0.06 m along the floor reaches 0.034 m into the 0.03 m clearance: it would
    cut the bucket path; the error names the field, the value, the gap and the allowed range, and
    that range holds (99 % of it builds, 102 % raises)."""
    with pytest.raises(ValueError, match=r"chute_lip_protrusion_m = 0\.06 .*bucket path") as err:
        build_boot(BootParams(chute_lip_protrusion_m=0.06))
    assert "min_chute_gap_m = 0.012" in str(err.value)
    allowed = float(str(err.value).split("allowed: 0 ... ")[1].split(" m")[0])
    ok = build_boot(BootParams(chute_lip_protrusion_m=0.99 * allowed))   # just inside: builds
    assert ok.chute_gap_m >= 0.012
    assert ok.chute_lip[0] < ok.chute_outlet[0]
    with pytest.raises(ValueError, match="chute_lip_protrusion_m"):
        build_boot(BootParams(chute_lip_protrusion_m=1.02 * allowed))


def test_chute_above_the_housing_raises():
    with pytest.raises(ValueError, match="chute_outlet_height_m"):
        build_boot(BootParams(chute_outlet_height_m=1.3))


def test_to_dict_is_plain(boot):
    import json
    d = json.loads(json.dumps(boot.to_dict()))
    assert d["params"]["feed_side"] == "return"
    assert d["envelope_offset_m"] == pytest.approx(boot.envelope_offset_m)
    lo, hi = boot.bounds()
    assert lo[2] < boot.lower_wall[:, 1].min() and hi[2] > boot.wall_top_m
