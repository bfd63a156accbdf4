"""Volume, centre of mass and inertia of a closed triangle mesh (divergence theorem).

Each triangle (a, b, c) with outward orientation spans a signed tetrahedron with the origin; the sums
of the tetrahedra's volume, first and second moments are the solid's (exact for the polyhedron).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dembody.geometry.mesh import TriangleMesh


@dataclass(frozen=True)
class MassProperties:
    """Mass properties of a homogeneous solid bounded by a mesh, in the mesh frame, SI.

    volume [m^3], mass [kg], centre_of_mass [m] (3,), inertia_com [kg m^2] (3, 3) about the
    centre of mass, inertia_origin [kg m^2] (3, 3) about the frame origin.
    """

    volume: float
    mass: float
    centre_of_mass: np.ndarray
    inertia_com: np.ndarray
    inertia_origin: np.ndarray


def signed_volume(mesh: TriangleMesh) -> float:
    """Enclosed volume [m^3]; positive when the triangles are oriented outward."""
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def mesh_mass_properties(mesh: TriangleMesh, density: float) -> MassProperties:
    """Mass properties of the solid a closed, outward-oriented `mesh` bounds, at `density` [kg/m^3].

    Raises ValueError for a density that is not finite and > 0 or a mesh whose enclosed volume is
    not positive (open or inward-oriented mesh).
    """
    if not (math.isfinite(density) and density > 0.0):
        raise ValueError(f"density = {density!r} kg/m^3 is not allowed (allowed: finite, > 0)")
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    det = np.einsum("ij,ij->i", a, np.cross(b, c))      # 6 x signed tetra volume
    volume = det.sum() / 6.0
    if not volume > 0.0:
        raise ValueError(f"mesh '{mesh.name}': enclosed volume {volume:.6g} m^3 is not positive "
                         "(allowed: a closed mesh with outward normals)")
    first = (det[:, None] * (a + b + c)).sum(axis=0) / 24.0
    com = first / volume
    # Second moments  int x_i x_j dV  over each tetra (0, a, b, c): det/120 * (sum_k p_i p_j + s_i s_j)
    s = a + b + c
    second = (det[:, None, None] * (np.einsum("ti,tj->tij", a, a) + np.einsum("ti,tj->tij", b, b)
                                    + np.einsum("ti,tj->tij", c, c) + np.einsum("ti,tj->tij", s, s))
              ).sum(axis=0) / 120.0
    second_density = density * second
    inertia_origin = np.trace(second_density) * np.eye(3) - second_density
    mass = density * volume
    inertia_com = inertia_origin - mass * (np.dot(com, com) * np.eye(3) - np.outer(com, com))
    return MassProperties(float(volume), float(mass), com, inertia_com, inertia_origin)
