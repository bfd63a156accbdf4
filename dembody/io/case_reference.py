"""The case-file reference (docs/case_reference.md), generated from the schema.

The walker starts at `dembody.io.case.Case` at run time and follows every field: nested models,
unions and discriminated unions, lists, tuples, dicts, optional values and `Literal` choices. For each
key it renders the dotted path, the type, the unit, the default, the allowed range (from pydantic's
`gt`/`ge`/`lt`/`le`/length constraints and `Literal` choices) and a description.

Key paths: `a.b` is a nested mapping, `a[]` an element of a list, `a.<name>` a value of a mapping
whose keys the user chooses, and `a{type=plane}` the variant of a union whose discriminator `type` is
`plane` (`particles[].size{distribution=sieve}.classes[].min_diameter`).

Units and descriptions: the schema states units in some field descriptions (`Field(description="Pa")`)
and in the model docstrings, but most fields carry none, and the schema module is shared by several
developers. Rather than decorate ~280 fields there, the units and one-line descriptions live in the
table `FIELD_NOTES` below, keyed by `"ModelClass.field"` (looked up along the class's MRO, so a base
class such as `Placement` documents its fields once). A field's own `description` is used where the
table has no entry; its leading unit token ("m, settled bed height") becomes the unit. Keying by class
name keeps the table valid when models move between modules. A numeric field without a unit is
rendered with unit "?" and fails tests/unit/test_case_reference.py, so a new field cannot slip into
the schema undocumented.

Regenerate the committed file with

    python -m dembody.io.case_reference            # writes docs/case_reference.md
    python -m dembody.io.case_reference --check    # exit status 1 if it is out of date
"""

from __future__ import annotations

import argparse
import math
import sys
import types
import typing
from dataclasses import dataclass
from pathlib import Path

import annotated_types as at
from pydantic import BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

REGENERATE_COMMAND = "python -m dembody.io.case_reference"
DEFAULT_OUTPUT = Path(__file__).resolve().parents[2] / "docs" / "case_reference.md"
UNKNOWN_UNIT = "?"
NO_UNIT = "-"  # dimensionless number or a count

# Units appearing at the start of a field description (`Field(description="kg, ...")`).
_KNOWN_UNITS = ("kg/m^3", "kg m^2", "m/s^2", "m/s", "rad/s", "1/min", "J/m^3", "N/m", "N m", "Pa", "Hz", "kg",
                "rad", "deg", "W", "m", "s", "N")

# "ModelClass.field": (unit, description). Unit "" = not a number (text, flag, choice, section).
FIELD_NOTES: dict[str, tuple[str, str]] = {
    # case
    "Case.name": ("", "Name of the case, shown in the messages and in run.json."),
    "Case.description": ("", "Free text describing the case (kept in the run's case.yaml)."),
    "Case.domain": ("", "Simulation box; particles leaving it are removed and counted as lost."),
    "Case.gravity": ("m/s^2", "Gravitational acceleration vector."),
    "Case.materials": ("", "Materials by name; every `material:` key elsewhere names one of them."),
    "Case.interactions": ("", "Explicit values for pairs of materials (otherwise mixed from the two materials)."),
    "Case.contact": ("", "Contact model choice, the same for all pairs."),
    "Case.spheres": ("", "Spheres placed one by one."),
    "Case.particles": ("", "Random packings inserted before the start."),
    "Case.insertions": ("", "Particles inserted during the run at a mass flow."),
    "Case.walls": ("", "Analytic walls (planes, rectangles, boxes, cylinders)."),
    "Case.bodies": ("", "Rigid bodies with triangle meshes and/or carried spheres."),
    "Case.machine": ("", "Multibody machine that moves bodies and takes their loads (coupled run)."),
    "Case.coupling": ("", "How the DEM run exchanges loads and states with the machine."),
    "Case.deletion": ("", "Regions whose particles are removed during the run (mass counted)."),
    "Case.time": ("", "Time step and end time."),
    "Case.output": ("", "What is written and how often."),
    "Case.neighbour": ("", "Neighbour-list settings."),
    "Case.threads": (NO_UNIT, "Worker threads (`--threads` overrides it; default: all cores)."),
    "Case.limits": ("", "What the case may allocate (the memory estimate's cap)."),
    "LimitsSpec.max_memory_bytes": ("B", "Cap on the estimated memory of the case (default: environment variable "
                                         "DEMBODY_MAX_MEMORY_BYTES, else half the machine's RAM)."),
    "DomainSpec.min": ("m", "Lower corner."),
    "DomainSpec.max": ("m", "Upper corner; must exceed `min` in every coordinate."),
    # materials
    "MaterialSpec.preset": ("", "Start from a named preset; the explicit values below override it."),
    "MaterialSpec.density": ("kg/m^3", "Solid density of the material."),
    "MaterialSpec.youngs_modulus": ("Pa", "Young's modulus E (give E or G with the Poisson ratio)."),
    "MaterialSpec.shear_modulus": ("Pa", "Shear modulus G = E / (2 (1 + nu))."),
    "MaterialSpec.poisson_ratio": (NO_UNIT, "Poisson ratio nu."),
    "MaterialSpec.restitution": (NO_UNIT, "Coefficient of restitution e against its own kind (normal impact)."),
    "MaterialSpec.friction": (NO_UNIT, "Coulomb (sliding) friction coefficient mu."),
    "MaterialSpec.rolling_friction": (NO_UNIT, "Rolling friction coefficient mu_r (dimensionless, times R*)."),
    "MaterialSpec.cohesion_energy_density": ("J/m^3", "SJKR cohesion energy density k (0: no cohesion)."),
    "InteractionSpec.materials": ("", "The two material names of the pair (order free)."),
    "InteractionSpec.restitution": (NO_UNIT, "Restitution of the pair."),
    "InteractionSpec.friction": (NO_UNIT, "Sliding friction of the pair."),
    "InteractionSpec.rolling_friction": (NO_UNIT, "Rolling friction of the pair."),
    "InteractionSpec.cohesion_energy_density": ("J/m^3", "SJKR cohesion energy density of the pair."),
    # contact
    "ContactSettings.normal": ("", "Normal law: Hertz-Mindlin (`hertz`) or linear spring-dashpot (`hooke`)."),
    "ContactSettings.rolling": ("", "Rolling resistance model (docs/theory.md, section Rolling resistance)."),
    "ContactSettings.limit_normal_force": ("", "Clip an attractive (pulling) damped normal force to zero."),
    "ContactSettings.friction_convention": ("", "Coulomb limit on the spring force (`dembody`) or on spring plus "
                                            "damper (`liggghts`)."),
    "ContactSettings.epsd_damping_ratio": (NO_UNIT, "Viscous damping ratio of the EPSD rolling model."),
    "ContactSettings.hooke_normal_stiffness": ("N/m", "Normal stiffness of the `hooke` law."),
    "ContactSettings.hooke_tangential_stiffness": ("N/m", "Tangential stiffness of the `hooke` law (default: 2/7 of "
                                                      "the normal one)."),
    # spheres and packings
    "SphereSpec.material": ("", "Material name."),
    "SphereSpec.position": ("m", "Centre of the sphere."),
    "SphereSpec.diameter": ("m", "Diameter of the sphere."),
    "SphereSpec.velocity": ("m/s", "Initial velocity."),
    "InsertionSpec.material": ("", "Material name."),
    "InsertionSpec.size": ("", "Size distribution of the diameters."),
    "InsertionSpec.region": ("", "Region the particles are packed into."),
    "InsertionSpec.count": (NO_UNIT, "Number of particles (give one of count, mass, fill_height)."),
    "InsertionSpec.mass": ("kg", "Total particle mass."),
    "InsertionSpec.fill_height": ("m", "Settled bed height over the region's floor."),
    "InsertionSpec.packing_fraction": (NO_UNIT, "Solid fraction assumed to turn fill_height into a mass."),
    "InsertionSpec.velocity": ("m/s", "Initial velocity of all inserted particles."),
    "InsertionSpec.seed": (NO_UNIT, "Random seed; the same seed gives the same packing."),
    "Case.grains": ("", "Multisphere grains packed at random (docs/rigid_bodies.md)."),
    "GrainInsertionSpec.material": ("", "Material name (its density gives the grains' mass and inertia)."),
    "GrainInsertionSpec.template": ("", "Member spheres of a grain: 'wheat' (5 spheres, 6.8 x 3.2 mm) or a template."),
    "GrainInsertionSpec.region": ("", "Region the grains' bounding spheres are packed into."),
    "GrainInsertionSpec.count": (NO_UNIT, "Number of grains."),
    "GrainInsertionSpec.velocity": ("m/s", "Initial velocity of all inserted grains."),
    "GrainInsertionSpec.seed": (NO_UNIT, "Random seed of places and orientations."),
    "GrainTemplateSpec.name": ("", "Template name (in reports)."),
    "GrainTemplateSpec.spheres": ("", "Member spheres: offset [m] in the grain frame, diameter [m]; one connected cluster."),
    "FixedSizeSpec.distribution": ("", "Selects this variant."),
    "FixedSizeSpec.diameter": ("m", "The one diameter."),
    "UniformSizeSpec.distribution": ("", "Selects this variant."),
    "UniformSizeSpec.min_diameter": ("m", "Smallest diameter."),
    "UniformSizeSpec.max_diameter": ("m", "Largest diameter (>= min_diameter)."),
    "SieveSizeSpec.distribution": ("", "Selects this variant."),
    "SieveSizeSpec.classes": ("", "Sieve classes; diameters uniform within a class."),
    "SieveClassSpec.min_diameter": ("m", "Lower sieve size of the class."),
    "SieveClassSpec.max_diameter": ("m", "Upper sieve size of the class."),
    "SieveClassSpec.mass_fraction": (NO_UNIT, "Mass fraction of the class."),
    "BoxRegionSpec.type": ("", "Selects this variant."),
    "BoxRegionSpec.min": ("m", "Lower corner."),
    "BoxRegionSpec.max": ("m", "Upper corner; must exceed `min` in every coordinate."),
    "CylinderRegionSpec.type": ("", "Selects this variant."),
    "CylinderRegionSpec.center": ("m", "Axis position (x, y) of the vertical cylinder."),
    "CylinderRegionSpec.radius": ("m", "Radius."),
    "CylinderRegionSpec.z_min": ("m", "Bottom height."),
    "CylinderRegionSpec.z_max": ("m", "Top height (> z_min)."),
    "RateInsertionSpec.name": ("", "Name in the log and the mass balance."),
    "RateInsertionSpec.material": ("", "Material name."),
    "RateInsertionSpec.size": ("", "Size distribution of the diameters."),
    "RateInsertionSpec.region": ("", "Box the particles appear in."),
    "RateInsertionSpec.mass_flow": ("kg/s", "Inserted mass per second."),
    "RateInsertionSpec.velocity": ("m/s", "Initial velocity of the inserted particles."),
    "RateInsertionSpec.start": ("s", "Time of the first insertion."),
    "RateInsertionSpec.end": ("s", "Time after which nothing is inserted."),
    "RateInsertionSpec.interval": ("s", "Time between insertion batches (default: the time the grains need to cross the region at "
                                         "their velocity; 10 ms at rest)."),
    "RateInsertionSpec.seed": (NO_UNIT, "Random seed."),
    # walls
    "MotionSpec.velocity": ("m/s", "Translation velocity of the wall."),
    "MotionSpec.angular_velocity": ("rad/s", "Spin about a cylinder wall's axis or a plane's normal (surface velocity only)."),
    "MotionSpec.surface_velocity": ("m/s", "Velocity of a plane's or rectangle's surface in its own plane; the wall stays in place (a conveyor belt)."),
    "MotionSpec.start": ("s", "Time the motion starts."),
    "MotionSpec.end": ("s", "Time the motion stops."),
    "PlaneSpec.type": ("", "Selects this variant."),
    "PlaneSpec.name": ("", "Name in outputs and wall-force files."),
    "PlaneSpec.material": ("", "Material name."),
    "PlaneSpec.point": ("m", "A point on the plane."),
    "PlaneSpec.normal": (NO_UNIT, "Normal pointing to the particles' side (normalised)."),
    "PlaneSpec.motion": ("", "Prescribed motion."),
    "RectangleSpec.type": ("", "Selects this variant."),
    "RectangleSpec.name": ("", "Name in outputs and wall-force files."),
    "RectangleSpec.material": ("", "Material name."),
    "RectangleSpec.center": ("m", "Centre of the plate."),
    "RectangleSpec.normal": (NO_UNIT, "Plate normal (normalised)."),
    "RectangleSpec.u_axis": (NO_UNIT, "In-plane direction of the `size_u` edge."),
    "RectangleSpec.size_u": ("m", "Edge length along u_axis."),
    "RectangleSpec.size_v": ("m", "Edge length along normal x u_axis."),
    "RectangleSpec.motion": ("", "Prescribed motion."),
    "BoxWallSpec.type": ("", "Selects this variant."),
    "BoxWallSpec.name": ("", "Name in outputs and wall-force files."),
    "BoxWallSpec.material": ("", "Material name."),
    "BoxWallSpec.min": ("m", "Lower corner."),
    "BoxWallSpec.max": ("m", "Upper corner."),
    "BoxWallSpec.open_top": ("", "Leave out the lid (z = max)."),
    "BoxWallSpec.motion": ("", "Prescribed motion."),
    "CylinderWallSpec.type": ("", "Selects this variant."),
    "CylinderWallSpec.name": ("", "Name in outputs and wall-force files."),
    "CylinderWallSpec.material": ("", "Material name."),
    "CylinderWallSpec.point": ("m", "A point on the axis."),
    "CylinderWallSpec.axis": (NO_UNIT, "Axis direction (normalised)."),
    "CylinderWallSpec.radius": ("m", "Radius."),
    "CylinderWallSpec.side": ("", "`inner`: particles inside; `outer`: particles outside."),
    "CylinderWallSpec.axial_min": ("m", "Axial start, measured from `point` along `axis`."),
    "CylinderWallSpec.axial_max": ("m", "Axial end, measured from `point` along `axis`."),
    "CylinderWallSpec.motion": ("", "Prescribed motion."),
    "DeletionSpec.name": ("", "Name in the mass balance."),
    "DeletionSpec.region": ("", "Region whose particles are removed."),
    "DeletionSpec.remove_at": ("", "'step': removed on the step a centre enters (forces a neighbour rebuild); "
                                   "'rebuild': at the next rebuild motion triggers anyway (at most half the skin "
                                   "later; much cheaper where particles cross the region steadily)."),
    # bodies
    "BodySpec.name": ("", "Body name (the machine's body names refer to it)."),
    "BodySpec.material": ("", "Material of its meshes and carried spheres."),
    "BodySpec.meshes": ("", "Triangle meshes, each placed in the body frame."),
    "BodySpec.spheres": ("", "DEM spheres carried rigidly by the body."),
    "BodySpec.position": ("m", "Initial position of the body frame's origin."),
    "BodySpec.axis": (NO_UNIT, "Axis of the initial rotation."),
    "BodySpec.angle": ("deg", "Angle of the initial rotation about `axis`."),
    "BodySpec.reference_point": ("m", "Point (body frame) about which torques are reported."),
    "BodySpec.motion": ("", "Prescribed motion (ignored for bodies the machine moves)."),
    "BodySpec.quaternion": (NO_UNIT, "Initial orientation as a unit quaternion (w, x, y, z); instead of `axis`/`angle`."),
    "BodySpec.velocity": ("m/s", "Initial velocity of the body frame's origin."),
    "BodySpec.angular_velocity": ("rad/s", "Initial angular velocity (world frame)."),
    "TrianglesMeshSpec.type": ("", "Selects this variant."),
    "TrianglesMeshSpec.name": ("", "Mesh name (in the VTK output)."),
    "TrianglesMeshSpec.vertices": ("m", "Vertex coordinates in the body frame."),
    "TrianglesMeshSpec.triangles": (NO_UNIT, "Three vertex indices per triangle, counter-clockwise seen from the normal's side."),
    "TrianglesMeshSpec.surface_velocity": ("m/s", "Per triangle, the velocity of its surface material on top of the body's "
                                                  "motion (a conveyor band that stays in place; world frame: for bodies that "
                                                  "do not rotate). Default: at rest."),
    "Placement.offset": ("m", "Offset of the mesh in the body frame (applied after the rotation)."),
    "Placement.axis": (NO_UNIT, "Axis of the mesh's rotation in the body frame."),
    "Placement.angle": ("deg", "Angle of the mesh's rotation about `axis`."),
    "StlMeshSpec.type": ("", "Selects this variant."),
    "StlMeshSpec.path": ("", "STL file, relative to the case file."),
    "StlMeshSpec.scale": (NO_UNIT, "Factor on the STL coordinates (0.001 for a file in mm)."),
    "PlateMeshSpec.type": ("", "Selects this variant."),
    "PlateMeshSpec.size": ("m", "Edge lengths along x and y."),
    "PlateMeshSpec.divisions": (NO_UNIT, "Cells along x and y (2 triangles each)."),
    "BoxMeshSpec.type": ("", "Selects this variant."),
    "BoxMeshSpec.size": ("m", "Edge lengths along x, y, z."),
    "CylinderMeshSpec.type": ("", "Selects this variant."),
    "CylinderMeshSpec.radius": ("m", "Radius."),
    "CylinderMeshSpec.length": ("m", "Length along z, centred."),
    "CylinderMeshSpec.segments": (NO_UNIT, "Facets around the circumference."),
    "CylinderMeshSpec.caps": ("", "Close both ends."),
    "DrumMeshSpec.type": ("", "Selects this variant."),
    "DrumMeshSpec.radius": ("m", "Inner radius."),
    "DrumMeshSpec.length": ("m", "Length along z, centred."),
    "DrumMeshSpec.lifters": (NO_UNIT, "Number of radial lifters."),
    "DrumMeshSpec.lifter_height": ("m", "Radial height of the lifters."),
    "DrumMeshSpec.segments": (NO_UNIT, "Facets around the circumference."),
    "ChuteMeshSpec.type": ("", "Selects this variant."),
    "ChuteMeshSpec.width": ("m", "Width of the floor (along y)."),
    "ChuteMeshSpec.length": ("m", "Length along x."),
    "ChuteMeshSpec.wall_height": ("m", "Height of the side walls."),
    "CarriedSphereSpec.offset": ("m", "Centre in the body frame."),
    "CarriedSphereSpec.diameter": ("m", "Diameter."),
    "LinearMotionSpec.type": ("", "Selects this variant."),
    "LinearMotionSpec.velocity": ("m/s", "Constant velocity."),
    "LinearMotionSpec.start": ("s", "Time the motion starts."),
    "RotationMotionSpec.type": ("", "Selects this variant."),
    "RotationMotionSpec.axis": (NO_UNIT, "Rotation axis (normalised)."),
    "RotationMotionSpec.point": ("m", "A point on the rotation axis."),
    "RotationMotionSpec.angular_speed": ("rad/s", "Angular speed (give this or rpm)."),
    "RotationMotionSpec.rpm": ("1/min", "Revolutions per minute (give this or angular_speed)."),
    "RotationMotionSpec.start": ("s", "Time the motion starts."),
    "SinusoidMotionSpec.type": ("", "Selects this variant."),
    "SinusoidMotionSpec.amplitude": ("m", "Amplitude vector."),
    "SinusoidMotionSpec.frequency": ("Hz", "Frequency f."),
    "SinusoidMotionSpec.phase": ("rad", "Phase; the displacement is zero at t = 0."),
    "SuperpositionMotionSpec.type": ("", "Selects this variant."),
    "SuperpositionMotionSpec.motions": ("", "Elementary motions applied one after the other."),
    "CouplingSpec.every": (NO_UNIT, "DEM steps per exchange with the machine."),
    "CouplingSpec.bodies": ("", "Machine body name -> case body name (default: the same names)."),
    "CouplingSpec.extrapolate_loads": ("", "Extrapolate the loads linearly over the machine step."),
    # run control
    "TimeSpec.step": ("s", "DEM time step; checked against the Rayleigh and Hertz estimates."),
    "TimeSpec.end": ("s", "Simulated end time."),
    "TimeSpec.max_impact_speed": ("m/s", "Impact speed for the Hertz contact-time estimate (default: estimated)."),
    "TimeSpec.allow_unsafe_step": ("", "Run even when the step exceeds the stable estimate."),
    "OutputSpec.interval": ("s", "Simulated time between output frames."),
    "OutputSpec.vtk": ("", "Write VTK frames and .pvd series for ParaView."),
    "OutputSpec.checkpoint_interval": ("s", "Simulated time between checkpoints (default: none)."),
    "NeighbourSpec.skin": ("m", "Verlet skin added to the contact distance (default: 0.4 x largest radius)."),
    # machines (dembody/io/machine_spec.py)
    "IntegratorSpec.method": ("", "Integration method of the machine."),
    "IntegratorSpec.step": ("s", "Largest sub-step of a fixed-step method."),
    "IntegratorSpec.rtol": (NO_UNIT, "Relative tolerance of an adaptive method."),
    "IntegratorSpec.atol": (NO_UNIT, "Absolute tolerance of an adaptive method (units of the state)."),
    "IntegratorSpec.max_step": ("s", "Largest step of an adaptive method."),
    "FreeBodiesSpec.type": ("", "Selects this variant: case bodies moved by their loads (6-DOF, docs/rigid_bodies.md)."),
    "FreeBodiesSpec.bodies": ("", "The case bodies this machine moves."),
    "FreeBodyEntrySpec.name": ("", "A case body (`bodies[].name`)."),
    "FreeBodyEntrySpec.density": ("kg/m^3", "Mass properties from the body's closed meshes at this density."),
    "FreeBodyEntrySpec.mass": ("kg", "Mass (with inertia, instead of density)."),
    "FreeBodyEntrySpec.inertia": ("kg m^2", "Inertia about the centre of mass, body frame: the diagonal or the 3 x 3 tensor."),
    "FreeBodyEntrySpec.centre_of_mass": ("m", "Centre of mass in the body frame (with mass and inertia; default the origin)."),
    "FreeBodyEntrySpec.gravity": ("m/s^2", "Gravity on the body."),
    "FreeBodyEntrySpec.lock_force": (NO_UNIT, "World axes (x, y, z) whose force is switched off."),
    "FreeBodyEntrySpec.lock_torque": (NO_UNIT, "World axes (x, y, z) whose torque is switched off."),
    "FreeBodyEntrySpec.spring_stiffness": ("N/m", "Linear spring to the start position of the centre of mass."),
    "FreeBodyEntrySpec.spring_damping": ("N s/m", "Damper of that spring."),
    "FreeBodyEntrySpec.torsion_stiffness": ("N m/rad", "Torsion spring to the start orientation (torque -k_r theta)."),
    "FreeBodyEntrySpec.torsion_damping": ("N m s/rad", "Damper of that torsion spring."),
    "PendulumSpec.type": ("", "Selects this variant."),
    "PendulumSpec.body": ("", "Machine body name of the bob."),
    "PendulumSpec.length": ("m", "Pendulum length (pivot to bob centre)."),
    "PendulumSpec.mass": ("kg", "Bob mass."),
    "PendulumSpec.gravity": ("m/s^2", "Gravitational acceleration."),
    "PendulumSpec.damping": ("N m s/rad", "Viscous damping at the pivot."),
    "PendulumSpec.phi0": ("rad", "Initial angle from hanging down."),
    "PendulumSpec.omega0": ("rad/s", "Initial angular velocity."),
    "PendulumSpec.pivot": ("m", "Pivot position."),
    "PendulumSpec.axis": (NO_UNIT, "Rotation axis."),
    "PendulumSpec.down": (NO_UNIT, "Direction of hanging down."),
    "PendulumSpec.bob_inertia": ("kg m^2", "Inertia of the bob about its own centre."),
    "PendulumSpec.integrator": ("", "Integrator of the pendulum equation."),
    "MotorSpec.rated_power": ("W", "Rated power."),
    "MotorSpec.rated_speed_rpm": ("1/min", "Rated speed."),
    "MotorSpec.pole_pairs": (NO_UNIT, "Pole pairs."),
    "MotorSpec.breakdown_factor": (NO_UNIT, "Breakdown torque / rated torque."),
    "MotorSpec.breakdown_slip": (NO_UNIT, "Slip at the breakdown torque (Kloss)."),
    "MotorSpec.inertia": ("kg m^2", "Rotor inertia of the motor."),
    "RampSpec.f_end": ("Hz", "Supply frequency at the end of the ramp."),
    "RampSpec.ramp_time": ("s", "Duration of the ramp."),
    "RampSpec.f_start": ("Hz", "Supply frequency at the start."),
    "RampSpec.t_start": ("s", "Time the ramp starts."),
    "MotorRotorSpec.type": ("", "Selects this variant."),
    "MotorRotorSpec.body": ("", "Machine body name of the rotor."),
    "MotorRotorSpec.motor": ("", "Induction motor data."),
    "MotorRotorSpec.ramp": ("", "Frequency ramp of the inverter."),
    "MotorRotorSpec.ratio": (NO_UNIT, "Gear ratio w_motor / w_rotor."),
    "MotorRotorSpec.rotor_inertia": ("kg m^2", "Inertia of the driven rotor."),
    "MotorRotorSpec.viscous_friction": ("N m s/rad", "Viscous bearing friction."),
    "MotorRotorSpec.coulomb_friction": ("N m", "Coulomb bearing friction torque."),
    "MotorRotorSpec.friction_speed": ("rad/s", "Speed scale w_eps of the smoothed Coulomb friction, T_c tanh(w / w_eps)."),
    "MotorRotorSpec.theta0": ("rad", "Initial rotor angle."),
    "MotorRotorSpec.omega0": ("rad/s", "Initial rotor angular velocity."),
    "MotorRotorSpec.center": ("m", "Point on the rotor axis."),
    "MotorRotorSpec.axis": (NO_UNIT, "Rotor axis."),
    "MotorRotorSpec.eccentric_mass": ("kg", "Eccentric (unbalanced) mass on the rotor."),
    "MotorRotorSpec.eccentric_radius": ("m", "Radius of the eccentric mass."),
    "MotorRotorSpec.gravity": ("m/s^2", "Gravitational acceleration acting on the eccentric mass."),
    "MotorRotorSpec.rated_frequency": ("Hz", "Supply frequency at which the motor data hold."),
    "MotorRotorSpec.eccentric_phase": ("rad", "Angle of the eccentric mass from hanging down at theta = 0."),
    "MotorRotorSpec.breakdown_scaling": ("", "Breakdown torque constant or scaled with the supply frequency."),
    "FmuMachineSpec.type": ("", "Selects this variant."),
    "FmuMachineSpec.fmu": ("", "Path of the .fmu file, relative to the case file."),
    "FmuMachineSpec.interface": ("", "FMI interface used."),
    "FmuMachineSpec.parameters": ("", "FMU parameters set before initialisation (name -> value, FMU units)."),
    "FmuMachineSpec.variables": ("", "Which FMU variables take the loads and give the body states."),
    "FmuMachineSpec.integrator": ("", "Integrator for model exchange (not allowed with co-simulation)."),
    "FmuMachineSpec.tolerance": (NO_UNIT, "Tolerance passed to fmi2SetupExperiment."),
    "FmuMachineSpec.logging_on": ("", "Let the FMU log."),
    "FmuMachineSpec.instance_name": ("", "Instance name handed to the FMU."),
    "FmuVariableMap.bodies": ("", "Machine body name -> its inputs and outputs."),
    "FmuVariableMap.signals": ("", "FMU variables reported as signals (default: all outputs)."),
    "FmuBodyMap.inputs": ("", "FMU inputs that take the body's load."),
    "FmuBodyMap.outputs": ("", "FMU outputs that give the body's state."),
    "FmuVariable.variable": ("", "FMU variable name (a plain string is shorthand for this key)."),
    "FmuVariable.scale": (NO_UNIT, "Factor: value = scale * x + offset (unit FMU / dembody)."),
    "FmuVariable.offset": ("FMU unit", "Offset: value = scale * x + offset."),
}
# FMU input and output components: unit and description by component name.
for _axis in "xyz":
    FIELD_NOTES[f"FmuBodyInputs.force_{_axis}"] = ("N", f"FMU input that takes the force, {_axis} component.")
    FIELD_NOTES[f"FmuBodyInputs.torque_{_axis}"] = ("N m", f"FMU input that takes the torque about the "
                                                          f"reference point, {_axis} component.")
    FIELD_NOTES[f"FmuBodyOutputs.position_{_axis}"] = ("m", f"FMU output giving the position, {_axis}.")
    FIELD_NOTES[f"FmuBodyOutputs.angle_{_axis}"] = ("rad", f"FMU output giving the rotation about world {_axis}.")
    FIELD_NOTES[f"FmuBodyOutputs.velocity_{_axis}"] = ("m/s", f"FMU output giving the velocity, {_axis}.")
    FIELD_NOTES[f"FmuBodyOutputs.angular_velocity_{_axis}"] = ("rad/s", f"FMU output giving the angular "
                                                                      f"velocity, {_axis}.")
for _c in "wxyz":
    FIELD_NOTES[f"FmuBodyOutputs.quaternion_{_c}"] = (NO_UNIT, f"FMU output giving the orientation "
                                                               f"quaternion, {_c} (give all four).")
del _axis, _c


@dataclass(frozen=True)
class KeyEntry:
    """One key of the case file: `path` (dotted), the model class and field it comes from, and the
    rendered type, unit, default, allowed range and description."""

    path: str
    owner: str
    field: str
    type: str
    unit: str
    default: str
    allowed: str
    description: str


@dataclass(frozen=True)
class Section:
    """The keys of one model at one path: heading path, the model's docstring and its entries."""

    path: str
    model: str
    doc: str
    entries: tuple[KeyEntry, ...]


# ---------------------------------------------------------------- type analysis
def _strip(tp):
    """(bare type, extra metadata, discriminator) of a possibly `Annotated` type."""
    metadata: list = []
    discriminator = None
    while typing.get_origin(tp) is typing.Annotated:
        args = typing.get_args(tp)
        tp = args[0]
        for extra in args[1:]:
            if isinstance(extra, FieldInfo):
                metadata.extend(extra.metadata)
                if isinstance(extra.discriminator, str):
                    discriminator = extra.discriminator
            else:
                metadata.append(extra)
    return tp, metadata, discriminator


def _is_union(tp) -> bool:
    return typing.get_origin(tp) in (typing.Union, types.UnionType)


def _is_model(tp) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _without_none(tp):
    """(type without None, True if None was allowed)."""
    if _is_union(tp):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) < len(typing.get_args(tp)):
            return (args[0] if len(args) == 1 else typing.Union[tuple(args)]), True
    return tp, False


def _type_name(tp) -> str:
    """Short human name of a type."""
    tp, _, _ = _strip(tp)
    tp, optional = _without_none(tp)
    tp, _, _ = _strip(tp)
    suffix = " or null" if optional else ""
    origin = typing.get_origin(tp)
    if tp is float:
        name = "float"
    elif tp is bool:
        name = "bool"
    elif tp is int:
        name = "int"
    elif tp is str:
        name = "string"
    elif origin is typing.Literal:
        name = "choice"
    elif _is_model(tp):
        name = "mapping"
    elif _is_union(tp):
        members = [_strip(a)[0] for a in typing.get_args(tp)]
        name = "mapping, one of the variants" if all(_is_model(m) for m in members) else \
            " or ".join(_type_name(m) for m in members)
    elif origin is tuple:
        args = typing.get_args(tp)
        kinds = {_type_name(a) for a in args}
        name = f"list of {len(args)} {kinds.pop()}s" if len(kinds) == 1 else \
            "[" + ", ".join(_type_name(a) for a in args) + "]"
    elif origin is list:
        name = f"list of {_plural(_type_name(typing.get_args(tp)[0]))}"
    elif origin is dict:
        name = f"mapping name -> {_type_name(typing.get_args(tp)[1])}"
    else:
        name = getattr(tp, "__name__", str(tp))
    return name + suffix


def _plural(name: str) -> str:
    if name == "mapping, one of the variants":
        return "mappings, each one of the variants"
    return name if name.startswith(("list", "mapping name")) or " or " in name else name + "s"


def _is_numeric(tp) -> bool:
    """True for float and int values and tuples, lists and dicts of them (not bool)."""
    tp, _, _ = _strip(tp)
    tp, _ = _without_none(tp)
    tp, _, _ = _strip(tp)
    if tp in (float, int):
        return True
    origin = typing.get_origin(tp)
    if origin in (tuple, list):
        return all(_is_numeric(a) for a in typing.get_args(tp))
    return False


def _literal_choices(tp) -> tuple | None:
    tp, _, _ = _strip(tp)
    tp, _ = _without_none(tp)
    tp, _, _ = _strip(tp)
    return typing.get_args(tp) if typing.get_origin(tp) is typing.Literal else None


# ---------------------------------------------------------------- rendering of values
def _value(v) -> str:
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, tuple):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, BaseModel):
        changed = v.model_dump(exclude_defaults=True)
        return "see below" if not changed else "{" + ", ".join(f"{k}: {_value(x)}" for k, x in changed.items()) + "}"
    return str(v)


def _default(info: FieldInfo) -> str:
    if info.default_factory is not None:
        return _value(info.default_factory())
    if info.default is PydanticUndefined:
        return "required"
    return _value(info.default)


def _allowed(tp, info: FieldInfo) -> str:
    """Allowed range from the constraints and choices."""
    metadata = list(info.metadata) + _strip(tp)[1]
    parts: list[str] = []
    lower = upper = None
    for m in metadata:
        if isinstance(m, at.Gt):
            lower = f"> {_value(m.gt)}"
        elif isinstance(m, at.Ge):
            lower = f">= {_value(m.ge)}"
        elif isinstance(m, at.Lt):
            upper = f"< {_value(m.lt)}"
        elif isinstance(m, at.Le):
            upper = f"<= {_value(m.le)}"
        elif type(m).__name__ == "AtLeast":  # dembody.io.limits.AtLeast: a physical minimum
            lower = f">= {_value(m.minimum)}"
        elif isinstance(m, at.MinLen):
            parts.append(f"at least {m.min_length} {'entry' if m.min_length == 1 else 'entries'}"
                         if not _is_str(tp) else f"at least {m.min_length} character")
        elif isinstance(m, at.MaxLen):
            parts.append(f"at most {m.max_length} entries")
    bounds = [b for b in (lower, upper) if b]
    if bounds:
        parts.insert(0, " and ".join(bounds))
    choices = _literal_choices(tp)
    if choices is not None:
        parts.insert(0, "one of " + ", ".join(f"`{c}`" for c in choices))
    return "; ".join(parts)


def _is_str(tp) -> bool:
    tp, _ = _without_none(_strip(tp)[0])
    return tp is str


def _notes(model: type[BaseModel], name: str, info: FieldInfo) -> tuple[str | None, str]:
    """(unit or None if unknown, description) of a field: the table first, then the field's own
    description with its leading unit."""
    for cls in model.__mro__:
        key = f"{cls.__name__}.{name}"
        if key in FIELD_NOTES:
            return FIELD_NOTES[key]
    desc = (info.description or "").strip()
    for unit in _KNOWN_UNITS:
        if desc == unit or desc.startswith(unit + ","):
            return unit, desc[len(unit):].lstrip(", ")
    return None, desc


# ---------------------------------------------------------------- the walk
def _children(tp, path: str) -> list[tuple[str, type[BaseModel]]]:
    """The models a field of type `tp` at `path` leads to, with the path of each."""
    tp, _, discriminator = _strip(tp)
    tp, _ = _without_none(tp)
    tp, _, inner_discriminator = _strip(tp)
    discriminator = discriminator or inner_discriminator
    origin = typing.get_origin(tp)
    if _is_model(tp):
        return [(path, tp)]
    if _is_union(tp):
        out = []
        for member in typing.get_args(tp):
            member = _strip(member)[0]
            if _is_model(member):
                key = discriminator or _literal_key(member)
                tag = _literal_choices(member.model_fields[key].annotation)[0] if key else member.__name__
                out.append((f"{path}{{{key}={tag}}}" if key else f"{path}{{{tag}}}", member))
        return out
    if origin is list:
        return _children(typing.get_args(tp)[0], f"{path}[]")
    if origin is dict:
        return _children(typing.get_args(tp)[1], f"{path}.<name>")
    return []


def _literal_key(model: type[BaseModel]) -> str | None:
    """The field of a union member that holds a single Literal tag (for unions without discriminator)."""
    for name, info in model.model_fields.items():
        choices = _literal_choices(info.annotation)
        if choices is not None and len(choices) == 1 and info.is_required():
            return name
    return None


def walk(root: type[BaseModel] | None = None) -> list[Section]:
    """Sections of the reference, depth first from `root` (default: `dembody.io.case.Case`). A model
    reached a second time (the same class at another path) is not expanded again: its row points to
    the section where it is described."""
    if root is None:
        from dembody.io.case import Case as root
    sections: list[Section] = []
    first_path: dict[type, str] = {}

    def visit(model: type[BaseModel], path: str) -> None:
        first_path[model] = path
        entries = []
        later: list[tuple[str, type[BaseModel]]] = []
        for name, info in model.model_fields.items():
            key = info.alias or name
            key_path = f"{path}.{key}" if path else key
            unit, text = _notes(model, name, info)
            numeric = _is_numeric(info.annotation)
            if unit is None:
                unit = UNKNOWN_UNIT if numeric else ""
            kids = _children(info.annotation, key_path)
            refs = []
            for kid_path, kid in kids:
                if kid in first_path:
                    refs.append(f"same keys as `{first_path[kid]}`" if kid_path == key_path else
                                f"`{kid_path}` has the same keys as `{first_path[kid]}`")
                else:
                    refs.append(f"keys in section `{kid_path}`")
                    later.append((kid_path, kid))
                    first_path[kid] = kid_path
            if refs:
                joined = "; ".join(refs)
                text = (text + " " if text else "") + joined[0].upper() + joined[1:] + "."
            entries.append(KeyEntry(key_path, model.__name__, name, _type_name(info.annotation), unit,
                                    _default(info), _allowed(info.annotation, info), text))
        sections.append(Section(path, model.__name__, _doc(model), tuple(entries)))
        for kid_path, kid in later:
            visit(kid, kid_path)

    visit(root, "")
    return sections


def _doc(model: type[BaseModel]) -> str:
    doc = model.__doc__ or ""
    if doc.startswith(("A base class for creating Pydantic models", "!!! abstract")):
        return ""
    return " ".join(doc.split())


def reachable_models(root: type[BaseModel], models_of) -> list[type[BaseModel]]:
    """Every model reachable from `root` through its fields' type annotations, each once, `root`
    first; `models_of(annotation)` yields the models one annotation names directly."""
    found: dict[type, None] = {}
    todo = [root]
    while todo:
        model = todo.pop()
        if model in found:
            continue
        found[model] = None
        for info in model.model_fields.values():
            todo.extend(models_of(info.annotation))
    return list(found)


def unused_notes(root: type[BaseModel] | None = None) -> list[str]:
    """Keys of `FIELD_NOTES` that no field reachable from `root` uses (a renamed or removed field)."""
    if root is None:
        from dembody.io.case import Case as root
    used: set[str] = set()
    for model in reachable_models(root, lambda tp: (kid for _, kid in _children(tp, ""))):
        for name in model.model_fields:
            for cls in model.__mro__:
                if f"{cls.__name__}.{name}" in FIELD_NOTES:
                    used.add(f"{cls.__name__}.{name}")
                    break
    return sorted(set(FIELD_NOTES) - used)


def key_paths(root: type[BaseModel] | None = None) -> list[str]:
    """Every key path of the case file, in reference order."""
    return [e.path for s in walk(root) for e in s.entries]


# ---------------------------------------------------------------- Markdown
def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render(root: type[BaseModel] | None = None) -> str:
    """The Markdown reference of the case file."""
    lines = [
        "# Case-file reference",
        "",
        "<!-- Generated by `python -m dembody.io.case_reference` from the schema (dembody.io.case.Case);",
        "     do not edit by hand. tests/unit/test_case_reference.py fails when it is out of date. -->",
        "",
        "A case is a YAML (`.yaml`, `.yml`) or TOML (`.toml`) file; every key below is checked when the case",
        "is read, an unknown key is an error, and an error names the key, the value and what is allowed.",
        "Units are SI; angles in degrees where the unit says `deg`, else radians. Relative paths (STL",
        "meshes, FMUs) are relative to the case file. `dembody check CASE` validates a case and prints its",
        "time-step estimates without running it. The equations behind the contact settings are in",
        "[theory.md](theory.md); a worked example is [tutorial.md](tutorial.md).",
        "",
        "Key paths: `a.b` is key `b` inside mapping `a`; `a[]` an element of list `a`; `a.<name>` a value",
        "of a mapping whose keys you choose (material names, body names); `a{type=plane}` the variant of",
        "`a` selected by `type: plane`. Unit `-` is a dimensionless number or a count. Default `required`",
        "means the key must be given; `null` means absent (the description says what happens then).",
        "",
    ]
    sections = walk(root)
    lines.append("Sections: " + ", ".join(f"`{s.path or '(top level)'}`" for s in sections) + ".")
    lines.append("")
    for s in sections:
        lines.append(f"## `{s.path}`" if s.path else "## Top level")
        lines.append("")
        if s.doc:
            lines.append(f"{s.doc} (`{s.model}`)")
        else:
            lines.append(f"(`{s.model}`)")
        lines.append("")
        lines.append("| key | type | unit | default | allowed | description |")
        lines.append("|---|---|---|---|---|---|")
        for e in s.entries:
            lines.append("| " + " | ".join(_cell(x) for x in (f"`{e.path}`", e.type, e.unit, e.default, e.allowed,
                                                                e.description)) + " |")
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Write (or with --check, compare) the reference; returns the exit status."""
    parser = argparse.ArgumentParser(description="Generate docs/case_reference.md from the case schema.")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUTPUT, help="file to write")
    parser.add_argument("--check", action="store_true", help="only compare; exit status 1 if out of date")
    args = parser.parse_args(argv)
    text = render()
    if args.check:
        current = args.out.read_text(encoding="utf-8") if args.out.is_file() else ""
        if current != text:
            print(f"{args.out} is out of date; run: {REGENERATE_COMMAND}", file=sys.stderr)
            return 1
        return 0
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text, encoding="utf-8")
    print(f"wrote {args.out} ({len(key_paths())} keys)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
