"""Geometry of the simplified test rig (thesis section 4.4.3.2, docs/reference_dissertation.md section 6).

World frame [m]: the bin's inner floor is z = 0, its inner walls x = +-bin_width/2 and
y = +-bin_depth/2; the cross turns about the +y axis through (0, 0, axis_height). Body frame of the
cross (`cross`): origin on the axis; at angle theta = 0 the bucket's arm points straight down.
Turning with theta' > 0 about +y the bottom of the circle moves towards -x, so the bucket (mounted
with its opening leading, as on the belt at the boot) descends on the +x side, scoops at the bottom
and rises on the -x side.

The bucket (dembody.geometry.bucket) sits with its back plate on the plate of one arm at the lever
arm 0.129 m (plate-to-axis, the thesis' number), projecting radially outwards. The other three arms
carry bare plates. The text gives neither the axis height nor the cross; our choices (docs/rig.md):
axis height such that the bucket's outermost point passes `floor_clearance` = 30 mm above the floor,
arms of 40 x 10 mm steel flat bar, plates 125 x 100 x 8 mm, a hub of 40 mm radius.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from dembody.geometry import bucket as bucket_shapes
from dembody.geometry.bucket import STEEL_DENSITY, BucketGeometry, bucket_mass_properties, bucket_mesh
from dembody.geometry.mass_properties import mesh_mass_properties
from dembody.geometry.mesh import TriangleMesh, box, cylinder
from dembody.geometry.rotation import axis_angle_matrix


def _error(name: str, value, allowed: str) -> ValueError:
    return ValueError(f"rig geometry: {name} = {value!r} is not allowed (allowed: {allowed})")


@dataclass(frozen=True)
class RigGeometry:
    """Bin, bed, cross and bucket of the rig (SI, see the module docstring).

    bin_width/depth/height [m]: inner size 720 x 310 x 580 mm (x, y, z); fill_height [m] of the
    PVC bed (115 mm); lever_arm [m] axis-to-plate (0.129 m); axis_height [m] (None: the bucket's
    outermost point passes floor_clearance [m] above the floor); bucket: the scooping bucket; arm,
    plate and hub sizes [m] of the steel cross; start_angle [rad] of the cross when the drive starts
    (3 pi / 2: bucket arm horizontal on the +x side, just before its first scoop).
    """

    bin_width: float = 0.720
    bin_depth: float = 0.310
    bin_height: float = 0.580
    fill_height: float = 0.115
    lever_arm: float = 0.129
    axis_height: float | None = None
    floor_clearance: float = 0.030
    # Triangles of about 20 mm and 4 per fillet: coarse enough that a PVC grain touches few features.
    bucket: BucketGeometry = field(default_factory=lambda: BucketGeometry(element_size_m=0.02, arc_segments=4))
    arm_width: float = 0.040
    arm_thickness: float = 0.010
    plate_length: float = 0.100
    plate_thickness: float = 0.008
    hub_radius: float = 0.040
    hub_length: float = 0.060
    start_angle: float = 1.5 * math.pi

    def __post_init__(self) -> None:
        for name in ("bin_width", "bin_depth", "bin_height", "lever_arm", "arm_width", "arm_thickness",
                     "plate_length", "plate_thickness", "hub_radius", "hub_length"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise _error(name, v, "a finite length > 0 m")
        if not (math.isfinite(self.fill_height) and 0.0 < self.fill_height <= self.bin_height):
            raise _error("fill_height", self.fill_height, f"0 < fill_height <= bin_height = {self.bin_height:g} m "
                         "(a bed above the bin)" if self.fill_height > self.bin_height else
                         f"0 < fill_height <= bin_height = {self.bin_height:g} m")
        if not (math.isfinite(self.floor_clearance) and self.floor_clearance >= 0):
            raise _error("floor_clearance", self.floor_clearance, "a finite length >= 0 m")
        if self.hub_radius + self.plate_thickness >= self.lever_arm:
            raise _error("hub_radius", self.hub_radius, f"< lever_arm - plate_thickness = "
                         f"{self.lever_arm - self.plate_thickness:g} m")
        if self.bucket.width_m >= self.bin_depth:
            raise _error("bucket.width_m", self.bucket.width_m, f"< bin_depth = {self.bin_depth:g} m")
        r = self.outer_radius
        if self.axis_height is not None:
            if not math.isfinite(self.axis_height):
                raise _error("axis_height", self.axis_height, "a finite height [m]")
            lowest = self.axis_height - r
            if lowest < 0.0:
                raise _error("axis_height", self.axis_height,
                             f">= {r:.4g} m: at {self.axis_height:g} m the bucket's outermost point (radius "
                             f"{r:.4g} m) passes {lowest:.4g} m, through the bin floor")
            if self.axis_height - self.lever_arm + self.plate_thickness < 0.0:
                raise _error("axis_height", self.axis_height, "high enough for the plates to clear the floor")
        if r >= 0.5 * self.bin_width:
            raise _error("bucket.projection_m", self.bucket.projection_m,
                         f"a bucket whose circle (radius {r:.4g} m) fits the bin half-width {0.5 * self.bin_width:g} m")
        if self.resolved_axis_height() + r > self.bin_height + 0.5:
            raise _error("axis_height", self.axis_height, "an axis at most 0.5 m above the bin's rim")

    # ------------------------------------------------------------------ derived
    def resolved_axis_height(self) -> float:
        """Axis height above the bin floor [m]."""
        if self.axis_height is not None:
            return float(self.axis_height)
        return self.outer_radius + self.floor_clearance

    @property
    def outer_radius(self) -> float:
        """Largest distance of a bucket vertex from the axis [m] (the circle the bucket sweeps)."""
        v = self.bucket_mesh_on_cross().vertices
        return float(np.max(np.hypot(v[:, 0], v[:, 2])))

    def lowest_bucket_height(self) -> float:
        """Height of the bucket's outermost point above the floor at the bottom of its circle [m]."""
        return self.resolved_axis_height() - self.outer_radius

    @property
    def center(self) -> np.ndarray:
        """The cross's reference point on the axis (world) [m]."""
        return np.array([0.0, 0.0, self.resolved_axis_height()])

    def with_(self, **changes) -> "RigGeometry":
        """A copy with fields changed (validated again)."""
        return replace(self, **changes)

    # ------------------------------------------------------------------ meshes (cross body frame)
    def bucket_to_cross(self) -> tuple[np.ndarray, np.ndarray]:
        """Rotation and translation taking bucket-frame points to the cross body frame at theta = 0:
        bucket x (projection) -> -z (radially out, down), bucket z (opening) -> -x (leading),
        bucket y -> -y; the mounting point sits on the plate at the lever arm."""
        rot = np.array([[0.0, 0.0, -1.0],
                        [0.0, -1.0, 0.0],
                        [-1.0, 0.0, 0.0]])
        return rot, np.array([0.0, 0.0, -self.lever_arm])

    def bucket_mesh_on_cross(self) -> TriangleMesh:
        """The bucket mesh in the cross body frame."""
        rot, shift = self.bucket_to_cross()
        return bucket_mesh(self.bucket).transformed(rot, shift)

    def cross_meshes(self) -> list[TriangleMesh]:
        """Hub, four arms and four plates (closed boxes / capped cylinder) in the cross body frame."""
        arm_length = self.lever_arm - self.plate_thickness - 0.5 * self.hub_radius
        arm_mid = 0.5 * self.hub_radius + 0.5 * arm_length
        plate_mid = self.lever_arm - 0.5 * self.plate_thickness
        hub = cylinder(self.hub_radius, self.hub_length, segments=24, caps=True, name="hub").transformed(
            axis_angle_matrix(np.array([1.0, 0.0, 0.0]), 0.5 * math.pi))
        parts = [hub]
        for k in range(4):
            rot = axis_angle_matrix(np.array([0.0, 1.0, 0.0]), 0.5 * math.pi * k)
            arm = box((self.arm_width, self.arm_thickness, arm_length), name=f"arm{k}")
            plate = box((self.plate_length, self.bucket.width_m, self.plate_thickness), name=f"plate{k}")
            parts.append(arm.transformed(rot, rot @ np.array([0.0, 0.0, -arm_mid])))
            parts.append(plate.transformed(rot, rot @ np.array([0.0, 0.0, -plate_mid])))
        return parts

    def cross_inertia(self, density: float = STEEL_DENSITY) -> float:
        """Inertia of cross and bucket about the axis [kg m^2] (steel solids and the bucket's sheet)."""
        total = 0.0
        for mesh in self.cross_meshes():
            total += mesh_mass_properties(mesh, density).inertia_origin[1, 1]
        return total + self.bucket_inertia(density)

    def bucket_inertia(self, density: float = STEEL_DENSITY) -> float:
        """Inertia of the bucket's sheet about the axis [kg m^2]."""
        return mesh_mass_properties(self.bucket_mesh_on_cross(), density).inertia_origin[1, 1]

    def bucket_mass(self, density: float = STEEL_DENSITY) -> float:
        """Mass of the bucket's sheet [kg]."""
        return bucket_mass_properties(self.bucket, density).mass

    # ------------------------------------------------------------------ the bucket's content
    def points_in_bucket(self, points: np.ndarray, theta: float) -> np.ndarray:
        """Mask of world points [m] (N, 3) inside the bucket's cavity (below its rim) with the cross at
        angle `theta` [rad] about +y."""
        g = self.bucket
        rot_c = axis_angle_matrix(np.array([0.0, 1.0, 0.0]), theta)
        local = (np.asarray(points, float) - self.center) @ rot_c        # world -> cross frame
        rot_b, shift = self.bucket_to_cross()
        xb = (local - shift) @ rot_b                                       # cross -> bucket frame
        poly = self.inner_polygon()
        from matplotlib.path import Path

        inside = Path(poly).contains_points(np.c_[xb[:, 0], xb[:, 2]])
        return inside & (np.abs(xb[:, 1]) < 0.5 * g.inner_width)

    def inner_polygon(self) -> np.ndarray:
        """The bucket's inner cross-section polygon [m] (`bucket_shapes.inner_section_polygon`)."""
        return bucket_shapes.inner_section_polygon(self.bucket)

    def water_fill_volume(self) -> float:
        """The bucket's water-fill volume [m^3] (upright, to the rim)."""
        return bucket_shapes.water_fill_volume(self.bucket)


def rotation_about_y(theta: float) -> np.ndarray:
    """Rotation matrix about +y by theta [rad]."""
    return axis_angle_matrix(np.array([0.0, 1.0, 0.0]), theta)
