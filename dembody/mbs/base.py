"""Shared base of the built-in machine models: a first-order ODE state y(t) advanced by one of the
integrators in `dembody.mbs.integrators`, the protocol's call order and a context manager."""

from __future__ import annotations

import math

import numpy as np

from dembody.mbs.integrators import IntegratorRK4, integrator_state, restore_integrator_state
from dembody.mbs.protocol import (
    BodyLoad,
    BodyState,
    BuiltInMachine,
    MachineArraysFromDicts,
    MachineStateError,
    check_load_names,
    check_state_text,
    state_scalar,
)


class MachineOde(BuiltInMachine, MachineArraysFromDicts):
    """Base of built-in models with state vector y; subclasses define `_initial_state()`,
    `_rhs(t, y)`, `_write_states()` (fill `self._states` from `self.y`) and `_take_loads(loads)`.

    `integrator` is any object with `advance(rhs, t, y, dt)`; default RK4 with sub-steps <= 1e-3 s.
    Coupled checkpoints (`MachineCheckpoint`): `machine_state` / `restore_machine_state` keep the
    time, the state vector, the held loads and the integrator's carried state.
    """

    def __init__(self, bodies: list[str], integrator=None) -> None:
        self._bodies = list(bodies)
        self.integrator = integrator if integrator is not None else IntegratorRK4(step=1e-3)
        self._states = {b: BodyState() for b in self._bodies}
        self._loads = {b: BodyLoad() for b in self._bodies}
        self.t = math.nan
        self.t0 = math.nan
        self.y = np.zeros(0)
        self._initialized = False

    # --------------------------------------------------------------------------- protocol
    def body_names(self) -> list[str]:
        """Names of the model's bodies."""
        return list(self._bodies)

    def initialize(self, t0: float = 0.0) -> None:
        """Set the initial state at t0 [s]; loads are reset to zero."""
        if not math.isfinite(t0):
            raise ValueError(f"{type(self).__name__}.initialize: t0 must be finite, got {t0!r}")
        self.t = self.t0 = float(t0)
        self.y = np.array(self._initial_state(), dtype=np.float64)
        if hasattr(self.integrator, "reset"):
            self.integrator.reset()
        for b in self._bodies:
            self._loads[b].force[:] = 0.0
            self._loads[b].torque[:] = 0.0
        self._take_loads({})
        self._initialized = True
        self._write_states()

    def apply_loads(self, loads: dict[str, BodyLoad]) -> None:
        """Loads (world frame, about each body's reference point) held over the next step."""
        check_load_names(type(self).__name__, loads, self._bodies)
        for name, load in loads.items():
            own = self._loads[name]
            own.force[:] = load.force
            own.torque[:] = load.torque
        self._take_loads(loads)

    def step(self, t: float, dt: float) -> None:
        """Advance from t [s] to t + dt [s] (t must be the model's current time)."""
        if not self._initialized:
            raise RuntimeError(f"{type(self).__name__}.step called before initialize()")
        if not dt > 0:
            raise ValueError(f"{type(self).__name__}.step: dt must be > 0 s, got {dt!r}")
        if abs(t - self.t) > 1e-9 * max(1.0, abs(t)):
            raise ValueError(f"{type(self).__name__}.step: t = {t!r} s is not the model time {self.t!r} s")
        self.y = self.integrator.advance(self._rhs, t, self.y, dt)
        self.t = t + dt
        if not np.all(np.isfinite(self.y)):
            raise FloatingPointError(f"{type(self).__name__}: state became non-finite at t = {self.t:.9g} s "
                                     f"({self.y.tolist()}); reduce the integrator step")
        self._write_states()

    def body_states(self) -> dict[str, BodyState]:
        """Body states at the current time (arrays reused by the next step; copy to keep)."""
        if not self._initialized:
            raise RuntimeError(f"{type(self).__name__}.body_states called before initialize()")
        return self._states

    def machine_state(self) -> dict[str, np.ndarray]:
        """`MachineCheckpoint.machine_state`: kind, start time t0 [s], time t [s], state vector y,
        held loads (force [N], torque [N m], rows in `body_names()` order) and the integrator's
        state under `integrator/`."""
        who = type(self).__name__
        if not self._initialized:
            raise MachineStateError(f"{who}: machine_state asked before initialize() or after terminate()")
        state = {"kind": np.array(who), "initial_time": np.array(self.t0), "time": np.array(self.t),
                 "y": self.y.copy(),
                 "loads/force": np.array([self._loads[b].force for b in self._bodies]).reshape(-1, 3),
                 "loads/torque": np.array([self._loads[b].torque for b in self._bodies]).reshape(-1, 3)}
        for key, value in integrator_state(self.integrator, who).items():
            state[f"integrator/{key}"] = value
        return state

    def restore_machine_state(self, state: dict[str, np.ndarray]) -> None:
        """`MachineCheckpoint.restore_machine_state`: initializes at the saved start time when needed,
        then takes the saved time, state vector, loads and integrator state."""
        who = type(self).__name__
        check_state_text(state, "kind", who, who)
        t0 = float(state_scalar(state, "initial_time", who))
        if not self._initialized or t0 != self.t0:
            self.initialize(t0)
        y = np.asarray(state_scalar(state, "y", who), dtype=np.float64)
        force = np.asarray(state_scalar(state, "loads/force", who), dtype=np.float64)
        torque = np.asarray(state_scalar(state, "loads/torque", who), dtype=np.float64)
        if y.shape != self.y.shape or force.shape != (len(self._bodies), 3) or torque.shape != force.shape:
            raise MachineStateError(f"{who}: the saved state has {y.size} states and {len(force)} bodies; this "
                                    f"machine has {self.y.size} states and {len(self._bodies)} bodies")
        restore_integrator_state(self.integrator, {k[len("integrator/"):]: v for k, v in state.items()
                                                   if k.startswith("integrator/")}, who)
        self.t = float(state_scalar(state, "time", who))
        self.y = y.copy()
        for k, b in enumerate(self._bodies):
            self._loads[b].force[:] = force[k]
            self._loads[b].torque[:] = torque[k]
        self._take_loads(self._loads)
        self._write_states()


    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """dy/dt [state units / s] at time t [s] with the current loads (for integrator studies)."""
        return self._rhs(t, y)

    # ------------------------------------------------------------------------ for subclasses
    def _initial_state(self) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def _rhs(self, t: float, y: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def _write_states(self) -> None:  # pragma: no cover
        raise NotImplementedError

    def _take_loads(self, loads: dict[str, BodyLoad]) -> None:
        """Hook: precompute from `self._loads` after they changed."""
