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

Checkpoints (`state_dict` / `load_state_dict`): the engine's keys, the coupling's own state under
`coupling/` (machine time, exchange counter, the previous loads of the extrapolation, start time) and
the machine's `MachineCheckpoint.machine_state()` under `machine/`, so a coupled run resumes bit for
bit, in the same or a new process.
"""

from __future__ import annotations

import logging

import numpy as np

from dembody.engine.simulation import Simulation
from dembody.mbs.protocol import (
    MachineCheckpoint,
    MachineModel,
    MachineStateError,
    MachineThroughDicts,
    machine_state_missing,
)

log = logging.getLogger("dembody.coupling")

MACHINE_PREFIX, COUPLING_PREFIX = "machine/", "coupling/"
COUPLING_STATE_FORMAT = 1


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
        self._initial_time = sim.time
        self._steps = 0
        self._initialized = False
        self._warned_no_state = False
        # Machine rows and simulation rows of the mapped bodies.
        sim_rows = {b.name: k for k, b in enumerate(sim.bodies)}
        self._machine_rows = np.array([names.index(m) for m in self.body_map], np.int64)
        self._sim_rows = np.array([sim_rows[s] for s in self.body_map.values()], np.int64)
        self._n_machine = len(names)
        self._previous_loads = None

    def initialize(self) -> None:
        """Start the machine at the simulation's time and put the bodies where it says."""
        self.machine.initialize(self.sim.time)
        self._machine_time = self._initial_time = self.sim.time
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

    def coupling_state(self) -> dict[str, np.ndarray]:
        """The coupling's own state, keys under `coupling/`: start time and machine time [s], the
        count of DEM steps since the start (`steps`), the set-up (`every`, `extrapolate`) and the
        previous loads of the extrapolation (force [N], torque [N m], rows of the mapped bodies)."""
        p = COUPLING_PREFIX
        d = {p + "format": np.array(COUPLING_STATE_FORMAT, np.int64), p + "initial_time": np.array(self._initial_time),
             p + "machine_time": np.array(self._machine_time), p + "steps": np.array(self._steps, np.int64),
             p + "every": np.array(self.every, np.int64), p + "extrapolate": np.array(bool(self.extrapolate)),
             p + "has_previous_loads": np.array(self._previous_loads is not None)}
        if self._previous_loads is not None:
            d[p + "previous_force"], d[p + "previous_torque"] = (a.copy() for a in self._previous_loads)
        return d

    def state_dict(self) -> dict[str, np.ndarray]:
        """Everything that determines the future of the coupled run (for exact restarts): the engine's
        `Simulation.state_dict()`, `coupling_state()` and the machine's `machine_state()` under
        `machine/`. A machine that cannot give its state (`MachineStateError`: no `machine_state`, an
        FMU without canSerializeFMUstate) leaves the reason under `machine/unavailable` instead, with
        one warning: the run goes on, and `load_state_dict` of that checkpoint refuses with the reason."""
        if not self._initialized:
            raise RuntimeError("CoupledSimulation.state_dict called before initialize()")
        d = self.sim.state_dict()
        d.update(self.coupling_state())
        try:
            if not isinstance(self.machine, MachineCheckpoint):
                raise MachineStateError(machine_state_missing(self.machine))
            machine = self.machine.machine_state()
        except MachineStateError as err:
            d[MACHINE_PREFIX + "unavailable"] = np.array(str(err))
            if not self._warned_no_state:
                log.warning("checkpoints of this coupled run cannot be resumed: %s", err)
                self._warned_no_state = True
        else:
            d.update({MACHINE_PREFIX + k: v for k, v in machine.items()})
        return d

    def load_state_dict(self, d: dict[str, np.ndarray]) -> None:
        """Restore a `state_dict` into a coupled simulation built from the same case (the machine
        may be fresh, not yet initialized): the machine, the coupling and the engine. The next step
        continues exactly as the original run would. Raises `MachineStateError` saying why when the
        checkpoint holds no usable machine state (nothing of the engine is changed then)."""
        if MACHINE_PREFIX + "unavailable" in d:
            raise MachineStateError(f"the checkpoint holds no machine state: {d[MACHINE_PREFIX + 'unavailable'][()]}")
        p = COUPLING_PREFIX
        if p + "steps" not in d:
            raise MachineStateError("the checkpoint holds no coupling or machine state (it was written without a "
                                    "machine, or by a dembody before coupled checkpoints)")
        for key, mine in (("every", self.every), ("extrapolate", bool(self.extrapolate))):
            saved = d[p + key].item()
            if saved != mine:
                raise MachineStateError(f"coupling.{key}: the checkpoint was written with {saved!r}, this coupling "
                                        f"has {mine!r}")
        machine = {k[len(MACHINE_PREFIX):]: v for k, v in d.items() if k.startswith(MACHINE_PREFIX)}
        if not isinstance(self.machine, MachineCheckpoint):
            raise MachineStateError(machine_state_missing(self.machine))
        self.machine.restore_machine_state(machine)
        self.sim.load_state_dict({k: v for k, v in d.items() if not k.startswith((MACHINE_PREFIX, p))})
        self._initial_time = float(d[p + "initial_time"])
        self._machine_time = float(d[p + "machine_time"])
        self._steps = int(d[p + "steps"])
        self._previous_loads = ((d[p + "previous_force"].astype(np.float64, copy=True),
                                 d[p + "previous_torque"].astype(np.float64, copy=True))
                                if bool(d[p + "has_previous_loads"]) else None)
        self._initialized = True

    def close(self) -> None:
        """Release the machine (FMU instances are freed)."""
        self.machine.terminate()

    def __enter__(self) -> "CoupledSimulation":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
