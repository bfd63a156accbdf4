"""Neighbour list against brute force, wall geometry, size distributions and packing."""

import math

import numpy as np
import pytest

from dembody.engine import neighbours
from dembody.engine.walls import (
    WALL_CYLINDER_IN,
    WALL_CYLINDER_OUT,
    WALL_RECTANGLE,
    WallCylinder,
    WallRectangle,
    build_wall_arrays,
    wall_contact_geometry,
)
from dembody.particles.distributions import SizeSieve, SizeUniform
from dembody.particles.insertion import RegionBox, RegionCylinder, diameters_for_target, pack_region


@pytest.mark.parametrize("grouped", [False, True])
def test_verlet_list_equals_brute_force(rng, grouped):
    """Every pair closer than r_i + r_j + skin is listed exactly once, and nothing else; pairs of
    members of one multisphere grain (`clump` ids; here a grain of every four ids in the first
    half, the rest free) are never listed."""
    n = 400
    x = rng.random((n, 3)) * 0.05
    r = rng.uniform(0.001, 0.003, n)
    ids = rng.permutation(n).astype(np.int64)
    clump = np.where(ids < n // 2, ids // 4, -1) if grouped else np.full(n, -1, np.int64)
    skin = 0.0008
    origin, cell, dims = neighbours.grid_for(x, (2 * r.max() + skin) / neighbours.CELL_REACH)
    cells = neighbours.cell_indices(x, origin, cell, dims)
    order, start = neighbours.counting_sort(cells, np.ones(n, bool), int(np.prod(dims)))
    xs, rs, idss = x[order], r[order], ids[order]
    offsets, partners = neighbours.build_pairs(xs, rs, idss, clump[order], cells[order], start, dims, skin)
    listed = {(min(idss[i], idss[j]), max(idss[i], idss[j]))
              for i in range(n) for j in partners[offsets[i]:offsets[i + 1]]}
    assert len(listed) == len(partners)
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    cut = r[:, None] + r[None] + skin
    same = (clump[:, None] == clump[None]) & (clump[:, None] >= 0)
    brute = {(min(ids[i], ids[j]), max(ids[i], ids[j])) for i in range(n) for j in range(i + 1, n)
             if d[i, j] < cut[i, j] and not same[i, j]}
    assert listed == brute
    if grouped:
        assert any(d[i, j] < cut[i, j] and same[i, j] for i in range(n) for j in range(i + 1, n))
    # Owner is the smaller id.
    for i in range(n):
        assert np.all(idss[partners[offsets[i]:offsets[i + 1]]] > idss[i])


def test_rectangle_face_edge_and_corner_distances():
    w = build_wall_arrays([WallRectangle((0, 0, 0), (0, 0, 1), (1, 0, 0), 2.0, 1.0, "m")], lambda name: 0)
    # Face: straight above.
    ov, nx, ny, nz = wall_contact_geometry(WALL_RECTANGLE, w.geometry, 0, 0.3, 0.2, 0.05, 0.1)
    assert ov == pytest.approx(0.05) and (nx, ny, nz) == pytest.approx((0, 0, 1))
    # Edge at x = 1: normal points away from the edge.
    ov, nx, ny, nz = wall_contact_geometry(WALL_RECTANGLE, w.geometry, 0, 1.06, 0.0, 0.08, 0.2)
    assert ov == pytest.approx(0.2 - 0.1) and (nx, ny, nz) == pytest.approx((0.6, 0, 0.8))
    # Corner (1, 0.5, 0) from below.
    ov, nx, ny, nz = wall_contact_geometry(WALL_RECTANGLE, w.geometry, 0, 1.0 + 0.03, 0.5 + 0.04, -0.0, 0.1)
    assert ov == pytest.approx(0.05) and (nx, ny, nz) == pytest.approx((0.6, 0.8, 0))


def test_cylinder_inner_and_outer_distances():
    inner = build_wall_arrays([WallCylinder((0, 0, 0), (0, 0, 1), 1.0, "m", side="inner")], lambda name: 0)
    outer = build_wall_arrays([WallCylinder((0, 0, 0), (0, 0, 1), 1.0, "m", side="outer")], lambda name: 0)
    ov, nx, ny, nz = wall_contact_geometry(WALL_CYLINDER_IN, inner.geometry, 0, 0.0, 0.95, 3.0, 0.1)
    assert ov == pytest.approx(0.05) and (nx, ny, nz) == pytest.approx((0, -1, 0))
    ov, nx, ny, nz = wall_contact_geometry(WALL_CYLINDER_OUT, outer.geometry, 0, 1.05 / math.sqrt(2),
                                           1.05 / math.sqrt(2), 0.0, 0.1)
    assert ov == pytest.approx(0.05) and (nx, ny, nz) == pytest.approx((1 / math.sqrt(2), 1 / math.sqrt(2), 0))


def test_sieve_table_reproduces_mass_fractions(rng):
    """Sampled by number, the mass in each class matches its mass fraction (within 2 % absolute)."""
    classes = ((0.002, 0.003, 0.2), (0.003, 0.005, 0.5), (0.005, 0.006, 0.3))
    d = SizeSieve(classes).sample(rng, 200_000)
    mass = d ** 3
    for lo, hi, frac in classes:
        share = mass[(d >= lo) & (d < hi)].sum() / mass.sum()
        assert share == pytest.approx(frac, abs=0.02)


def test_packing_has_no_overlap_and_stays_inside(rng):
    region = RegionCylinder((0.0, 0.0), 0.03, 0.0, 0.1)
    d = diameters_for_target(SizeUniform(0.003, 0.006), rng, 1350.0, count=800)
    x = pack_region(region, d, seed=4, existing_positions=np.zeros((0, 3)), existing_radii=np.zeros(0))
    r = d / 2
    dist = np.linalg.norm(x[:, None] - x[None], axis=2) + np.eye(len(r))
    assert np.all(dist >= (r[:, None] + r[None]) * (1 - 1e-12) - np.eye(len(r)) * 10)
    assert np.all(np.hypot(x[:, 0], x[:, 1]) + r <= 0.03 + 1e-12)
    assert np.all(x[:, 2] - r >= -1e-12) and np.all(x[:, 2] + r <= 0.1 + 1e-12)


def test_fill_height_and_mass_targets(rng):
    """fill_height: solid volume = packing fraction x area x height; mass: total mass reaches the target."""
    region = RegionBox((0, 0, 0), (0.1, 0.1, 0.5))
    d = diameters_for_target(SizeUniform(0.004, 0.004), rng, 1000.0, fill_height=0.05, region=region)
    solid = np.sum(np.pi / 6 * d ** 3)
    assert solid == pytest.approx(0.6 * 0.01 * 0.05, rel=0.01)
    d = diameters_for_target(SizeUniform(0.003, 0.005), rng, 1350.0, mass=0.2)
    assert np.sum(1350.0 * np.pi / 6 * d ** 3) == pytest.approx(0.2, rel=0.01)


def test_overfull_region_is_refused_clearly():
    region = RegionBox((0, 0, 0), (0.02, 0.02, 0.02))
    with pytest.raises(ValueError, match="placed only"):
        pack_region(region, np.full(2000, 0.004), seed=1, existing_positions=np.zeros((0, 3)),
                    existing_radii=np.zeros(0))


def test_permute_rows_equals_numpy_fancy_indexing():
    """`permute_rows` (the rebuild's compiled gather) gives array[:k] = array[order] for each dtype and
    trailing shape the engine permutes, and leaves the rows beyond k alone; a non-contiguous view is
    permuted too."""
    from dembody.particles.state import permute_rows
    rng = np.random.default_rng(3)
    order = rng.permutation(50)[:40]
    for shape, dtype in (((50, 3), np.float64), ((50,), np.int32), ((50,), np.int64), ((50, 4, 6), np.float64),
                         ((50, 4), np.uint8), ((50, 0, 6), np.float64)):
        a = (rng.normal(size=shape) * 100).astype(dtype)
        want = a.copy()
        want[:40] = a[order]
        permute_rows(a, order)
        assert np.array_equal(a, want), (shape, dtype)
    base = rng.normal(size=(50, 6))
    view, want = base[:, ::2], base[:, ::2].copy()
    want[:40] = want[order]
    permute_rows(view, order)
    assert np.array_equal(base[:, ::2], want)


def test_inside_box_matches_numpy():
    """`neighbours.inside_box` (the rebuild's domain test and grid box in one pass) equals numpy's
    mask and min/max, with points on the boundary (kept), outside and NaN (dropped)."""
    rng = np.random.default_rng(4)
    x = rng.uniform(-1.2, 1.2, size=(500, 3))
    x[0] = [1.0, -1.0, 0.3]        # on the boundary
    x[1, 2] = np.nan
    lo, hi = np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0])
    inside, box_lo, box_hi = neighbours.inside_box(x, lo, hi)
    want = np.all((x >= lo) & (x <= hi), axis=1)
    assert np.array_equal(inside, want) and inside[0] and not inside[1]
    assert np.array_equal(box_lo, x[want].min(axis=0)) and np.array_equal(box_hi, x[want].max(axis=0))
    origin, cell, dims = neighbours.grid_for_box(box_lo, box_hi, int(want.sum()), 0.1)
    o2, c2, d2 = neighbours.grid_for(x[want], 0.1)
    assert np.array_equal(origin, o2) and cell == c2 and np.array_equal(dims, d2)
