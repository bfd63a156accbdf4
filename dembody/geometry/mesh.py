"""Triangle meshes: STL in and out (numpy-stl), checks on load, topology, and generated primitives.

A `TriangleMesh` holds welded vertices [V, 3] (m) and triangles [T, 3] (vertex indices), plus the
edge topology the contact detection needs to avoid counting a sphere twice where it touches an edge
or vertex shared by neighbouring triangles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

MAX_EXTENT = 1.0e4   # m: a mesh larger than this is almost surely in the wrong unit
MIN_EXTENT = 1.0e-6  # m


class MeshError(ValueError):
    """A mesh that cannot be used; the message says which file or mesh and why."""


@dataclass
class TriangleMesh:
    """Welded triangle mesh in its own (body) frame [m]. `surface_velocity` [T, 3] (m/s, optional):
    the velocity of each triangle's surface material on top of the body's motion, in the plane of
    the triangle (a conveyor belt whose band stays in place: the grains feel it in the friction
    only); None means at rest. The engine takes it in the world frame: give it to bodies that do
    not rotate."""

    vertices: np.ndarray
    triangles: np.ndarray
    name: str = "mesh"
    surface_velocity: np.ndarray | None = None
    edges: np.ndarray = field(init=False, repr=False)          # [E, 2] vertex indices
    triangle_edges: np.ndarray = field(init=False, repr=False)  # [T, 3] edge of (v0,v1), (v1,v2), (v2,v0)

    def __post_init__(self) -> None:
        self.vertices = np.ascontiguousarray(self.vertices, dtype=np.float64).reshape(-1, 3)
        self.triangles = np.ascontiguousarray(self.triangles, dtype=np.int64).reshape(-1, 3)
        validate(self.vertices, self.triangles, self.name)
        if self.surface_velocity is not None:
            sv = np.ascontiguousarray(self.surface_velocity, dtype=np.float64)
            if sv.shape != (len(self.triangles), 3) or not np.all(np.isfinite(sv)):
                raise ValueError(f"mesh {self.name!r}: surface_velocity has shape {sv.shape}; allowed: finite "
                                 f"values, one (vx, vy, vz) per triangle, shape ({len(self.triangles)}, 3)")
            self.surface_velocity = sv
        pairs = np.sort(np.stack([self.triangles[:, [0, 1]], self.triangles[:, [1, 2]], self.triangles[:, [2, 0]]],
                                 axis=1).reshape(-1, 2), axis=1)
        self.edges, inverse = np.unique(pairs, axis=0, return_inverse=True)
        self.triangle_edges = inverse.reshape(-1, 3).astype(np.int64)

    @property
    def triangle_count(self) -> int:
        """Number of triangles."""
        return len(self.triangles)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned bounds (lower, upper) [m]."""
        return self.vertices.min(axis=0), self.vertices.max(axis=0)

    def area(self) -> float:
        """Surface area [m^2]."""
        a, b, c = (self.vertices[self.triangles[:, k]] for k in range(3))
        return float(0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())

    def transformed(self, rotation: np.ndarray | None = None, translation=(0.0, 0.0, 0.0),
                    name: str | None = None) -> "TriangleMesh":
        """A copy with vertices x -> R x + t."""
        v = self.vertices if rotation is None else self.vertices @ np.asarray(rotation, float).T
        sv = self.surface_velocity
        if sv is not None and rotation is not None:
            sv = sv @ np.asarray(rotation, float).T
        return TriangleMesh(v + np.asarray(translation, float), self.triangles.copy(), name or self.name,
                            None if sv is None else sv.copy())

    def surface_velocities(self) -> np.ndarray:
        """`surface_velocity`, or zeros [T, 3] (m/s) for a surface at rest."""
        return self.surface_velocity if self.surface_velocity is not None else np.zeros((len(self.triangles), 3))

    def save_stl(self, path: str | Path, binary: bool = True) -> None:
        """Write the mesh as an STL file [m]."""
        from stl import Mode
        from stl import mesh as stl_mesh

        data = np.zeros(len(self.triangles), dtype=stl_mesh.Mesh.dtype)
        data["vectors"] = self.vertices[self.triangles]
        m = stl_mesh.Mesh(data, remove_empty_areas=False)
        m.update_normals()
        m.save(str(path), mode=Mode.BINARY if binary else Mode.ASCII)


def polygon_centroid(polygon: np.ndarray) -> tuple[float, np.ndarray]:
    """(signed area [m^2], positive when counter-clockwise; area centroid [m], shape (2,)) of a closed
    plane polygon given by its nodes [m], shape (n, 2), from the shoelace sums."""
    x, z = polygon[:, 0], polygon[:, 1]
    x1, z1 = np.roll(x, -1), np.roll(z, -1)
    cr = x * z1 - x1 * z
    area = 0.5 * cr.sum()
    return area, np.array([((x + x1) * cr).sum(), ((z + z1) * cr).sum()]) / (6.0 * area)


def validate(vertices: np.ndarray, triangles: np.ndarray, name: str) -> None:
    """Refuse empty meshes, non-finite vertices, bad indices, degenerate triangles and absurd sizes."""
    if len(triangles) == 0:
        raise MeshError(f"mesh '{name}': no triangles")
    if not np.all(np.isfinite(vertices)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(vertices), axis=1))[0])
        raise MeshError(f"mesh '{name}': vertex {bad} = {vertices[bad].tolist()} is not finite")
    if triangles.min() < 0 or triangles.max() >= len(vertices):
        raise MeshError(f"mesh '{name}': triangle vertex index out of range 0..{len(vertices) - 1}")
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    doubled_area = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    longest = np.max(np.stack([np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1),
                               np.linalg.norm(a - c, axis=1)]), axis=0)
    degenerate = doubled_area <= 1e-10 * np.maximum(longest, 1e-300) ** 2
    if degenerate.any():
        k = int(np.flatnonzero(degenerate)[0])
        raise MeshError(f"mesh '{name}': triangle {k} is degenerate (zero area; {int(degenerate.sum())} such "
                        "triangles); repair the mesh")
    extent = float(np.max(vertices.max(axis=0) - vertices.min(axis=0)))
    if not (MIN_EXTENT <= extent <= MAX_EXTENT):
        raise MeshError(f"mesh '{name}': size {extent:.3g} m is outside {MIN_EXTENT:g} ... {MAX_EXTENT:g} m; "
                        "is the unit scale right (e.g. scale: 0.001 for mm)?")


def weld(corners: np.ndarray, tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """Merge triangle corners [T, 3, 3] closer than `tolerance` [m]: (vertices, triangles)."""
    flat = corners.reshape(-1, 3)
    keys = np.round(flat / tolerance).astype(np.int64)
    unique_keys, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    return flat[first], inverse.reshape(-1, 3)


STL_HEADER_BYTES = 84   # 80-byte header and the uint32 triangle count of a binary STL
STL_TRIANGLE_BYTES = 50  # normal, three corners (12 float32) and the attribute count


def _is_text(head: bytes) -> bool:
    return all(32 <= c < 127 or c in (9, 10, 13) for c in head)


def _is_ascii_stl(head: bytes) -> bool:
    # "solid" opens ASCII files, but some exporters also start a binary header with it: an ASCII
    # file's first bytes are all printable text.
    return head.lstrip().lower().startswith(b"solid") and _is_text(head)


def check_binary_stl_size(path: str | Path) -> None:
    """Refuse a binary STL whose header's triangle count does not match the file size (a truncated
    or padded download); ASCII files pass (their parser finds a cut-off facet)."""
    path = Path(path)
    size = path.stat().st_size
    with path.open("rb") as f:
        head = f.read(1024)
    if _is_ascii_stl(head):
        return
    if _is_text(head):
        raise MeshError(f"{str(path)!r} is not a readable STL file: text that does not start with 'solid' "
                        "(an ASCII STL does)")
    if size < STL_HEADER_BYTES:
        raise MeshError(f"{str(path)!r} is not a readable STL file: {size} bytes, shorter than the "
                        f"{STL_HEADER_BYTES}-byte header of a binary STL (truncated?)")
    count = int.from_bytes(head[80:84], "little")
    expected = STL_HEADER_BYTES + STL_TRIANGLE_BYTES * count
    if size != expected:
        what = "truncated" if size < expected else "longer than its header says"
        raise MeshError(f"STL file {str(path)!r} is {what}: its header gives {count} triangles ({expected} bytes), "
                        f"the file has {size} bytes; allowed: {STL_HEADER_BYTES} + {STL_TRIANGLE_BYTES} bytes per "
                        "triangle (re-export or re-download the mesh)")


def load_stl(path: str | Path, scale: float = 1.0, name: str | None = None) -> TriangleMesh:
    """Read a binary or ASCII STL file; `scale` multiplies coordinates (0.001 for a file in mm)."""
    from stl import mesh as stl_mesh

    path = Path(path)
    label = name or path.stem
    if not path.is_file():
        raise MeshError(f"STL file {str(path)!r} does not exist")
    if not (scale > 0 and math.isfinite(scale)):
        raise MeshError(f"mesh '{label}': scale = {scale!r} is invalid; allowed: a finite value > 0")
    if path.stat().st_size == 0:
        raise MeshError(f"STL file {str(path)!r} is empty")
    check_binary_stl_size(path)
    try:
        m = stl_mesh.Mesh.from_file(str(path), calculate_normals=False, remove_empty_areas=False)
    except Exception as err:  # numpy-stl raises several types for files that are not STL
        raise MeshError(f"{str(path)!r} is not a readable STL file ({type(err).__name__}: {err})") from None
    corners = np.asarray(m.vectors, dtype=np.float64) * scale
    if corners.size == 0:
        raise MeshError(f"STL file {str(path)!r} holds no triangles")
    if not np.all(np.isfinite(corners)):
        raise MeshError(f"mesh '{label}': STL file {str(path)!r} has non-finite (NaN or inf) vertex coordinates")
    extent = float(np.max(corners.reshape(-1, 3).max(axis=0) - corners.reshape(-1, 3).min(axis=0)))
    vertices, triangles = weld(corners, max(extent, 1e-300) * 1e-9)
    return TriangleMesh(vertices, triangles, label)


# ---------------------------------------------------------------- primitives
def plate(size_x: float, size_y: float, divisions: tuple[int, int] = (1, 1), name: str = "plate") -> TriangleMesh:
    """Rectangular plate in the plane z = 0 centred at the origin, normal +z, split into
    divisions[0] x divisions[1] squares of two triangles each."""
    nx, ny = divisions
    xs = np.linspace(-size_x / 2, size_x / 2, nx + 1)
    ys = np.linspace(-size_y / 2, size_y / 2, ny + 1)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    vertices = np.c_[gx.ravel(), gy.ravel(), np.zeros(gx.size)]
    idx = np.arange((nx + 1) * (ny + 1)).reshape(nx + 1, ny + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    triangles = np.r_[np.c_[a, b, c], np.c_[a, c, d]]
    return TriangleMesh(vertices, triangles, name)


def box(size: tuple[float, float, float], name: str = "box") -> TriangleMesh:
    """Closed box centred at the origin with outward normals (12 triangles)."""
    hx, hy, hz = (0.5 * s for s in size)
    v = np.array([[-hx, -hy, -hz], [hx, -hy, -hz], [hx, hy, -hz], [-hx, hy, -hz],
                  [-hx, -hy, hz], [hx, -hy, hz], [hx, hy, hz], [-hx, hy, hz]])
    t = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                  [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])
    return TriangleMesh(v, t, name)


def cylinder(radius: float, length: float, segments: int = 48, caps: bool = False,
             name: str = "cylinder") -> TriangleMesh:
    """Cylinder shell about the z axis from z = -length/2 to +length/2, optionally closed by caps."""
    phi = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    ring = np.c_[radius * np.cos(phi), radius * np.sin(phi)]
    v = np.r_[np.c_[ring, np.full(segments, -length / 2)], np.c_[ring, np.full(segments, length / 2)]]
    k = np.arange(segments)
    k1 = (k + 1) % segments
    t = [np.c_[k, k1, k1 + segments], np.c_[k, k1 + segments, k + segments]]
    if caps:
        v = np.r_[v, [[0, 0, -length / 2], [0, 0, length / 2]]]
        c0, c1 = 2 * segments, 2 * segments + 1
        t += [np.c_[np.full(segments, c0), k1, k], np.c_[np.full(segments, c1), k + segments, k1 + segments]]
    return TriangleMesh(v, np.concatenate(t), name)


def drum(radius: float, length: float, lifters: int = 4, lifter_height: float = 0.0, segments: int = 64,
         name: str = "drum") -> TriangleMesh:
    """Closed drum about the z axis (shell and end plates) with `lifters` radial plates of
    `lifter_height` [m] on the inside, as used in rotating-drum tests."""
    parts = [cylinder(radius, length, segments, caps=True, name=name)]
    for k in range(lifters if lifter_height > 0 else 0):
        angle = 2 * np.pi * k / lifters
        p = plate(lifter_height, length, (1, 1))
        # Plate in the x-z plane from r = radius - height to r = radius at the given angle.
        rot_to_xz = np.array([[1, 0, 0], [0, 0, 1], [0, 1, 0]], float)
        c, s = np.cos(angle), np.sin(angle)
        rot_z = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        parts.append(p.transformed(rot_z @ rot_to_xz, rot_z @ np.array([radius - lifter_height / 2, 0, 0])))
    return merge(parts, name)


def chute(width: float, length: float, wall_height: float, name: str = "chute") -> TriangleMesh:
    """Open chute (trough) along x: floor in z = 0 of `width` (y) x `length` (x) with two side walls."""
    floor = plate(length, width, (2, 1))
    rot = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], float)  # plate normal +z -> +y
    left = plate(length, wall_height, (2, 1)).transformed(rot, (0, -width / 2, wall_height / 2))
    right = plate(length, wall_height, (2, 1)).transformed(rot, (0, width / 2, wall_height / 2))
    return merge([floor, left, right], name)


def merge(meshes: list[TriangleMesh], name: str) -> TriangleMesh:
    """One mesh of several (vertices are welded again)."""
    corners = np.concatenate([m.vertices[m.triangles] for m in meshes])
    extent = float(np.max(corners.reshape(-1, 3).max(axis=0) - corners.reshape(-1, 3).min(axis=0)))
    vertices, triangles = weld(corners, extent * 1e-9)
    moving = any(m.surface_velocity is not None for m in meshes)
    sv = np.concatenate([m.surface_velocities() for m in meshes]) if moving else None
    return TriangleMesh(vertices, triangles, name, sv)
