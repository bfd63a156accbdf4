"""Verification of the machine integrators on the plane pendulum (thesis section 3.1.4).

l = 1 m, g = 9.81 m/s^2, phi0 = pi/2, omega0 = 0, 20 s. Explicit Euler (Eq. 80) with h = 1e-3 s gains
energy (the amplitude grows); an adaptive Runge-Kutta method (ode45-like) keeps the energy
E = 1/2 m l^2 omega^2 + m g l (1 - cos phi) within 0.1 % of E0 = m g l. The angle is also compared with
the exact solution phi(t) = 2 arcsin(k cd(w0 t | k^2)), k = sin(phi0 / 2), w0 = sqrt(g / l) (Jacobi
elliptic function cd = cn / dn), whose period is T = 4 K(k^2) / w0.

`verify_pendulum(...)` returns a `PendulumVerification` with `to_json()`, `to_text()` and `plot(path)`,
used by `dembody verify pendulum` and by the tests.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from dembody.mbs.integrators import make_integrator
from dembody.mbs.pendulum import MachinePendulum

ENERGY_TOLERANCE = 1e-3  # 0.1 % (issue 3; section 3.1.4)


def exact_angle(t: np.ndarray, length: float, gravity: float, phi0: float) -> np.ndarray:
    """Exact angle [rad] of the undamped plane pendulum released at rest from phi0 [rad]."""
    from scipy.special import ellipj

    k = math.sin(0.5 * phi0)
    sn, cn, dn, _ = ellipj(np.sqrt(gravity / length) * np.asarray(t), k * k)
    return 2.0 * np.arcsin(np.clip(k * cn / dn, -1.0, 1.0))


def exact_period(length: float, gravity: float, phi0: float) -> float:
    """Period T = 4 K(k^2) sqrt(l/g) [s], k = sin(phi0/2)."""
    from scipy.special import ellipk

    return 4.0 * float(ellipk(math.sin(0.5 * phi0) ** 2)) * math.sqrt(length / gravity)


@dataclass
class PendulumRun:
    """One integration: method, its settings, sampled time [s], angle [rad], energy [J] and the
    summary numbers (relative energy change at the end and its largest magnitude, largest angle
    error against the exact solution [rad], right-hand-side evaluations, wall time [s])."""

    method: str
    settings: dict
    time: list[float]
    angle: list[float]
    energy: list[float]
    final_relative_energy_change: float
    max_abs_relative_energy_change: float
    max_angle_error_rad: float
    evaluations: int
    wall_seconds: float


@dataclass
class PendulumVerification:
    """Result of `verify_pendulum`; checks: Euler gains energy, the adaptive method stays within
    `energy_tolerance` (relative) over the whole run."""

    length: float
    gravity: float
    mass: float
    phi0: float
    omega0: float
    t_end: float
    initial_energy: float
    exact_period: float
    energy_tolerance: float
    runs: list[PendulumRun]
    provenance: dict = field(default_factory=dict)

    @property
    def euler(self) -> PendulumRun:
        return self.runs[0]

    @property
    def adaptive(self) -> PendulumRun:
        return self.runs[1]

    @property
    def euler_gains_energy(self) -> bool:
        """Explicit Euler ends with more energy than it started with (section 3.1.4)."""
        return self.euler.final_relative_energy_change > 0.0

    @property
    def adaptive_within_tolerance(self) -> bool:
        """|E(t) - E0| / E0 <= energy_tolerance for all sampled t of the adaptive run."""
        return self.adaptive.max_abs_relative_energy_change <= self.energy_tolerance

    @property
    def passed(self) -> bool:
        return self.euler_gains_energy and self.adaptive_within_tolerance

    def to_dict(self, series: bool = True) -> dict:
        d = asdict(self)
        if not series:
            for r in d["runs"]:
                for k in ("time", "angle", "energy"):
                    r.pop(k)
        d["checks"] = {"euler_gains_energy": self.euler_gains_energy,
                       "adaptive_within_tolerance": self.adaptive_within_tolerance, "passed": self.passed}
        return d

    def to_json(self, series: bool = True) -> str:
        """JSON text of the result (with the sampled time series unless series=False)."""
        return json.dumps(self.to_dict(series), indent=2)

    def to_text(self) -> str:
        lines = [f"Plane pendulum (section 3.1.4): l = {self.length} m, g = {self.gravity} m/s^2, "
                 f"phi0 = {self.phi0:.6g} rad, omega0 = {self.omega0} rad/s, {self.t_end} s; "
                 f"E0 = {self.initial_energy:.6g} J, exact period {self.exact_period:.6f} s"]
        for r in self.runs:
            s = ", ".join(f"{k}={v}" for k, v in r.settings.items())
            lines.append(f"  {r.method:<6} ({s}): E(end)/E0 - 1 = {r.final_relative_energy_change:+.4%}, "
                         f"max |dE|/E0 = {r.max_abs_relative_energy_change:.3e}, max angle error "
                         f"{r.max_angle_error_rad:.3e} rad, {r.evaluations} evaluations, {r.wall_seconds:.2f} s")
        lines.append(f"  check: explicit Euler gains energy: {'yes' if self.euler_gains_energy else 'NO'}")
        lines.append(f"  check: {self.adaptive.method} within {self.energy_tolerance:.1%} over {self.t_end} s: "
                     f"{'yes' if self.adaptive_within_tolerance else 'NO'}")
        lines.append("PASSED" if self.passed else "FAILED")
        return "\n".join(lines)

    def plot(self, path) -> str:
        """Energy and angle over time for both methods (PNG/PDF/SVG by suffix); returns the path."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
        for r, c in zip(self.runs, ("tab:red", "tab:blue")):
            t = np.array(r.time)
            ax1.plot(t, (np.array(r.energy) / self.initial_energy - 1.0) * 100.0, color=c, label=_label(r))
            ax2.plot(t, r.angle, color=c, lw=1.0, label=_label(r))
        t = np.array(self.adaptive.time)
        ax2.plot(t, exact_angle(t, self.length, self.gravity, self.phi0), "k:", lw=1.0, label="exact (elliptic)")
        tol = self.energy_tolerance * 100.0
        ax1.axhspan(-tol, tol, color="tab:blue", alpha=0.12, label=f"+/- {tol:g} %")
        ax1.set_ylabel("E / E0 - 1 [%]")
        ax1.set_title(f"Plane pendulum, l = {self.length} m, phi0 = {self.phi0:.4g} rad (thesis 3.1.4)")
        ax1.legend(loc="upper left", fontsize=8)
        ax1.grid(alpha=0.3)
        ax2.set_ylabel("phi [rad]")
        ax2.set_xlabel("t [s]")
        ax2.set_ylim(-2.7, 2.0)
        ax2.legend(loc="lower center", fontsize=8, ncol=3)
        ax2.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        plt.close(fig)
        return str(path)


def _label(r: PendulumRun) -> str:
    return r.method + " (" + ", ".join(f"{k}={v}" for k, v in r.settings.items()) + ")"


def _run(integrator, settings: dict, *, length, gravity, mass, phi0, omega0, t_end, interval) -> PendulumRun:
    """Fixed-step methods: `MachinePendulum.step` every `interval` (sub-steps of the method's h).
    Adaptive methods (interval None): one free run over [0, t_end], sampled at the solver's accepted
    steps, so the step size is not capped by a sampling interval (as ode45 in the thesis)."""
    m = MachinePendulum(length=length, mass=mass, gravity=gravity, phi0=phi0, omega0=omega0, integrator=integrator)
    m.initialize(0.0)
    e0 = m.energy()
    ts, ph, en = [0.0], [m.angle], [e0]
    wall = time.perf_counter()
    if interval is None:
        def observe(t, y):
            ts.append(float(t))
            ph.append(float(y[0]))
            en.append(0.5 * m.inertia * y[1] ** 2 + mass * gravity * length * (1.0 - math.cos(y[0])))

        if integrator.name == "bdf":
            from scipy.integrate import solve_ivp

            sol = solve_ivp(m.rhs, (0.0, t_end), m.y, method="BDF", rtol=integrator.rtol, atol=integrator.atol)
            integrator.evaluations = int(sol.nfev)
            for t, y in zip(sol.t[1:], sol.y.T[1:]):
                observe(t, y)
        else:
            integrator.advance(m.rhs, 0.0, m.y, t_end, observer=observe)
    else:
        n = int(round(t_end / interval))
        for k in range(n):
            m.step(k * interval, interval)
            ts.append((k + 1) * interval)
            ph.append(m.angle)
            en.append(m.energy())
    wall = time.perf_counter() - wall
    rel = np.array(en) / e0 - 1.0
    if omega0 == 0.0:  # the closed form is for a release at rest
        err = float(np.max(np.abs(np.array(ph) - exact_angle(np.array(ts), length, gravity, phi0))))
    else:
        err = math.nan
    return PendulumRun(integrator.name, settings, ts, ph, en, float(rel[-1]), float(np.max(np.abs(rel))),
                       err, int(integrator.evaluations), wall)


def verify_pendulum(t_end: float = 20.0, euler_step: float = 1e-3, adaptive: str = "rk45", rtol: float = 1e-6,
                    atol: float = 1e-9, length: float = 1.0, gravity: float = 9.81, mass: float = 1.0,
                    phi0: float = math.pi / 2, omega0: float = 0.0, sample_interval: float = 0.05,
                    energy_tolerance: float = ENERGY_TOLERANCE) -> PendulumVerification:
    """Integrate the plane pendulum with explicit Euler (step `euler_step` [s], sampled every
    max(step, sample_interval) [s]) and with the adaptive method `adaptive` (rk45, rk23 or bdf; rtol,
    atol) for `t_end` [s]; the adaptive run is sampled at its own accepted steps."""
    if adaptive not in ("rk45", "rk23", "bdf"):
        raise ValueError(f"adaptive method {adaptive!r} is not adaptive; allowed: rk45, rk23, bdf")
    if not (t_end > 0 and euler_step > 0 and sample_interval > 0):
        raise ValueError("t_end, euler_step and sample_interval must be > 0 s")
    common = dict(length=length, gravity=gravity, mass=mass, phi0=phi0, omega0=omega0, t_end=t_end)
    euler = make_integrator("euler", step=euler_step)
    runs = [_run(euler, {"h": euler_step}, interval=max(euler_step, sample_interval), **common),
            _run(make_integrator(adaptive, rtol=rtol, atol=atol), {"rtol": rtol, "atol": atol},
                 interval=None, **common)]
    return PendulumVerification(length, gravity, mass, phi0, omega0, t_end, mass * gravity * length * (1 - math.cos(phi0))
                                + 0.5 * mass * length ** 2 * omega0 ** 2, exact_period(length, gravity, phi0),
                                energy_tolerance, runs)
