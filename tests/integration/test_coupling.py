"""The coupling loop: order of exchange, coupling interval, errors, and the FMU freed on exit."""

import math

import numpy as np
import pytest

from dembody.bodies import RigidBody
from dembody.coupling import CoupledSimulation
from dembody.engine.simulation import ContactSettings, Simulation
from dembody.materials import MaterialTable, preset
from dembody.mbs.integrators import make_integrator
from dembody.mbs.pendulum import MachinePendulum


def free_pendulum_sim(every=1):
    table = MaterialTable()
    table.add(preset("steel"))
    sim = Simulation(table, ContactSettings(rolling="none"), dt=1e-4, gravity=(0, 0, 0),
                     domain=((-2, -2, -1), (2, 2, 1)), bodies=[RigidBody("bob", [], material="steel")])
    machine = MachinePendulum(length=1.0, mass=2.0, phi0=math.pi / 2, integrator=make_integrator("rk4", step=1e-4))
    return CoupledSimulation(sim, machine, every=every), sim, machine


@pytest.mark.parametrize("every", [1, 5])
def test_body_follows_machine_state(every):
    """Without contacts the body is wherever the machine's pendulum is (swing of a free pendulum),
    also when the machine is coupled only every 5th DEM step (the body moves on with its twist)."""
    coupled, sim, machine = free_pendulum_sim(every)
    coupled.step(2000)  # 0.2 s
    st = machine.body_states()["bob"]
    np.testing.assert_allclose(sim.body("bob").reference_point_world(), st.position, atol=1e-9)
    # Free fall from horizontal for 0.2 s: the angle has dropped by about g t^2 / 2 / L = 0.196 rad.
    phi = math.atan2(st.position[0], -st.position[1])
    assert phi == pytest.approx(math.pi / 2 - 0.196, abs=0.01)
    coupled.close()


def test_unknown_body_in_map_is_named():
    coupled, sim, machine = free_pendulum_sim()
    with pytest.raises(ValueError, match="machine body 'arm' is not in the machine"):
        CoupledSimulation(sim, machine, body_map={"arm": "bob"})
    with pytest.raises(KeyError, match="body 'crank' is not defined"):
        CoupledSimulation(sim, machine, body_map={"bob": "crank"})
    with pytest.raises(ValueError, match="coupling.every"):
        CoupledSimulation(sim, machine, every=0)
