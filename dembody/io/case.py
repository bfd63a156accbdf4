"""Case files (YAML or TOML) validated by a schema (`Case`); `dembody.io.build` turns a case into a
`Simulation`. An error names the field, the value and what is allowed (`dembody.io.schema`)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal, Union

import numpy as np
from pydantic import Field, ValidationError, field_validator, model_validator

from dembody.bodies import MotionLinear, MotionRotation, MotionSinusoid, MotionSuperposition, RigidBody
from dembody.engine.model import ContactSettings
from dembody.engine.walls import WallBox, WallCylinder, WallMotion, WallPlane, WallRectangle
from dembody.geometry import mesh as meshes
from dembody.geometry.rotation import axis_angle_matrix, matrix_to_quaternion
from dembody.io.limits import (
    LENGTH_MAX,
    MAX_PARTICLE_COUNT,
    SPEED_MAX,
    TIME_MAX,
    AccelerationVector,
    Angle,
    AngularComponent,
    AngularVelocityVector,
    Coordinate,
    Diameter,
    Direction,
    EndTime,
    FarPosition,
    Length,
    OpenCoordinate,
    Position,
    Seed,
    StartTime,
    VelocityVector,
    case_problems,
)
from dembody.io.machine_spec import MachineSpec
from dembody.io.schema import CaseError, Strict, format_validation_error, read_document
from dembody.materials import FRICTION_MAX, PRESETS, Material, preset
from dembody.particles.distributions import SizeFixed, SizeSieve, SizeUniform
from dembody.particles.insertion import RateInsertion, RegionBox, RegionCylinder
from dembody.particles.multisphere import WHEAT, Template

Vector = Position  # a point [m]; velocities, directions and accelerations have their own ranges


# ---------------------------------------------------------------- materials
class MaterialSpec(Strict):
    """A material: a preset and/or explicit values (SI units)."""

    preset: str | None = None
    density: float | None = Field(None, ge=1.0, le=1.0e5, description="kg/m^3")
    youngs_modulus: float | None = Field(None, ge=1.0e3, le=1.0e13, description="Pa")
    shear_modulus: float | None = Field(None, ge=1.0e3, le=1.0e13, description="Pa")
    poisson_ratio: float | None = Field(None, gt=-1, lt=0.5)
    restitution: float | None = Field(None, gt=0, le=1)
    friction: float | None = Field(None, ge=0, le=FRICTION_MAX)
    rolling_friction: float | None = Field(None, ge=0, le=FRICTION_MAX)
    cohesion_energy_density: float | None = Field(None, ge=0, le=1.0e10, description="J/m^3")

    @field_validator("preset")
    @classmethod
    def _known_preset(cls, v: str | None) -> str | None:
        if v is not None and v not in PRESETS:
            raise ValueError(f"unknown preset {v!r}; allowed: {', '.join(sorted(PRESETS))}")
        return v

    def build(self, name: str) -> Material:
        """The `Material` this spec describes."""
        values = self.model_dump(exclude={"preset"}, exclude_none=True)
        if self.preset is not None:
            return preset(self.preset, name=name, **values)
        missing = [k for k in ("density", "poisson_ratio") if k not in values]
        if missing or ("youngs_modulus" not in values and "shear_modulus" not in values):
            need = missing + ([] if ("youngs_modulus" in values or "shear_modulus" in values)
                              else ["youngs_modulus or shear_modulus"])
            raise ValueError(f"materials.{name}: without a preset these fields are required: {', '.join(need)}")
        return Material(name=name, **values)


class InteractionSpec(Strict):
    """Explicit values for a pair of materials."""

    materials: tuple[str, str]
    restitution: float | None = Field(None, gt=0, le=1)
    friction: float | None = Field(None, ge=0, le=FRICTION_MAX)
    rolling_friction: float | None = Field(None, ge=0, le=FRICTION_MAX)
    cohesion_energy_density: float | None = Field(None, ge=0, le=1.0e10)


# ---------------------------------------------------------------- regions and sizes
class BoxRegionSpec(Strict):
    """Axis-aligned box [m]."""

    type: Literal["box"]
    min: Vector
    max: Vector

    @model_validator(mode="after")
    def _ordered(self) -> "BoxRegionSpec":
        if any(hi <= lo for lo, hi in zip(self.min, self.max)):
            raise ValueError(f"max {list(self.max)} must exceed min {list(self.min)} in every coordinate")
        return self

    def build(self) -> RegionBox:
        return RegionBox(self.min, self.max)


class CylinderRegionSpec(Strict):
    """Vertical cylinder [m]."""

    type: Literal["cylinder"]
    center: tuple[Coordinate, Coordinate]
    radius: Length
    z_min: Coordinate
    z_max: Coordinate

    @model_validator(mode="after")
    def _ordered(self) -> "CylinderRegionSpec":
        if self.z_max <= self.z_min:
            raise ValueError(f"z_max {self.z_max} must exceed z_min {self.z_min}")
        return self

    def build(self) -> RegionCylinder:
        return RegionCylinder(self.center, self.radius, self.z_min, self.z_max)


RegionSpec = Annotated[Union[BoxRegionSpec, CylinderRegionSpec], Field(discriminator="type")]


class FixedSizeSpec(Strict):
    """One diameter [m]."""

    distribution: Literal["fixed"]
    diameter: Diameter

    def build(self) -> SizeFixed:
        return SizeFixed(self.diameter)


class UniformSizeSpec(Strict):
    """Diameters uniform in [min_diameter, max_diameter] [m]."""

    distribution: Literal["uniform"]
    min_diameter: Diameter
    max_diameter: Diameter

    @model_validator(mode="after")
    def _ordered(self) -> "UniformSizeSpec":
        if self.max_diameter < self.min_diameter:
            raise ValueError(f"max_diameter {self.max_diameter} must be >= min_diameter {self.min_diameter}")
        return self

    def build(self) -> SizeUniform:
        return SizeUniform(self.min_diameter, self.max_diameter)


class SieveClassSpec(Strict):
    """One sieve class: diameters [m] and its mass fraction."""

    min_diameter: Diameter
    max_diameter: Diameter
    mass_fraction: float = Field(gt=0, le=1)


class SieveSizeSpec(Strict):
    """Sieve table by mass fraction."""

    distribution: Literal["sieve"]
    classes: list[SieveClassSpec] = Field(min_length=1)

    def build(self) -> SizeSieve:
        return SizeSieve(tuple((c.min_diameter, c.max_diameter, c.mass_fraction) for c in self.classes))


SizeSpec = Annotated[Union[FixedSizeSpec, UniformSizeSpec, SieveSizeSpec], Field(discriminator="distribution")]


class SphereSpec(Strict):
    """One sphere placed explicitly: position [m], diameter [m], velocity [m/s]."""

    material: str
    position: Vector
    diameter: Diameter
    velocity: VelocityVector = (0.0, 0.0, 0.0)


class InsertionSpec(Strict):
    """Random non-overlapping packing of one material in a region, up to count, mass or fill height."""

    material: str
    size: SizeSpec
    region: RegionSpec
    count: int | None = Field(None, gt=0, le=MAX_PARTICLE_COUNT)
    mass: float | None = Field(None, gt=0, le=1.0e9, description="kg")
    fill_height: float | None = Field(None, gt=0, le=LENGTH_MAX, description="m, settled bed height")
    packing_fraction: float = Field(0.6, gt=0, lt=0.75, description="assumed for fill_height")
    velocity: VelocityVector = (0.0, 0.0, 0.0)
    seed: Seed = 1

    @model_validator(mode="after")
    def _one_target(self) -> "InsertionSpec":
        given = [k for k in ("count", "mass", "fill_height") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of count, mass, fill_height (given: {', '.join(given) or 'none'})")
        return self


# ---------------------------------------------------------------- walls
class MotionSpec(Strict):
    """Prescribed wall motion: translation velocity [m/s] from start to end [s]; spin [rad/s] about
    a cylinder's axis or a plane's normal; surface velocity [m/s] of a plane or rectangle in its own
    plane while it stays in place (a conveyor belt)."""

    velocity: VelocityVector = (0.0, 0.0, 0.0)
    angular_velocity: AngularComponent = 0.0
    start: StartTime = 0.0
    end: EndTime = math.inf
    surface_velocity: VelocityVector = (0.0, 0.0, 0.0)

    @model_validator(mode="after")
    def _ordered(self) -> "MotionSpec":
        if self.end < self.start:
            raise ValueError(f"end {self.end} must not be before start {self.start}")
        return self

    def build(self) -> WallMotion:
        return WallMotion(self.velocity, self.angular_velocity, self.start, self.end, self.surface_velocity)


class PlaneSpec(Strict):
    """Infinite plane; particles on the side the normal points to."""

    type: Literal["plane"]
    name: str = "plane"
    material: str
    point: Vector
    normal: Direction
    motion: MotionSpec = MotionSpec()

    def build(self) -> WallPlane:
        return WallPlane(self.point, self.normal, self.material, self.motion.build(), self.name)


class RectangleSpec(Strict):
    """Finite rectangular plate (both sides, edges included)."""

    type: Literal["rectangle"]
    name: str = "rectangle"
    material: str
    center: Vector
    normal: Direction
    u_axis: Direction
    size_u: Length
    size_v: Length
    motion: MotionSpec = MotionSpec()

    def build(self) -> WallRectangle:
        return WallRectangle(self.center, self.normal, self.u_axis, self.size_u, self.size_v, self.material,
                             self.motion.build(), self.name)


class BoxWallSpec(Strict):
    """Axis-aligned box container (particles inside)."""

    type: Literal["box"]
    name: str = "box"
    material: str
    min: Vector
    max: Vector
    open_top: bool = False
    motion: MotionSpec = MotionSpec()

    @model_validator(mode="after")
    def _ordered(self) -> "BoxWallSpec":
        if any(hi <= lo for lo, hi in zip(self.min, self.max)):
            raise ValueError(f"max {list(self.max)} must exceed min {list(self.min)} in every coordinate")
        return self

    def build(self) -> WallBox:
        return WallBox(self.min, self.max, self.material, self.open_top, self.motion.build(), self.name)


class CylinderWallSpec(Strict):
    """Cylinder wall; side inner = particles inside, outer = particles outside."""

    type: Literal["cylinder"]
    name: str = "cylinder"
    material: str
    point: Vector
    axis: Direction
    radius: Length
    side: Literal["inner", "outer"] = "inner"
    axial_min: OpenCoordinate = -math.inf
    axial_max: OpenCoordinate = math.inf
    motion: MotionSpec = MotionSpec()

    @model_validator(mode="after")
    def _ordered(self) -> "CylinderWallSpec":
        if self.axial_max <= self.axial_min:
            raise ValueError(f"axial_max {self.axial_max} must exceed axial_min {self.axial_min}")
        return self

    def build(self) -> WallCylinder:
        return WallCylinder(self.point, self.axis, self.radius, self.material, self.side, self.axial_min,
                            self.axial_max, self.motion.build(), self.name)


WallSpec = Annotated[Union[PlaneSpec, RectangleSpec, BoxWallSpec, CylinderWallSpec], Field(discriminator="type")]


class DeletionSpec(Strict):
    """Region whose particles are removed (mass counted)."""

    name: str = "deletion"
    region: RegionSpec
    remove_at: Literal["step", "rebuild"] = "step"


# ---------------------------------------------------------------- bodies, meshes, motions
QuaternionComponent = Annotated[float, Field(ge=-1.0e6, le=1.0e6)]


class Placement(Strict):
    """Where a mesh sits in its body: rotation by `angle` [deg] about `axis`, then `offset` [m]."""

    offset: Vector = (0.0, 0.0, 0.0)
    axis: Direction = (0.0, 0.0, 1.0)
    angle: Angle = 0.0

    def apply(self, m: meshes.TriangleMesh) -> meshes.TriangleMesh:
        if self.angle == 0.0 and self.offset == (0.0, 0.0, 0.0):
            return m
        return m.transformed(axis_angle_matrix(self.axis, math.radians(self.angle)), self.offset)


class StlMeshSpec(Placement):
    """A mesh from an STL file (binary or ASCII); `scale` multiplies its coordinates (0.001 for mm)."""

    type: Literal["stl"]
    path: str = Field(min_length=1)
    scale: float = Field(1.0, gt=0, le=1.0e6)

    def build(self) -> meshes.TriangleMesh:
        return self.apply(meshes.load_stl(self.path, self.scale))


class PlateMeshSpec(Placement):
    """Plate in the body's x-y plane, centred, normal +z."""

    type: Literal["plate"]
    size: tuple[Length, Length]
    divisions: tuple[Annotated[int, Field(ge=1, le=10_000)], Annotated[int, Field(ge=1, le=10_000)]] = (1, 1)

    def build(self) -> meshes.TriangleMesh:
        return self.apply(meshes.plate(self.size[0], self.size[1], self.divisions))


class BoxMeshSpec(Placement):
    """Closed box centred at the body origin."""

    type: Literal["box"]
    size: tuple[Length, Length, Length]

    def build(self) -> meshes.TriangleMesh:
        return self.apply(meshes.box(self.size))


class CylinderMeshSpec(Placement):
    """Cylinder shell about the body z axis."""

    type: Literal["cylinder"]
    radius: Length
    length: Length
    segments: int = Field(48, ge=3, le=100_000)
    caps: bool = False

    def build(self) -> meshes.TriangleMesh:
        return self.apply(meshes.cylinder(self.radius, self.length, self.segments, self.caps))


class DrumMeshSpec(Placement):
    """Closed drum about the body z axis with radial lifters inside."""

    type: Literal["drum"]
    radius: Length
    length: Length
    lifters: int = Field(4, ge=0, le=10_000)
    lifter_height: float = Field(0.0, ge=0, le=LENGTH_MAX)
    segments: int = Field(64, ge=3, le=100_000)

    def build(self) -> meshes.TriangleMesh:
        return self.apply(meshes.drum(self.radius, self.length, self.lifters, self.lifter_height, self.segments))


class ChuteMeshSpec(Placement):
    """Open chute along the body x axis."""

    type: Literal["chute"]
    width: Length
    length: Length
    wall_height: Length

    def build(self) -> meshes.TriangleMesh:
        return self.apply(meshes.chute(self.width, self.length, self.wall_height))


class TrianglesMeshSpec(Placement):
    """A mesh given by its `vertices` [m] in the body frame and its `triangles` (three vertex indices
    each, counter-clockwise seen from the side the normal points to): for generated geometry no other
    type describes (a study's funnel, a parametric bucket); the values are kept exactly."""

    type: Literal["triangles"]
    name: str = "mesh"
    vertices: list[Vector] = Field(min_length=3)
    triangles: list[tuple[int, int, int]] = Field(min_length=1)
    surface_velocity: list[Vector] | None = None

    @model_validator(mode="after")
    def _indices_in_range(self) -> "TrianglesMeshSpec":
        n = len(self.vertices)
        bad = next((t for t in self.triangles if min(t) < 0 or max(t) >= n), None)
        if bad is not None:
            raise ValueError(f"triangle {list(bad)} has a vertex index outside 0 ... {n - 1}")
        if self.surface_velocity is not None and len(self.surface_velocity) != len(self.triangles):
            raise ValueError(f"surface_velocity has {len(self.surface_velocity)} entries; allowed: one per triangle "
                             f"({len(self.triangles)})")
        return self

    def build(self) -> meshes.TriangleMesh:
        sv = None if self.surface_velocity is None else np.array(self.surface_velocity, float)
        return self.apply(meshes.TriangleMesh(np.array(self.vertices, float), np.array(self.triangles, np.int64),
                                              self.name, sv))


MeshSpec = Annotated[Union[StlMeshSpec, PlateMeshSpec, BoxMeshSpec, CylinderMeshSpec, DrumMeshSpec, ChuteMeshSpec,
                           TrianglesMeshSpec], Field(discriminator="type")]


class LinearMotionSpec(Strict):
    """Constant translation [m/s] from `start` [s]."""

    type: Literal["linear"]
    velocity: VelocityVector
    start: StartTime = 0.0

    def build(self):
        return MotionLinear(self.velocity, self.start)


class RotationMotionSpec(Strict):
    """Rotation about `axis` through `point` [m] at `angular_speed` [rad/s] (or `rpm`)."""

    type: Literal["rotation"]
    axis: Direction
    point: Vector = (0.0, 0.0, 0.0)
    angular_speed: AngularComponent | None = None
    rpm: Annotated[float, Field(ge=-1.0e6, le=1.0e6)] | None = None
    start: StartTime = 0.0

    @model_validator(mode="after")
    def _one_speed(self) -> "RotationMotionSpec":
        if (self.angular_speed is None) == (self.rpm is None):
            raise ValueError("give exactly one of angular_speed [rad/s] or rpm")
        return self

    def build(self):
        w = self.angular_speed if self.angular_speed is not None else self.rpm * 2 * math.pi / 60.0
        return MotionRotation(self.axis, self.point, w, self.start)


class SinusoidMotionSpec(Strict):
    """Translation amplitude [m] x (sin(2 pi f t + phase) - sin(phase))."""

    type: Literal["sinusoid"]
    amplitude: Vector
    frequency: float = Field(gt=0, le=1.0e6)
    phase: Angle = 0.0

    def build(self):
        return MotionSinusoid(self.amplitude, self.frequency, self.phase)


ElementaryMotion = Annotated[Union[LinearMotionSpec, RotationMotionSpec, SinusoidMotionSpec], Field(discriminator="type")]


class SuperpositionMotionSpec(Strict):
    """Motions applied one after the other."""

    type: Literal["superposition"]
    motions: list[ElementaryMotion] = Field(min_length=1)

    def build(self):
        return MotionSuperposition([m.build() for m in self.motions])


BodyMotionSpec = Annotated[Union[LinearMotionSpec, RotationMotionSpec, SinusoidMotionSpec, SuperpositionMotionSpec],
                           Field(discriminator="type")]


class CarriedSphereSpec(Strict):
    """A DEM sphere carried rigidly by a body (offset in the body frame [m], diameter [m])."""

    offset: Vector = (0.0, 0.0, 0.0)
    diameter: Diameter


class BodySpec(Strict):
    """A rigid body with meshes and/or carried spheres: initial pose (rotation `angle` [deg] about
    `axis`, or a unit `quaternion` (w, x, y, z) instead, then `position` [m]), initial `velocity`
    [m/s] and `angular_velocity` [rad/s], a reference point in the body frame [m], an optional
    prescribed motion (bodies named by the case's machine are moved by the machine instead)."""

    name: str
    material: str
    meshes: list[MeshSpec] = []
    spheres: list[CarriedSphereSpec] = []
    position: Vector = (0.0, 0.0, 0.0)
    axis: Direction = (0.0, 0.0, 1.0)
    angle: Angle = 0.0
    quaternion: tuple[QuaternionComponent, QuaternionComponent, QuaternionComponent, QuaternionComponent] | None = None
    velocity: VelocityVector = (0.0, 0.0, 0.0)
    angular_velocity: AngularVelocityVector = (0.0, 0.0, 0.0)
    reference_point: FarPosition = (0.0, 0.0, 0.0)
    motion: BodyMotionSpec | None = None

    @model_validator(mode="after")
    def _one_orientation(self) -> "BodySpec":
        if self.quaternion is not None and self.angle != 0.0:
            raise ValueError(f"give either angle ({self.angle}) or quaternion ({list(self.quaternion)}), not both")
        if self.quaternion is not None and math.hypot(*self.quaternion) < 1e-6:
            raise ValueError(f"quaternion = {list(self.quaternion)} is zero; allowed: a unit quaternion (w, x, y, z)")
        return self

    def build(self) -> RigidBody:
        q = (self.quaternion if self.quaternion is not None
             else matrix_to_quaternion(axis_angle_matrix(self.axis, math.radians(self.angle))))
        return RigidBody(self.name, [m.build() for m in self.meshes], self.material, position=self.position,
                         quaternion=q, velocity=self.velocity, angular_velocity=self.angular_velocity,
                         reference_point=self.reference_point, motion=self.motion.build() if self.motion else None)


class CouplingSpec(Strict):
    """Exchange with the machine every `every` DEM steps; `bodies` maps machine body names to the
    case's body names (default: the same names)."""

    every: int = Field(1, ge=1, le=1_000_000)
    bodies: dict[str, str] | None = None
    extrapolate_loads: bool = True


class RateInsertionSpec(Strict):
    """Particles inserted at a mass flow [kg/s] with an initial velocity [m/s] in a box region."""

    name: str = "insertion"
    material: str
    size: SizeSpec
    region: BoxRegionSpec
    mass_flow: float = Field(gt=0, le=1.0e6)
    velocity: VelocityVector = (0.0, 0.0, 0.0)
    start: StartTime = 0.0
    end: EndTime = math.inf
    interval: float | None = Field(None, gt=0, le=TIME_MAX)
    seed: Seed = 1

    def build(self) -> RateInsertion:
        return RateInsertion(self.region.build(), self.size.build(), self.material, self.mass_flow, self.velocity,
                             self.start, self.end, self.interval, self.seed, self.name)


# ---------------------------------------------------------------- run control
class DomainSpec(Strict):
    """Simulation box [m]; particles leaving it are removed and counted as lost."""

    min: Vector
    max: Vector

    @model_validator(mode="after")
    def _ordered(self) -> "DomainSpec":
        if any(hi <= lo for lo, hi in zip(self.min, self.max)):
            raise ValueError(f"max {list(self.max)} must exceed min {list(self.min)} in every coordinate")
        return self


class TimeSpec(Strict):
    """Time step and end time [s]."""

    step: float = Field(gt=0, le=1e-2)
    end: float = Field(gt=0, le=TIME_MAX)
    max_impact_speed: float | None = Field(None, gt=0, le=SPEED_MAX, description="m/s, for the contact-time estimate")
    allow_unsafe_step: bool = False


class OutputSpec(Strict):
    """What is written and how often (intervals in s of simulated time)."""

    interval: float = Field(0.01, gt=0, le=TIME_MAX)
    vtk: bool = True
    checkpoint_interval: float | None = Field(None, gt=0, le=TIME_MAX)


class NeighbourSpec(Strict):
    """Verlet skin [m] (default 0.4 x the largest radius)."""

    skin: float | None = Field(None, gt=0, le=LENGTH_MAX)


class LimitsSpec(Strict):
    """What the case may allocate: the memory cap [bytes] the estimate is checked against (default:
    the environment variable DEMBODY_MAX_MEMORY_BYTES, else half the machine's RAM; `dembody.io.limits`)."""

    max_memory_bytes: int | None = Field(None, gt=0, le=2**62)


class GrainTemplateSpec(Strict):
    """A multisphere grain's member spheres: centres in the grain frame [m] and diameters [m]
    (one connected cluster: each touching or overlapping another)."""

    name: str = "grain"
    spheres: list[CarriedSphereSpec] = Field(min_length=1)

    def build(self) -> Template:
        return Template(np.array([sp.offset for sp in self.spheres], float),
                        0.5 * np.array([sp.diameter for sp in self.spheres], float), self.name)


class GrainInsertionSpec(Strict):
    """`count` multisphere grains of `template` ('wheat': `multisphere.WHEAT`, or its spheres) at random
    non-overlapping places in `region` (bounding spheres packed), turned at random (seeded)."""

    material: str
    template: Literal["wheat"] | GrainTemplateSpec = "wheat"
    region: RegionSpec
    count: int = Field(gt=0, le=MAX_PARTICLE_COUNT)
    velocity: VelocityVector = (0.0, 0.0, 0.0)
    seed: Seed = 1

    @field_validator("template", mode="after")
    @classmethod
    def _connected(cls, value):
        if isinstance(value, GrainTemplateSpec):
            value.build()   # a template that falls apart or has a bad radius is refused here, named
        return value

    def build_template(self) -> Template:
        return WHEAT if self.template == "wheat" else self.template.build()



class Case(Strict):
    """A whole simulation case."""

    name: str = "case"
    description: str = ""
    domain: DomainSpec
    gravity: AccelerationVector = (0.0, 0.0, -9.81)
    materials: dict[str, MaterialSpec] = Field(min_length=1)
    interactions: list[InteractionSpec] = []
    contact: ContactSettings = ContactSettings()
    spheres: list[SphereSpec] = []
    particles: list[InsertionSpec] = []
    grains: list[GrainInsertionSpec] = []
    insertions: list[RateInsertionSpec] = []
    walls: list[WallSpec] = []
    bodies: list[BodySpec] = []
    machine: MachineSpec | None = None
    coupling: CouplingSpec = CouplingSpec()
    deletion: list[DeletionSpec] = []
    time: TimeSpec
    output: OutputSpec = OutputSpec()
    neighbour: NeighbourSpec = NeighbourSpec()
    threads: int | None = Field(None, ge=1, le=4096)
    # Left out of model_dump: a cap on memory changes nothing in the results, so it is not part of
    # the case digest (a run may be resumed under another cap) nor of the run's case.yaml.
    limits: LimitsSpec = Field(LimitsSpec(), exclude=True)

    @model_validator(mode="after")
    def _bodies_have_geometry(self) -> "Case":
        for k, b in enumerate(self.bodies):
            if not b.meshes and not b.spheres:
                raise ValueError(f"bodies.{k} ('{b.name}'): give meshes or spheres (a body without geometry "
                                 "touches nothing)")
        return self

    @model_validator(mode="after")
    def _materials_defined(self) -> "Case":
        names = set(self.materials)
        used = [("particles", k, p.material) for k, p in enumerate(self.particles)]
        used += [("walls", k, w.material) for k, w in enumerate(self.walls)]
        used += [("interactions", k, m) for k, i in enumerate(self.interactions) for m in i.materials]
        used += [("bodies", k, b.material) for k, b in enumerate(self.bodies)]
        used += [("spheres", k, sp.material) for k, sp in enumerate(self.spheres)]
        used += [("insertions", k, i.material) for k, i in enumerate(self.insertions)]
        used += [("grains", k, g.material) for k, g in enumerate(self.grains)]
        for section, k, name in used:
            if name not in names:
                raise ValueError(f"{section}.{k}.material: {name!r} is not defined; defined materials: "
                                 f"{', '.join(sorted(names))}")
        return self


def parse_case(data: dict, source: str = "case") -> Case:
    """Validate a case given as a dict; raises CaseError naming field, value and what is allowed
    (every problem found, one line each): the schema's fields and ranges, the materials, and what
    the ranges cannot see (`dembody.io.limits.case_problems`: run length, regions outside the
    domain, the memory estimate against its cap)."""
    if not isinstance(data, dict):
        raise CaseError(f"{source}: a case must be a mapping of sections, got {type(data).__name__}")
    try:
        case = Case.model_validate(data)
    except ValidationError as err:
        raise CaseError(f"{source}: invalid case\n" + format_validation_error(err, indent="  ", model=Case)) from None
    problems = []
    for name, spec in case.materials.items():
        try:
            spec.build(name)
        except ValueError as err:
            problems.append(str(err))
    if problems:
        raise CaseError(f"{source}: " + "\n".join(problems) if len(problems) == 1 else
                        f"{source}: invalid case\n" + "\n".join("  " + p for p in problems))
    problems = case_problems(case)
    if problems:
        raise CaseError(f"{source}: invalid case\n" + "\n".join("  " + p for p in problems))
    return case


def _resolve_mesh_paths(data, base: Path) -> None:
    # STL and FMU paths in a case are relative to the case file.
    if not isinstance(data, dict):
        return
    machine = data.get("machine")
    if isinstance(machine, dict) and isinstance(machine.get("fmu"), str) and not Path(machine["fmu"]).is_absolute():
        machine["fmu"] = str((base / machine["fmu"]).resolve())
    bodies = data.get("bodies")
    for body in bodies if isinstance(bodies, list) else []:  # a malformed section is reported by the schema
        body_meshes = body.get("meshes") if isinstance(body, dict) else None
        for m in body_meshes if isinstance(body_meshes, list) else []:
            if isinstance(m, dict) and m.get("type") == "stl" and isinstance(m.get("path"), str):
                m["path"] = str((base / m["path"]).resolve()) if not Path(m["path"]).is_absolute() else m["path"]


def load_case(path: str | Path) -> Case:
    """Read and validate a YAML (.yaml/.yml) or TOML (.toml) case file; STL and FMU paths in it are
    taken relative to the file."""
    path = Path(path)
    data = read_document(path, "case file")
    _resolve_mesh_paths(data, path.parent)
    return parse_case(data, str(path))


def __getattr__(name: str):
    # build_simulation and build_coupled moved to dembody.io.build (which imports this module); they
    # stay reachable here, loaded on first use, for callers of the old path.
    if name in ("build_simulation", "build_coupled"):
        from dembody.io import build

        return getattr(build, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["Case", "CaseError", "Strict", "load_case", "parse_case"]
