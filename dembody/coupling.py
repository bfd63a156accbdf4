"""The coupling loop: a machine model and the DEM engine in one program, exchanging body states and
contact loads every coupling interval (REFERENCE.md section 1; DESIGN.md, the coupled step).

Per DEM step from t to t + dt (coupling interval = `every` DEM steps, 1 by default):
1. particles: half kick with the loads at t, drift;
2. the machine takes the bodies' loads at t (held over the interval) and advances to t + dt; its
   body states at t + dt move the bodies, their meshes and carried particles;
3. contact loads at t + dt on particles and bodies (torques about the reference points);
4. particles: second half kick.
The machine therefore integrates with the loads of the last evaluation (zero-order hold), the usual
explicit co-simulation scheme; tests/verification/test_pendulum_impact.py measures what it costs in
energy.
"""

from __future__ import annotations

from dembody.engine.simulation import Simulation
from dembody.mbs.protocol import BodyLoad, MachineModel


class CoupledSimulation:
    """A `Simulation` whose bodies (named as the machine's bodies, or mapped by `body_map`
    machine name -> simulation body name) are driven by `machine`."""

    def __init__(self, sim: Simulation, machine: MachineModel, body_map: dict[str, str] | None = None,
                 every: int = 1, extrapolate: bool = True) -> None:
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

    def initialize(self) -> None:
        """Start the machine at the simulation's time and put the bodies where it says."""
        self.machine.initialize(self.sim.time)
        self._machine_time = self.sim.time
        self._set_states()
        self.sim.body_state_hook = self._hook
        self.sim.prepare()
        self._initialized = True

    def _set_states(self) -> None:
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
        interval = self.every * sim.dt
        self.machine.step(self._machine_time, interval)
        # Times as t0 + n dt, not a running sum (FMUs compare communication points).
        self._machine_time = sim.step_count * sim.dt
        self._set_states()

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
