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

Array path: a machine with many bodies may offer `body_state_arrays()` -> (positions [n, 3],
quaternions [n, 4], velocities [n, 3], angular velocities [n, 3]) at the reference points, rows in
`body_names()` order, and optionally `apply_load_arrays(force [n, 3], torque [n, 3])` (same meaning as
`apply_loads`). Then states go in through `Simulation.set_body_states` and loads come out of
`Simulation.body_load_arrays` in a few numpy calls instead of a Python loop over the bodies; other
machines use the dict path (`body_states` / `apply_loads`). Both paths give the same numbers.
"""

from __future__ import annotations

import numpy as np

from dembody.engine.simulation import Simulation
from dembody.mbs.protocol import BodyLoad, MachineModel


class CoupledSimulation:
    """A `Simulation` whose bodies (named as the machine's bodies, or mapped by `body_map`
    machine name -> simulation body name) are driven by `machine`."""

    def __init__(self, sim: Simulation, machine: MachineModel, body_map: dict[str, str] | None = None,
                 every: int = 1, extrapolate: bool = True, use_arrays: bool = True) -> None:
        if every < 1:
            raise ValueError(f"coupling.every = {every!r} is invalid; allowed: an integer >= 1 DEM steps")
        self.sim = sim
        self.machine = machine
        names = machine.body_names()
        self.body_map = dict(body_map) if body_map else {n: n for n in names}
        for machine_name, sim_name in self.body_map.items():
            if machine_name not in names:
                raise ValueError(f"coupling.body_map: machine body {machine_name!r} is not in the machine "
                                 f"(bodies: {', '.join(names)})")
            sim.body(sim_name)  # raises with the known names
        self.every = int(every)
        self.extrapolate = extrapolate
        self._previous: dict[str, tuple] = {}
        self._loads = {m: BodyLoad() for m in self.body_map}
        self._machine_time = sim.time
        self._steps = 0
        self._initialized = False
        # Array path (see the module docstring): machine rows and simulation rows of the mapped bodies.
        self.use_arrays = bool(use_arrays) and callable(getattr(machine, "body_state_arrays", None))
        self._loads_as_arrays = self.use_arrays and callable(getattr(machine, "apply_load_arrays", None))
        if self.use_arrays:
            sim_rows = {b.name: k for k, b in enumerate(sim.bodies)}
            self._machine_rows = np.array([names.index(m) for m in self.body_map], np.int64)
            self._sim_rows = np.array([sim_rows[s] for s in self.body_map.values()], np.int64)
            self._n_machine = len(names)
            self._previous_arrays = None

    def initialize(self) -> None:
        """Start the machine at the simulation's time and put the bodies where it says."""
        self.machine.initialize(self.sim.time)
        self._machine_time = self.sim.time
        self._set_states()
        self.sim.body_state_hook = self._hook
        self.sim.prepare()
        self._initialized = True

    def _set_states(self) -> None:
        if self.use_arrays:
            pos, quat, vel, omega = self.machine.body_state_arrays()
            m = self._machine_rows
            self.sim.set_body_states(pos[m], quat[m], vel[m], omega[m], indices=self._sim_rows,
                                     at_reference_point=True)
            return
        states = self.machine.body_states()
        for machine_name, sim_name in self.body_map.items():
            st = states[machine_name]
            self.sim.body(sim_name).set_reference_state(st.position, st.quaternion, st.velocity, st.angular_velocity)

    def _hook(self, sim: Simulation, t: float) -> None:
        self._steps += 1
        if self._steps % self.every:
            # Between coupling instants the bodies move on with the twist of the last exchange.
            for sim_name in self.body_map.values():
                sim.body(sim_name).advance(sim.dt)
            return
        if self._loads_as_arrays:
            self._apply_load_arrays(sim)
        else:
            self._apply_load_dicts(sim)
        interval = self.every * sim.dt
        self.machine.step(self._machine_time, interval)
        # Times as t0 + n dt, not a running sum (FMUs compare communication points).
        self._machine_time = sim.step_count * sim.dt
        self._set_states()

    def _apply_load_arrays(self, sim: Simulation) -> None:
        force_all, torque_all = sim.body_load_arrays()
        f, t = force_all[self._sim_rows], torque_all[self._sim_rows]
        if self.extrapolate and self._previous_arrays is not None:
            f0, t0 = self._previous_arrays
            fe, te = 1.5 * f - 0.5 * f0, 1.5 * t - 0.5 * t0
        else:
            fe, te = f, t
        self._previous_arrays = (f, t)
        force, torque = np.zeros((self._n_machine, 3)), np.zeros((self._n_machine, 3))
        force[self._machine_rows], torque[self._machine_rows] = fe, te
        self.machine.apply_load_arrays(force, torque)

    def _apply_load_dicts(self, sim: Simulation) -> None:
        for machine_name, sim_name in self.body_map.items():
            b = sim.body(sim_name)
            load = self._loads[machine_name]
            if self.extrapolate and machine_name in self._previous:
                f0, t0 = self._previous[machine_name]
                # Loads at the middle of the interval, extrapolated from the last two evaluations.
                load.force[:] = 1.5 * b.force - 0.5 * f0
                load.torque[:] = 1.5 * b.torque - 0.5 * t0
            else:
                load.force[:] = b.force
                load.torque[:] = b.torque
            self._previous[machine_name] = (b.force.copy(), b.torque.copy())
        self.machine.apply_loads(self._loads)

    def step(self, steps: int = 1) -> None:
        """Advance `steps` DEM steps (the machine follows every `every` steps)."""
        if not self._initialized:
            self.initialize()
        self.sim.step(steps)

    def close(self) -> None:
        """Release the machine (FMU instances are freed)."""
        self.sim.body_state_hook = None
        self.machine.terminate()

    def __enter__(self) -> "CoupledSimulation":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
