"""The builders: a validated `Case` into a ready `Simulation` (`build_simulation`), its machine
section into a `MachineModel` (`build_machine`) and both into a `CoupledSimulation`
(`build_coupled`). Problems raise `CaseError` naming the section."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dembody.bodies import RigidBody
from dembody.engine.simulation import DeletionRegion, Simulation
from dembody.geometry.rotation import quaternion_to_matrix
from dembody.io.case import BodySpec, Case
from dembody.io.machine_spec import (
    FmuMachineSpec,
    FreeBodiesSpec,
    MachineSpecError,
    MotorRotorSpec,
    PendulumSpec,
    parse_machine,
)
from dembody.io.schema import CaseError
from dembody.materials import MaterialTable, PairOverride


def build_machine(spec, base_dir: Path | str = ".", bodies: list | None = None):
    """The machine model of a validated machine spec (or of a dict, validated first); FMU paths
    are relative to `base_dir`; `bodies`: the case's body specs (a free-body machine takes their
    poses and meshes)."""
    from dembody.mbs.motor import FrequencyRamp, MotorKloss
    from dembody.mbs.motor_rotor import MachineMotorRotor
    from dembody.mbs.pendulum import MachinePendulum

    if isinstance(spec, dict):
        spec = parse_machine(spec)
    if isinstance(spec, PendulumSpec):
        d = spec.model_dump(exclude={"type", "integrator"})
        return MachinePendulum(integrator=spec.integrator.build(), **d)
    if isinstance(spec, MotorRotorSpec):
        d = spec.model_dump(exclude={"type", "integrator", "motor", "ramp"})
        return MachineMotorRotor(motor=MotorKloss(**spec.motor.model_dump()), ramp=FrequencyRamp(**spec.ramp.model_dump()),
                                 integrator=spec.integrator.build(), **d)
    if isinstance(spec, FreeBodiesSpec):
        return _free_bodies(spec, bodies)
    if isinstance(spec, FmuMachineSpec):
        from dembody.fmi.machine3 import open_fmu_machine  # MachineFmu (FMI 2.0) or MachineFmu3 (FMI 3.0)

        path = Path(spec.fmu)
        if not path.is_absolute():
            path = Path(base_dir) / path
        integ = spec.integrator.build() if spec.integrator is not None else None
        return open_fmu_machine(path, spec.variables, interface=spec.interface, parameters=dict(spec.parameters),
                                integrator=integ, instance_name=spec.instance_name, tolerance=spec.tolerance,
                                logging_on=spec.logging_on)
    raise MachineSpecError(f"not a machine spec: {type(spec).__name__}")


def _free_bodies(spec, bodies):
    """`MachineFreeBodies` of a free-body spec and the case's body specs."""
    from dembody.geometry.mass_properties import mesh_mass_properties
    from dembody.geometry.mesh import merge
    from dembody.mbs.free_body import FreeBody, MachineFreeBodies

    by_name = {b.name: b for b in (bodies or [])}
    made = []
    for k, entry in enumerate(spec.bodies):
        body = by_name.get(entry.name)
        if body is None:
            raise MachineSpecError(f"machine.bodies.{k}.name = {entry.name!r} is not a case body (allowed: "
                                   f"{', '.join(sorted(by_name)) or 'none defined'})")
        rigid = body.build()
        if entry.density is not None:
            if not rigid.meshes:
                raise MachineSpecError(f"machine.bodies.{k}: body {entry.name!r} has no mesh to take its mass from; "
                                       "allowed: give mass, inertia and centre_of_mass")
            props = mesh_mass_properties(merge(rigid.meshes, entry.name), entry.density)
            mass, inertia, com = props.mass, props.inertia_com, props.centre_of_mass
        else:
            mass, inertia = entry.mass, entry.inertia
            com = entry.centre_of_mass if entry.centre_of_mass is not None else (0.0, 0.0, 0.0)
        omega = np.asarray(rigid.angular_velocity, float)
        offset = quaternion_to_matrix(rigid.quaternion) @ np.asarray(com, float)
        made.append(FreeBody(entry.name, mass, inertia, position=tuple(rigid.position), quaternion=tuple(rigid.quaternion),
                             velocity=tuple(np.asarray(rigid.velocity, float) + np.cross(omega, offset)),
                             angular_velocity=tuple(omega), centre_of_mass=tuple(np.asarray(com, float)),
                             reference_point=tuple(rigid.reference_point), gravity=tuple(entry.gravity),
                             lock_force=tuple(entry.lock_force), lock_torque=tuple(entry.lock_torque),
                             spring_stiffness=entry.spring_stiffness, spring_damping=entry.spring_damping,
                             torsion_stiffness=entry.torsion_stiffness, torsion_damping=entry.torsion_damping))
    return MachineFreeBodies(made)


def _build_body(k: int, spec: BodySpec) -> RigidBody:
    try:
        return spec.build()
    except ValueError as err:
        raise CaseError(f"bodies.{k} ('{spec.name}'): {err}") from None


def build_coupled(case: Case, sim: Simulation):
    """The `CoupledSimulation` of a case with a machine (FMU paths already absolute), or None."""
    if case.machine is None:
        return None
    from dembody.coupling import CoupledSimulation

    try:
        machine = build_machine(case.machine, bodies=case.bodies)
    except (ValueError, OSError, RuntimeError) as err:  # FmuError is a RuntimeError
        raise CaseError(f"machine: {err}") from None
    try:
        return CoupledSimulation(sim, machine, case.coupling.bodies, every=case.coupling.every,
                                 extrapolate=case.coupling.extrapolate_loads)
    except (ValueError, KeyError) as err:
        machine.terminate()
        raise CaseError(f"coupling: {err}") from None


def build_simulation(case: Case, insert: bool = True) -> Simulation:
    """A ready-to-run `Simulation` of `case`: particles inserted and the time step checked (with
    `insert` False the particles come later, from a checkpoint)."""
    table = MaterialTable()
    for name, spec in case.materials.items():
        table.add(spec.build(name), spec.preset)
    for inter in case.interactions:
        table.overrides[frozenset(inter.materials)] = PairOverride(
            restitution=inter.restitution, friction=inter.friction, rolling_friction=inter.rolling_friction,
            cohesion_energy_density=inter.cohesion_energy_density)
    try:
        sim = Simulation(table, case.contact, dt=case.time.step, gravity=case.gravity,
                         domain=(case.domain.min, case.domain.max), walls=[w.build() for w in case.walls],
                         skin=case.neighbour.skin,
                         deletion_regions=[DeletionRegion(d.region.build(), d.name, remove_at=d.remove_at) for d in case.deletion],
                         max_impact_speed=case.time.max_impact_speed,
                         allow_unsafe_time_step=case.time.allow_unsafe_step,
                         bodies=[_build_body(k, b) for k, b in enumerate(case.bodies)],
                         insertions=[i.build() for i in case.insertions])
        for body_spec in case.bodies:
            if body_spec.spheres and insert:
                body = sim.body(body_spec.name)
                first = sim.particles.count
                points = [body.position + body.rotation @ np.asarray(s.offset) for s in body_spec.spheres]
                sim.insert_spheres(points, [s.diameter for s in body_spec.spheres], body_spec.material)
                sim.attach_particles(sim.particles.ids[first:], body_spec.name)
        for sp in case.spheres if insert else []:
            sim.insert_spheres([sp.position], [sp.diameter], sp.material, velocity=[sp.velocity])
        for k, ins in enumerate(case.particles if insert else []):
            try:
                sim.insert_packed(ins.region.build(), ins.size.build(), ins.material, seed=ins.seed, count=ins.count,
                                  mass=ins.mass, fill_height=ins.fill_height, velocity=ins.velocity,
                                  packing_fraction=ins.packing_fraction)
            except ValueError as err:
                raise CaseError(f"particles.{k}: {err}") from None
        for k, g in enumerate(case.grains if insert else []):
            try:
                sim.insert_packed_clumps(g.region.build(), g.build_template(), g.material, g.count, seed=g.seed,
                                         velocity=g.velocity)
            except ValueError as err:
                raise CaseError(f"grains.{k}: {err}") from None
    except CaseError:
        raise
    except ValueError as err:
        raise CaseError(str(err)) from None
    if insert:
        sim.check_time_step()
    return sim


__all__ = ["build_coupled", "build_machine", "build_simulation"]
