"""Wall surfaces for ParaView: planes clipped to the domain box, spinning cylinders, moved walls."""

import numpy as np
import pytest

from dembody.engine.walls import WallCylinder, WallMotion, WallPlane
from dembody.io.wall_surfaces import CYLINDER_SEGMENTS, plane_polygon_in_box, wall_surfaces


def polygon_area(corners: np.ndarray) -> float:
    return 0.5 * float(np.linalg.norm(sum(np.cross(corners[k], corners[(k + 1) % len(corners)])
                                          for k in range(len(corners)))))


def test_diagonal_plane_cuts_the_unit_cube_in_a_regular_hexagon():
    corners = plane_polygon_in_box((0.5, 0.5, 0.5), (1.0, 1.0, 1.0), (0, 0, 0), (1, 1, 1))
    assert len(corners) == 6
    np.testing.assert_allclose(corners.sum(axis=1), 1.5)  # on the plane
    assert np.all((corners >= -1e-12) & (corners <= 1 + 1e-12))
    side = 1.0 / np.sqrt(2.0)  # the hexagon's side: half a face diagonal
    assert polygon_area(corners) == pytest.approx(1.5 * np.sqrt(3.0) * side**2, rel=1e-12)


def test_plane_outside_the_box_gives_no_polygon_and_a_floor_gives_the_whole_face():
    assert plane_polygon_in_box((0, 0, 2.0), (0, 0, 1), (0, 0, 0), (1, 2, 1)).shape == (0, 3)
    floor = plane_polygon_in_box((0, 0, 0), (0, 0, 1), (0, 0, 0), (1, 2, 1))
    assert len(floor) == 4 and polygon_area(floor) == pytest.approx(2.0)


def test_moving_plane_and_spinning_cylinder_at_a_time():
    walls = [WallPlane((0, 0, 0.1), (0, 0, 1), "steel", WallMotion(velocity=(0, 0, 0.2), start=0.5), "floor"),
             WallCylinder((0, 0, 0), (0, 0, 1), 0.3, "steel", axial_min=0.0, axial_max=0.4,
                          motion=WallMotion(angular_velocity=2.0, end=1.0), name="mantle")]
    s0 = wall_surfaces(walls, lambda name: 3, ((-1, -1, -1), (1, 1, 1)), 0.0)
    s1 = wall_surfaces(walls, lambda name: 3, ((-1, -1, -1), (1, 1, 1)), 2.0)
    assert s0.names == ["floor", "mantle"] and set(s0.material) == {3}
    floor1 = s1.points[np.unique(s1.triangles[s1.wall_id == 0])]
    np.testing.assert_allclose(floor1[:, 2], 0.1 + 0.2 * 1.5)  # moved from 0.5 s to 2 s
    assert np.sum(s1.wall_id == 1) == 2 * CYLINDER_SEGMENTS
    ring0 = s0.points[np.unique(s0.triangles[s0.wall_id == 1])]
    ring1 = s1.points[np.unique(s1.triangles[s1.wall_id == 1])]
    turned = np.arctan2(ring1[:, 1], ring1[:, 0]) - np.arctan2(ring0[:, 1], ring0[:, 0])
    np.testing.assert_allclose(np.mod(turned + np.pi, 2 * np.pi) - np.pi, 2.0, atol=1e-12)  # 2 rad/s until 1 s
    assert ring1[:, 2].min() == 0.0 and ring1[:, 2].max() == pytest.approx(0.4)
