"""The machine-model protocol: what the coupling loop needs from a multibody (MBS) model.

The DEM engine stays free of FMI and joints. Each coupling step it (1) reads the body states for the
new time and moves the meshes, (2) sums the particle loads on each body about the body's reference
point and (3) hands them back with `apply_loads`, after which the machine advances with `step`
(see docs/machine_models.md and docs/reference_dissertation.md section 1).

Conventions (all SI, float64, world frame):
- a body's *reference point* is the point whose position and velocity `BodyState` gives and about
  which the torque in `BodyLoad` is taken; the engine and the machine must use the same point
  (docs/reference_dissertation.md section 1, Fig. 4-9);
- quaternions are (w, x, y, z), unit length, rotating body-frame vectors into the world frame;
- loads are held constant over `step(t, dt)` (zero-order hold).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np


def _vec(values, n: int, name: str) -> np.ndarray:
    # a float64 array is used as given (no copy), so states and loads can be views of flat buffers
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim != 1:
        arr = arr.reshape(-1)
    if arr.shape != (n,):
        raise ValueError(f"{name} must have {n} components, got {arr.shape[0]}")
    return arr


@dataclass(slots=True)
class BodyState:
    """Kinematic state of one body's reference point (world frame).

    position [m] (3,), quaternion (w, x, y, z) [-] (4,), velocity [m/s] (3,),
    angular_velocity [rad/s] (3,).

    Machine models may reuse the arrays of the objects they return (no allocation per step):
    call `copy()` to keep a state beyond the next `step`. float64 arrays passed in are used as
    given (not copied).
    """

    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    quaternion: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    angular_velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        self.position = _vec(self.position, 3, "BodyState.position")
        self.quaternion = _vec(self.quaternion, 4, "BodyState.quaternion")
        self.velocity = _vec(self.velocity, 3, "BodyState.velocity")
        self.angular_velocity = _vec(self.angular_velocity, 3, "BodyState.angular_velocity")

    def copy(self) -> "BodyState":
        """An independent copy."""
        return BodyState(self.position.copy(), self.quaternion.copy(), self.velocity.copy(),
                         self.angular_velocity.copy())

    def rotation_matrix(self) -> np.ndarray:
        """The 3x3 rotation matrix of `quaternion` (body frame -> world frame)."""
        return quaternion_to_matrix(self.quaternion)


@dataclass(slots=True)
class BodyLoad:
    """Load on one body, world frame: force [N] (3,) and torque [N m] (3,) about the body's
    reference point (the point `BodyState.position` gives)."""

    force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    torque: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        self.force = _vec(self.force, 3, "BodyLoad.force")
        self.torque = _vec(self.torque, 3, "BodyLoad.torque")

    def copy(self) -> "BodyLoad":
        """An independent copy."""
        return BodyLoad(self.force.copy(), self.torque.copy())


@runtime_checkable
class MachineModel(Protocol):
    """A machine model as the coupling loop sees it.

    Call order: `initialize(t0)`, then repeatedly `body_states()` / `apply_loads(...)` /
    `step(t, dt)`, and finally `terminate()` (also on errors; implementations are context
    managers where they hold resources).

    Two doors carry the same numbers: dicts by body name (`body_states` / `apply_loads`) and arrays
    with rows in `body_names()` order (`body_state_arrays` / `apply_load_arrays`, what the coupling
    loop uses). A machine that has only the dict door inherits the array door from
    `MachineArraysFromDicts`.
    """

    def body_names(self) -> list[str]:
        """Names of the bodies whose states the model gives and whose loads it takes."""
        ...

    def initialize(self, t0: float) -> None:
        """Set up the model at start time t0 [s]; body states are valid afterwards."""
        ...

    def apply_loads(self, loads: dict[str, BodyLoad]) -> None:
        """Loads for the next `step` (held constant over it); bodies not named keep zero load."""
        ...

    def step(self, t: float, dt: float) -> None:
        """Advance the model from time t [s] to t + dt [s]."""
        ...

    def body_states(self) -> dict[str, BodyState]:
        """States of all bodies at the model's current time."""
        ...

    def body_state_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """States of all bodies as arrays, rows in `body_names()` order: positions [n, 3] (m) and
        velocities [n, 3] (m/s) of the reference points, quaternions [n, 4] (w, x, y, z), angular
        velocities [n, 3] (rad/s)."""
        ...

    def apply_load_arrays(self, force, torque) -> None:
        """Loads for the next `step` as arrays, rows in `body_names()` order: force [n, 3] (N) and
        torque [n, 3] (N m, about the reference points); same meaning as `apply_loads`."""
        ...

    def terminate(self) -> None:
        """Release resources; safe to call more than once."""
        ...


class BuiltInMachine:
    """Context-manager door of the built-in machines (nothing to free: `terminate` only marks the
    model as not initialised)."""

    _initialized = False

    def terminate(self) -> None:
        """Nothing to free for built-in models."""
        self._initialized = False

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.terminate()


class MachineArraysFromDicts:
    """The array door of `MachineModel` built on its dict door: a base class for machines that
    implement `body_names`, `body_states` and `apply_loads` only. The arrays hold the dicts' values
    unchanged, so both doors give the same numbers bit for bit."""

    def body_state_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """`MachineModel.body_state_arrays` from `body_states()`."""
        states = self.body_states()
        rows = [states[name] for name in self.body_names()]
        return tuple(np.array([getattr(st, attr) for st in rows], dtype=np.float64).reshape(len(rows), width)
                     for attr, width in (("position", 3), ("quaternion", 4), ("velocity", 3),
                                         ("angular_velocity", 3)))

    def apply_load_arrays(self, force, torque) -> None:
        """`MachineModel.apply_load_arrays` through `apply_loads`: one `BodyLoad` for every body (the
        coupling gives zero rows to machine bodies it does not map)."""
        force, torque = np.asarray(force, np.float64), np.asarray(torque, np.float64)
        names = self.body_names()
        if force.shape != (len(names), 3) or torque.shape != (len(names), 3):
            raise ValueError(f"apply_load_arrays: force and torque have shapes {force.shape}, {torque.shape}; "
                             f"allowed: ({len(names)}, 3) for the bodies {', '.join(names)}")
        self.apply_loads({name: BodyLoad(force[k].copy(), torque[k].copy()) for k, name in enumerate(names)})


class MachineThroughDicts(MachineArraysFromDicts):
    """Any machine seen through its dict door only (its own array door hidden): to compare the
    doors, or to drive a machine whose arrays are not to be used."""

    def __init__(self, machine: MachineModel) -> None:
        self.machine = machine

    def body_names(self) -> list[str]:
        """The wrapped machine's body names."""
        return self.machine.body_names()

    def initialize(self, t0: float) -> None:
        """The wrapped machine's `initialize`."""
        self.machine.initialize(t0)

    def apply_loads(self, loads: dict[str, BodyLoad]) -> None:
        """The wrapped machine's `apply_loads`."""
        self.machine.apply_loads(loads)

    def step(self, t: float, dt: float) -> None:
        """The wrapped machine's `step`."""
        self.machine.step(t, dt)

    def body_states(self) -> dict[str, BodyState]:
        """The wrapped machine's `body_states`."""
        return self.machine.body_states()

    def terminate(self) -> None:
        """The wrapped machine's `terminate`."""
        self.machine.terminate()

    def machine_state(self) -> dict[str, np.ndarray]:
        """The wrapped machine's `machine_state` (`MachineCheckpoint`)."""
        if not isinstance(self.machine, MachineCheckpoint):
            raise MachineStateError(machine_state_missing(self.machine))
        return self.machine.machine_state()

    def restore_machine_state(self, state: dict[str, np.ndarray]) -> None:
        """The wrapped machine's `restore_machine_state` (`MachineCheckpoint`)."""
        if not isinstance(self.machine, MachineCheckpoint):
            raise MachineStateError(machine_state_missing(self.machine))
        self.machine.restore_machine_state(state)


@runtime_checkable
class MachineSignals(Protocol):
    """Optional extra of a machine model: named scalar signals (e.g. motor torque [N m], speed
    [rad/s], power [W], energy [J]) at the current time, for time series and checks."""

    def signals(self) -> dict[str, float]:
        """Named scalar signals at the model's current time (SI units; the name ends in the unit)."""
        ...


class MachineStateError(RuntimeError):
    """A machine cannot save or restore its state for a coupled checkpoint (it does not provide
    `machine_state`, an FMU does not declare canGetAndSetFMUstate / canSerializeFMUstate, or a saved
    state does not fit the machine); the message names the machine and what is missing."""


@runtime_checkable
class MachineCheckpoint(Protocol):
    """Optional extra of a machine model: its complete state for an exact restart (coupled
    checkpoints, `dembody run --restart`).

    `machine_state()` gives everything that determines the machine's future besides its spec: time,
    states, held loads, the integrator's carried state (adaptive step size, counters), an FMU's
    serialized FMU state. Values are numpy arrays (scalars as 0-d arrays, text as 0-d unicode arrays,
    bytes as uint8 arrays), so the dict goes into an .npz file as it is. `restore_machine_state(d)`
    on a machine built from the same spec (initialized or not; it initializes itself at the saved
    start time when needed) makes the machine continue exactly, bit for bit, as the one that gave `d`.
    Both raise `MachineStateError` when the machine cannot do it (a clear refusal, not a crash).
    """

    def machine_state(self) -> dict[str, np.ndarray]:
        """The machine's complete state at its current time (arrays; see the class docstring)."""
        ...

    def restore_machine_state(self, state: dict[str, np.ndarray]) -> None:
        """Continue from a `machine_state()` of a machine built from the same spec."""
        ...


def state_scalar(state: dict[str, np.ndarray], key: str, who: str) -> np.ndarray:
    """`state[key]`, or a `MachineStateError` naming `who` and the missing key."""
    if key not in state:
        raise MachineStateError(f"{who}: the saved machine state has no {key!r} (keys there: "
                                f"{', '.join(sorted(state)) or 'none'}); it was not written by this machine")
    return state[key]


def state_text(state: dict[str, np.ndarray], key: str, who: str) -> str:
    """The text stored under `key` (a 0-d unicode array)."""
    return str(state_scalar(state, key, who)[()])


def check_state_text(state: dict[str, np.ndarray], key: str, expected: str, who: str) -> None:
    """Refuse a saved state whose text entry `key` is not `expected` (another machine kind,
    integrator or FMU wrote it)."""
    found = state_text(state, key, who)
    if found != expected:
        raise MachineStateError(f"{who}: the saved machine state has {key} = {found!r}; this machine has "
                                f"{expected!r} (restart with the case that wrote the checkpoint)")


# ----------------------------------------------------------------------------- rotation helpers
def quaternion_from_axis_angle(axis, angle: float) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation by `angle` [rad] about `axis` (normalised)."""
    a = np.asarray(axis, dtype=np.float64)
    n = float(np.linalg.norm(a))
    if n == 0.0:
        raise ValueError("rotation axis must not be the zero vector")
    half = 0.5 * angle
    s = math.sin(half) / n
    return np.array([math.cos(half), a[0] * s, a[1] * s, a[2] * s])


def quaternion_to_matrix(q) -> np.ndarray:
    """3x3 rotation matrix of the unit quaternion q = (w, x, y, z)."""
    w, x, y, z = (float(v) for v in q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def quaternion_from_matrix(m: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z), w >= 0, of a 3x3 rotation matrix (Shepperd's method)."""
    m = np.asarray(m, dtype=np.float64)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def axis_rotation_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix (Rodrigues) of `angle` [rad] about the unit vector `axis`."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    C = 1.0 - c
    return np.array([
        [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
        [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
        [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
    ])


def machine_state_missing(machine) -> str:
    """The refusal text for a machine without `machine_state` / `restore_machine_state`."""
    return (f"machine {type(machine).__name__} has no machine_state() / restore_machine_state(): coupled "
            "checkpoints need them (protocol MachineCheckpoint in dembody/mbs/protocol.py)")


def check_load_names(model: str, loads: dict, known) -> None:
    """Refuse loads for bodies the model does not have (names the body and the known ones)."""
    for name in loads:
        if name not in known:
            raise KeyError(f"{model}: no body named {name!r} to take a load; bodies: {', '.join(known)}")
