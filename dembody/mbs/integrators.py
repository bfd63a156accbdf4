"""Time integrators for machine models written as first-order systems dy/dt = f(t, y).

Every integrator has one signature: `advance(rhs, t, y, dt) -> y(t + dt)`. A coupling step calls it
once with the loads held constant; fixed-step methods split `dt` into equal sub-steps no longer than
their `step`, adaptive methods control their own step inside the interval and carry the last good
step size to the next interval.

Methods (docs/reference_dissertation.md section 3, thesis section 3.1):
- `euler`: explicit Euler, Eq. 80, y1 = y0 + h f(t0, y0);
- `heun`: Heun / explicit trapezoid, Eq. 81;
- `rk4`: classical 4th-order Runge-Kutta;
- `implicit_euler`: Eq. 82-84, Newton iterations with a finite-difference Jacobian;
- `rk23`: adaptive Bogacki-Shampine 3(2) (MATLAB ode23);
- `rk45`: adaptive Dormand-Prince 5(4) (MATLAB ode45);
- `bdf`: variable-order BDF/Gear (Eq. 85) through `scipy.integrate.solve_ivp(method="BDF")`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import numpy as np

from dembody.mbs.protocol import MachineStateError

Rhs = Callable[[float, np.ndarray], np.ndarray]

FIXED_METHODS = ("euler", "heun", "rk4", "implicit_euler")
ADAPTIVE_METHODS = ("rk23", "rk45", "bdf")
METHODS = FIXED_METHODS + ADAPTIVE_METHODS


class IntegrationError(RuntimeError):
    """An integrator could not reach the end of its interval (step-size underflow, Newton failure)."""


def _check_name(name: str, state: dict[str, np.ndarray]) -> None:
    found = str(state["name"][()]) if "name" in state else "(none)"
    if found != name:
        raise MachineStateError(f"integrator: the saved integrator state is of method {found!r}; this machine "
                                f"integrates with {name!r} (restart with the case that wrote the checkpoint)")


def integrator_state(integrator, who: str) -> dict[str, np.ndarray]:
    """`integrator.integrator_state()`, or a `MachineStateError` naming `who` when the integrator
    (a user's own object with `advance`) cannot give its state."""
    if not hasattr(integrator, "integrator_state"):
        raise MachineStateError(f"{who}: integrator {type(integrator).__name__} has no integrator_state() / "
                                "restore_integrator_state(): coupled checkpoints need them")
    return integrator.integrator_state()


def restore_integrator_state(integrator, state: dict[str, np.ndarray], who: str) -> None:
    """`integrator.restore_integrator_state(state)`, refused as in `integrator_state`."""
    if not hasattr(integrator, "restore_integrator_state"):
        raise MachineStateError(f"{who}: integrator {type(integrator).__name__} has no integrator_state() / "
                                "restore_integrator_state(): coupled checkpoints need them")
    integrator.restore_integrator_state(state)


def _substeps(dt: float, h: float) -> int:
    return max(1, int(math.ceil(dt / h - 1e-9)))


@dataclass
class _FixedStep:
    """Base of the fixed-step methods; `step` [s] is the largest sub-step."""

    step: float = 1e-3
    evaluations: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        if not (self.step > 0 and math.isfinite(self.step)):
            raise ValueError(f"integrator step must be a positive number of seconds, got {self.step!r}")

    def reset(self) -> None:
        """Forget any carried state (nothing for fixed-step methods)."""

    def integrator_state(self) -> dict[str, np.ndarray]:
        """What a checkpoint keeps (`restore_integrator_state`): the method's name and its count of
        right-hand-side evaluations; a fixed-step method carries nothing else between intervals."""
        return {"name": np.array(self.name), "evaluations": np.array(self.evaluations, np.int64)}

    def restore_integrator_state(self, state: dict[str, np.ndarray]) -> None:
        """Continue from an `integrator_state()` of the same method."""
        _check_name(self.name, state)
        self.evaluations = int(state["evaluations"])

    def advance(self, rhs: Rhs, t: float, y: np.ndarray, dt: float) -> np.ndarray:
        """Integrate dy/dt = rhs(t, y) from t [s] to t + dt [s]; returns y(t + dt) (a new array)."""
        n = _substeps(dt, self.step)
        h = dt / n
        y = np.array(y, dtype=np.float64)
        for k in range(n):
            y = self._one(rhs, t + k * h, y, h)
        return y

    def _one(self, rhs: Rhs, t: float, y: np.ndarray, h: float) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError


@dataclass
class IntegratorEuler(_FixedStep):
    """Explicit Euler, Eq. 80: y_{n+1} = y_n + h f(t_n, y_n). First order; gains energy on an
    undamped oscillator (section 3.1.4)."""

    name: str = field(default="euler", init=False)

    def _one(self, rhs, t, y, h):
        self.evaluations += 1
        return y + h * rhs(t, y)


@dataclass
class IntegratorHeun(_FixedStep):
    """Heun's method, Eq. 81: predictor Euler, corrector trapezoid. Second order."""

    name: str = field(default="heun", init=False)

    def _one(self, rhs, t, y, h):
        self.evaluations += 2
        k1 = rhs(t, y)
        k2 = rhs(t + h, y + h * k1)
        return y + 0.5 * h * (k1 + k2)


@dataclass
class IntegratorRK4(_FixedStep):
    """Classical Runge-Kutta of order 4."""

    name: str = field(default="rk4", init=False)

    def _one(self, rhs, t, y, h):
        self.evaluations += 4
        k1 = rhs(t, y)
        k2 = rhs(t + 0.5 * h, y + 0.5 * h * k1)
        k3 = rhs(t + 0.5 * h, y + 0.5 * h * k2)
        k4 = rhs(t + h, y + h * k3)
        return y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@dataclass
class IntegratorImplicitEuler(_FixedStep):
    """Implicit Euler, Eq. 82-84: y_{n+1} = y_n + h f(t_{n+1}, y_{n+1}), solved by Newton's method
    with a forward-difference Jacobian. First order, L-stable (dissipates energy)."""

    newton_tol: float = 1e-10
    newton_max_iter: int = 20
    name: str = field(default="implicit_euler", init=False)

    def _one(self, rhs, t, y, h):
        t1 = t + h
        n = y.size
        f0 = rhs(t1, y)
        self.evaluations += 1
        jac = np.empty((n, n))
        for j in range(n):
            d = 1e-7 * max(1.0, abs(y[j]))
            yp = y.copy()
            yp[j] += d
            jac[:, j] = (rhs(t1, yp) - f0) / d
        self.evaluations += n
        a = np.eye(n) - h * jac
        z = y + h * f0
        for _ in range(self.newton_max_iter):
            res = z - y - h * rhs(t1, z)
            self.evaluations += 1
            dz = np.linalg.solve(a, res)
            z = z - dz
            if np.linalg.norm(dz) <= self.newton_tol * (1.0 + np.linalg.norm(z)):
                return z
        raise IntegrationError(f"implicit_euler: Newton iterations did not converge at t = {t1:.9g} s "
                               f"(h = {h:.3g} s); reduce the step")


# ------------------------------------------------------------------------ embedded Runge-Kutta pairs
class _Tableau(NamedTuple):
    """Butcher tableau of an embedded pair: nodes C, stage weights A (row i: stage i), solution weights
    B, error weights E (B minus the embedded solution's), the solution's order, first-same-as-last."""

    C: np.ndarray
    A: list
    B: np.ndarray
    E: np.ndarray
    order: int
    fsal: bool


_BOGACKI_SHAMPINE = _Tableau(
    C=np.array([0.0, 0.5, 0.75, 1.0]),
    A=[[], [0.5], [0.0, 0.75], [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0]],
    B=np.array([2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0]),
    E=np.array([2.0 / 9.0 - 7.0 / 24.0, 1.0 / 3.0 - 0.25, 4.0 / 9.0 - 1.0 / 3.0, -0.125]),
    order=3, fsal=True)

_DP_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_DP_A = [
    [],
    [1 / 5],
    [3 / 40, 9 / 40],
    [44 / 45, -56 / 15, 32 / 9],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
]
_DP_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0])
_DP_E = _DP_B - np.array([5179 / 57600, 0.0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40])
_DORMAND_PRINCE = _Tableau(C=_DP_C, A=_DP_A, B=_DP_B, E=_DP_E, order=5, fsal=True)


@dataclass
class _Embedded:
    """Adaptive embedded Runge-Kutta pair with error-per-step control (RMS norm of
    err_i / (atol + rtol max(|y_i|, |y_new,i|)) <= 1, as MATLAB/scipy).

    rtol [-], atol [state units], max_step [s] (None: the interval), first_step [s] (None: guessed).
    The accepted step size is carried from one `advance` call to the next.
    """

    rtol: float = 1e-6
    atol: float = 1e-9
    max_step: float | None = None
    first_step: float | None = None
    evaluations: int = field(default=0, init=False)
    rejected: int = field(default=0, init=False)
    _h: float | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        if not (self.rtol > 0 and self.atol > 0):
            raise ValueError(f"{self.name}: rtol and atol must be positive, got rtol={self.rtol!r}, "
                             f"atol={self.atol!r}")
        if self.max_step is not None and not self.max_step > 0:
            raise ValueError(f"{self.name}: max_step must be positive seconds, got {self.max_step!r}")

    def reset(self) -> None:
        """Forget the carried step size."""
        self._h = None

    def integrator_state(self) -> dict[str, np.ndarray]:
        """What a checkpoint keeps (`restore_integrator_state`): the name, the step size [s] carried
        into the next interval (NaN: none yet) and the counts of evaluations and rejected steps."""
        return {"name": np.array(self.name), "evaluations": np.array(self.evaluations, np.int64),
                "rejected": np.array(self.rejected, np.int64),
                "step_size": np.array(math.nan if self._h is None else self._h, np.float64)}

    def restore_integrator_state(self, state: dict[str, np.ndarray]) -> None:
        """Continue from an `integrator_state()` of the same method (the carried step size exactly)."""
        _check_name(self.name, state)
        h = float(state["step_size"])
        self._h = None if math.isnan(h) else h
        self.evaluations, self.rejected = int(state["evaluations"]), int(state["rejected"])

    @property
    def step_size(self) -> float | None:
        """The step size [s] carried into the next interval (None before the first and after `reset`)."""
        return self._h

    def _stages(self, rhs, t, y, h, k0):
        ks = [k0]
        for c, a in zip(self._tableau.C[1:], self._tableau.A[1:]):
            yi = y.copy()
            for aj, kj in zip(a, ks):
                if aj != 0.0:
                    yi += (h * aj) * kj
            ks.append(rhs(t + c * h, yi))
        self.evaluations += len(ks) - 1
        return ks

    def advance(self, rhs: Rhs, t: float, y: np.ndarray, dt: float, observer=None) -> np.ndarray:
        """Integrate from t [s] to t + dt [s] with adaptive steps; returns y(t + dt). `observer(t, y)`,
        if given, is called after every accepted step (the solver's own points, no interpolation)."""
        y = np.array(y, dtype=np.float64)
        t_end = t + dt
        k0 = rhs(t, y)
        self.evaluations += 1
        h_max = min(self.max_step or dt, dt)
        h = self._h or self.first_step or self._initial_step(t, y, k0, h_max)
        h = min(h, h_max)
        h_min = 1e-14 * max(1.0, abs(t_end))
        order = self._tableau.order
        while t < t_end:
            last = t + h >= t_end - 1e-12 * max(1.0, abs(t_end))
            h_try = t_end - t if last else h
            ks = self._stages(rhs, t, y, h_try, k0)
            y_new = y.copy()
            err = np.zeros_like(y)
            for bj, ej, kj in zip(self._tableau.B, self._tableau.E, ks):
                if bj != 0.0:
                    y_new += (h_try * bj) * kj
                if ej != 0.0:
                    err += (h_try * ej) * kj
            scale = self.atol + self.rtol * np.maximum(np.abs(y), np.abs(y_new))
            en = float(np.sqrt(np.mean((err / scale) ** 2))) if y.size else 0.0
            if en <= 1.0:
                t = t_end if last else t + h_try
                y = y_new
                if observer is not None:
                    observer(t, y)
                k0 = ks[-1] if self._tableau.fsal else rhs(t, y)
                if not self._tableau.fsal:
                    self.evaluations += 1
                factor = 5.0 if en == 0.0 else min(5.0, 0.9 * en ** (-1.0 / order))
                if not last or h_try >= h:
                    h = min(h_max, h_try * factor)
            else:
                self.rejected += 1
                h = h_try * max(0.2, 0.9 * en ** (-1.0 / order))
                if h < h_min:
                    raise IntegrationError(f"{self.name}: step size {h:.3g} s underflow at t = {t:.9g} s "
                                           f"(rtol={self.rtol}, atol={self.atol}); the model may be "
                                           "singular or need a stiff method (bdf)")
        self._h = h
        return y

    def _initial_step(self, t, y, f0, h_max) -> float:
        scale = self.atol + self.rtol * np.abs(y)
        d0 = float(np.sqrt(np.mean((y / scale) ** 2))) if y.size else 0.0
        d1 = float(np.sqrt(np.mean((f0 / scale) ** 2))) if y.size else 0.0
        h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
        return min(h_max, h0)


@dataclass
class IntegratorRK23(_Embedded):
    """Adaptive Bogacki-Shampine 3(2) pair (MATLAB ode23), 3rd-order solution, FSAL."""

    name: str = field(default="rk23", init=False)
    _tableau = _BOGACKI_SHAMPINE


@dataclass
class IntegratorRK45(_Embedded):
    """Adaptive Dormand-Prince 5(4) pair (MATLAB ode45), 5th-order solution, FSAL."""

    name: str = field(default="rk45", init=False)
    _tableau = _DORMAND_PRINCE


@dataclass
class IntegratorBDF:
    """Variable-order BDF / Gear (Eq. 85) through scipy's `solve_ivp(method="BDF")`, restarted each
    interval (the loads change between coupling steps). For stiff machine models; slow per call."""

    rtol: float = 1e-6
    atol: float = 1e-9
    max_step: float | None = None
    first_step: float | None = None
    name: str = field(default="bdf", init=False)
    evaluations: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        if not (self.rtol > 0 and self.atol > 0):
            raise ValueError(f"bdf: rtol and atol must be positive, got rtol={self.rtol!r}, atol={self.atol!r}")

    def reset(self) -> None:
        """Nothing carried between intervals."""

    def integrator_state(self) -> dict[str, np.ndarray]:
        """What a checkpoint keeps: the name and the count of evaluations (each interval restarts
        the BDF method, so nothing else is carried)."""
        return {"name": np.array(self.name), "evaluations": np.array(self.evaluations, np.int64)}

    def restore_integrator_state(self, state: dict[str, np.ndarray]) -> None:
        """Continue from an `integrator_state()` of the same method."""
        _check_name(self.name, state)
        self.evaluations = int(state["evaluations"])

    def advance(self, rhs: Rhs, t: float, y: np.ndarray, dt: float) -> np.ndarray:
        """Integrate from t [s] to t + dt [s]; returns y(t + dt)."""
        from scipy.integrate import solve_ivp

        opts = {}
        if self.max_step is not None:
            opts["max_step"] = self.max_step
        if self.first_step is not None:
            opts["first_step"] = min(self.first_step, dt)
        sol = solve_ivp(rhs, (t, t + dt), np.asarray(y, dtype=np.float64), method="BDF", rtol=self.rtol,
                        atol=self.atol, t_eval=None, dense_output=False, **opts)
        self.evaluations += int(sol.nfev)
        if not sol.success:
            raise IntegrationError(f"bdf: {sol.message} (interval {t:.9g} .. {t + dt:.9g} s)")
        return sol.y[:, -1].copy()


Integrator = IntegratorEuler | IntegratorHeun | IntegratorRK4 | IntegratorImplicitEuler | IntegratorRK23 \
    | IntegratorRK45 | IntegratorBDF

_CLASSES = {
    "euler": IntegratorEuler,
    "heun": IntegratorHeun,
    "rk4": IntegratorRK4,
    "implicit_euler": IntegratorImplicitEuler,
    "rk23": IntegratorRK23,
    "rk45": IntegratorRK45,
    "bdf": IntegratorBDF,
}


def make_integrator(method: str, step: float | None = None, rtol: float | None = None,
                    atol: float | None = None, max_step: float | None = None):
    """An integrator by name: fixed-step methods take `step` [s] (largest sub-step, default 1e-3 s);
    adaptive ones take `rtol` [-], `atol` and `max_step` [s]."""
    if method not in _CLASSES:
        raise ValueError(f"integrator method {method!r} is not known; allowed: {', '.join(METHODS)}")
    cls = _CLASSES[method]
    if method in FIXED_METHODS:
        if rtol is not None or atol is not None:
            raise ValueError(f"integrator {method!r} is fixed-step: give 'step' [s], not rtol/atol")
        return cls(step=1e-3 if step is None else float(step))
    if step is not None:
        raise ValueError(f"integrator {method!r} is adaptive: give rtol/atol (and max_step), not 'step'")
    kw = {}
    if rtol is not None:
        kw["rtol"] = float(rtol)
    if atol is not None:
        kw["atol"] = float(atol)
    if max_step is not None:
        kw["max_step"] = float(max_step)
    return cls(**kw)
