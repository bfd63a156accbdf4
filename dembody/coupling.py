"""The coupling loop: a machine model and the DEM engine in one program, exchanging body states and
contact loads every coupling interval (docs/reference_dissertation.md section 1; docs/theory.md, section Coupling).

Per DEM step from t to t + dt (coupling interval = `every` DEM steps, 1 by default):
1. particles: half kick with the loads at t, drift;
2. the machine takes the bodies' loads at t (held over the interval) and advances to t + dt; its
   body states at t + dt move the bodies, their meshes and carried particles;
3. contact loads at t + dt on particles and bodies (torques about the reference points);
4. particles: second half kick.
The machine therefore integrates with the loads of the last evaluation (zero-order hold), the usual
explicit co-simulation scheme; tests/verification/test_pendulum_impact.py measures what it costs in
energy.

The coupled step is driven from here by explicit calls: `Simulation.step_begin` (kick, drift, time,
walls, prescribed motions), the machine exchange, `Simulation.set_body_states`, `Simulation.step_finish`
(meshes, insertions, rebuild, loads, second kick). States and loads pass through the machine's array
door (`MachineModel.body_state_arrays` / `apply_load_arrays`; machines with dicts only inherit it from
`MachineArraysFromDicts`): states go in through `Simulation.set_body_states` and loads come out of
`Simulation.body_load_arrays` in a few numpy calls.
"""

from __future__ import annotations

import numpy as np

from dembody.engine.simulation import Simulation
from dembody.mbs.protocol import MachineModel, MachineThroughDicts


class CoupledSimulation:
    """A `Simulation` whose bodies (named as the machine's bodies, or mapped by `body_map`
    machine name -> simulation body name) are driven by `machine`. every: DEM steps per coupling
    interval; extrapolate: loads at the middle of the interval from the last two evaluations;
    use_arrays False: the machine is seen through its dict door only (`MachineThroughDicts`)."""

    def __init__(self, sim: Simulation, machine: MachineModel, body_map: dict[str, str] | None = None,
                 every: int = 1, extrapolate: bool = True, use_arrays: bool = True) -> None:
        if every < 1:
            raise ValueError(f"coupling.every = {every!r} is invalid; allowed: an integer >= 1 DEM steps")
        self.sim = sim
        self.machine = machine if use_arrays else MachineThroughDicts(machine)
        self.use_arrays = bool(use_arrays)
        names = machine.body_names()
        self.body_map = dict(body_map) if body_map else {n: n for n in names}
        for machine_name, sim_name in self.body_map.items():
            if machine_name not in names:
                raise ValueError(f"coupling.body_map: machine body {machine_name!r} is not in the machine "
                                 f"(bodies: {', '.join(names)})")
            sim.body(sim_name)  # raises with the known names
        self.every = int(every)
        self.extrapolate = extrapolate
        self._machine_time = sim.time
        self._steps = 0
        self._initialized = False
        # Machine rows and simulation rows of the mapped bodies.
        sim_rows = {b.name: k for k, b in enumerate(sim.bodies)}
        self._machine_rows = np.array([names.index(m) for m in self.body_map], np.int64)
        self._sim_rows = np.array([sim_rows[s] for s in self.body_map.values()], np.int64)
        self._n_machine = len(names)
        self._previous_loads = None

    def initialize(self) -> None:
        """Start the machine at the simulation's time and put the bodies where it says."""
        self.machine.initialize(self.sim.time)
        self._machine_time = self.sim.time
        self.pull_states()
        self.sim.prepare()
        self._initialized = True

    def pull_states(self) -> None:
        """Move the mapped bodies to the machine's current states (at their reference points)."""
        pos, quat, vel, omega = self.machine.body_state_arrays()
        m = self._machine_rows
        self.sim.set_body_states(pos[m], quat[m], vel[m], omega[m], indices=self._sim_rows, at_reference_point=True)

    def exchange(self) -> None:
        """The machine's part of a DEM step, between `Simulation.step_begin` and `step_finish`: at a
        coupling instant the loads go to the machine, it advances over the interval and its states at
        the new time move the bodies; between instants the bodies move on with the last twist."""
        sim = self.sim
        self._steps += 1
        if self._steps % self.every:
            for sim_name in self.body_map.values():
                sim.body(sim_name).advance(sim.dt)
            return
        self._apply_loads()
        self.machine.step(self._machine_time, self.every * sim.dt)
        # Times as t0 + n dt, not a running sum (FMUs compare communication points).
        self._machine_time = sim.step_count * sim.dt
        self.pull_states()

    def _apply_loads(self) -> None:
        force_all, torque_all = self.sim.body_load_arrays()
        f, t = force_all[self._sim_rows], torque_all[self._sim_rows]
        if self.extrapolate and self._previous_loads is not None:
            # Loads at the middle of the interval, extrapolated from the last two evaluations.
            f0, t0 = self._previous_loads
            fe, te = 1.5 * f - 0.5 * f0, 1.5 * t - 0.5 * t0
        else:
            fe, te = f, t
        self._previous_loads = (f, t)
        force, torque = np.zeros((self._n_machine, 3)), np.zeros((self._n_machine, 3))
        force[self._machine_rows], torque[self._machine_rows] = fe, te
        self.machine.apply_load_arrays(force, torque)

    def step(self, steps: int = 1) -> None:
        """Advance `steps` DEM steps (the machine follows every `every` steps)."""
        if not self._initialized:
            self.initialize()
        sim = self.sim
        with sim.threads_for_size():
            for s in range(steps):
                sim.step_begin()
                self.exchange()
                sim.step_finish(fuse_next=s < steps - 1)

    def close(self) -> None:
        """Release the machine (FMU instances are freed)."""
        self.machine.terminate()

    def __enter__(self) -> "CoupledSimulation":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
