"""The engine's parts: frozen model, generic checkpoint of the state, the split step and the machines'
array door built on their dicts."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from dembody.bodies import MotionRotation, RigidBody
from dembody.engine.model import ContactSettings
from dembody.engine.simulation import Simulation
from dembody.engine.state import SimulationState
from dembody.engine.walls import WallPlane
from dembody.geometry.mesh import box
from dembody.io.case import Case
from dembody.materials import MaterialTable, preset
from dembody.mbs.pendulum import MachinePendulum
from dembody.mbs.protocol import BodyLoad


def _sim() -> Simulation:
    table = MaterialTable()
    table.add(preset("steel"), "steel")
    table.add(preset("pvc"), "pvc")
    drum = RigidBody("paddle", meshes=[box((0.04, 0.01, 0.02))], position=[0.0, 0.0, 0.03],
                     motion=MotionRotation((0, 1, 0), (0, 0, 0.03), 2.0))
    sim = Simulation(table, ContactSettings(), dt=2e-5, domain=((-0.1, -0.1, -0.05), (0.1, 0.1, 0.2)),
                     walls=[WallPlane((0, 0, 0), (0, 0, 1), "steel")], bodies=[drum])
    # A row resting on the floor and one on the turning paddle (overlaps 0.2 um), touching each other.
    floor = np.c_[np.linspace(-0.03, 0.03, 16), np.zeros(16), np.full(16, 0.002 - 2e-7)]
    top = np.c_[np.linspace(-0.015, 0.015, 8), np.zeros(8), np.full(8, 0.042 - 2e-7)]
    sim.insert_spheres(np.r_[floor, top], np.full(24, 0.004), "pvc")
    return sim


def test_checkpoint_holds_every_declared_field_and_restores_the_same_state():
    """`SimulationState.to_dict` writes one key (or one per body) for each field declared with a key,
    and a restore into a fresh simulation gives the same checkpoint and the same next steps, bit for bit."""
    warnings.simplefilter("ignore")
    a = _sim()
    a.step(30)
    d = a.state_dict()
    for f in SimulationState.checkpoint_fields():
        key = f.metadata["key"]
        assert any(k.startswith(key.split("{}")[0]) for k in d), key
    b = Simulation(a.materials, a.contact, dt=a.dt, domain=a.domain, walls=a.walls_spec,
                   bodies=[RigidBody("paddle", meshes=[box((0.04, 0.01, 0.02))], position=[0.0, 0.0, 0.03],
                                     motion=MotionRotation((0, 1, 0), (0, 0, 0.03), 2.0))])
    b.load_state_dict(d)
    again = b.state_dict()
    assert sorted(again) == sorted(d)
    for k in d:
        assert np.array_equal(again[k], d[k]), k
    a.step(20)
    b.step(20)
    for name in ("position", "velocity", "angular_velocity", "force", "torque"):
        assert np.array_equal(getattr(a.particles, name), getattr(b.particles, name)), name
    assert np.array_equal(a.bodies[0].torque, b.bodies[0].torque)
    assert a.state.mesh_contacts.sum() > 0 and a.state.wall_contacts.sum() > 0 and a.pair_contact_count() > 0


def test_split_step_equals_step_and_refuses_misuse():
    """`step_begin` + `step_finish` is `step(1)` bit for bit; a second begin or a finish without a
    begin is refused by name."""
    warnings.simplefilter("ignore")
    a, b = _sim(), _sim()
    a.step(5)
    for _ in range(5):
        b.step_begin()
        b.step_finish()
    assert np.array_equal(a.particles.position, b.particles.position)
    b.step_begin()
    with pytest.raises(RuntimeError, match="step_begin: the step begun last is not finished"):
        b.step_begin()
    b.step_finish()
    with pytest.raises(RuntimeError, match="step_finish: no step is begun"):
        b.step_finish()


def test_model_and_contact_settings_are_frozen_and_the_case_uses_them():
    """The contact choice is fixed per simulation; the case file's `contact` section is the same class."""
    sim = _sim()
    with pytest.raises(Exception, match="frozen"):
        sim.contact.friction_convention = "liggghts"
    with pytest.raises(AttributeError, match="Simulation.dt is part of the frozen model"):
        sim.dt = 1e-5
    assert Case.model_fields["contact"].annotation is ContactSettings
    assert ContactSettings(normal="hooke", hooke_normal_stiffness=7e3).tangential_stiffness == 2e3


def test_array_door_of_a_dict_machine_carries_the_dict_values_bit_for_bit():
    """`MachineArraysFromDicts`: the arrays are the dicts' values; loads given as arrays reach the
    machine as the same `apply_loads` would (the same next state)."""
    a, b = MachinePendulum(phi0=0.4), MachinePendulum(phi0=0.4)
    a.initialize(0.0)
    b.initialize(0.0)
    st = a.body_states()[a.body_names()[0]]
    pos, quat, vel, omega = a.body_state_arrays()
    for got, want in zip((pos[0], quat[0], vel[0], omega[0]),
                         (st.position, st.quaternion, st.velocity, st.angular_velocity)):
        assert np.array_equal(got, want)
    force, torque = np.array([[0.3, -1.2, 0.0]]), np.array([[0.0, 0.0, 0.05]])
    a.apply_load_arrays(force, torque)
    b.apply_loads({b.body_names()[0]: BodyLoad(force[0].copy(), torque[0].copy())})
    a.step(0.0, 0.01)
    b.step(0.0, 0.01)
    assert np.array_equal(a.body_state_arrays()[0], b.body_state_arrays()[0])
    assert not np.array_equal(a.body_state_arrays()[0], pos)   # it moved
    with pytest.raises(ValueError, match=r"apply_load_arrays: force and torque have shapes \(2, 3\)"):
        a.apply_load_arrays(np.zeros((2, 3)), np.zeros((2, 3)))


def _crossing_sim(remove_at: str) -> Simulation:
    """Two spheres in free flight (no gravity), one flying up into a deletion box at z > 0.05 m."""
    from dembody.engine.state import DeletionRegion
    from dembody.particles.insertion import RegionBox

    table = MaterialTable()
    table.add(preset("pvc"), "pvc")
    cut = DeletionRegion(RegionBox((-1, -1, 0.05), (1, 1, 1)), "cut", remove_at=remove_at)
    sim = Simulation(table, ContactSettings(), dt=1e-5, gravity=(0, 0, 0), domain=((-1, -1, -1), (1, 1, 1)),
                     deletion_regions=[cut], skin=0.002)
    sim.insert_spheres(np.array([[0.0, 0.0, 0.0495], [0.05, 0.0, 0.0]]), np.full(2, 0.004), "pvc",
                       velocity=np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]]))
    return sim


def test_deletion_region_remove_at_step_or_at_the_next_motion_rebuild():
    """remove_at 'step': the sphere (1 m/s, 0.5 mm below the box) is removed on the first step after
    its centre enters (50 steps of 10 us); 'rebuild': it stays until it has moved more than half
    the 2 mm skin since the last build (100 steps), and is then removed with the same mass."""
    step_sim, rebuild_sim = _crossing_sim("step"), _crossing_sim("rebuild")
    mass = float(step_sim.particles.mass[0])
    step_sim.step(52)
    rebuild_sim.step(52)
    assert step_sim.particles.count == 1 and step_sim.deletion_regions[0].deleted_mass == pytest.approx(mass, rel=1e-12)
    assert rebuild_sim.particles.count == 2 and rebuild_sim.deletion_regions[0].deleted_count == 0
    rebuild_sim.step(50)        # 102 steps: 1.02 mm moved > skin / 2 since the build at step 0
    assert rebuild_sim.particles.count == 1
    assert rebuild_sim.deletion_regions[0].deleted_mass == pytest.approx(mass, rel=1e-12)


def test_deletion_region_remove_at_unknown_is_refused_with_the_allowed_values():
    with pytest.raises(ValueError, match=r"remove_at = 'never'.*allowed: 'step', 'rebuild'"):
        _crossing_sim("never")
