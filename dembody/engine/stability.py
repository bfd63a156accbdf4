"""Run-time stability checks: non-finite values, a kinetic-energy bound, particles leaving the domain.

A `StabilityMonitor` looks at a simulation every few steps (the runner checks after every chunk of at
most `CHECK_EVERY` steps, before anything of that state is written) and returns a `Diagnosis` when
one of three checks fires:

1. **non-finite values**: a NaN or infinite position, velocity or angular velocity of a particle
   (a non-finite load reaches the velocities by the step's last half kick), or pose, twist or load
   of a body (`scan_particles`, one compiled pass). Particles
   with a non-finite position that a neighbour rebuild removed as "lost" in between are counted
   too (`Simulation.nonfinite_deleted`), so a NaN cannot slip out of the domain unseen.
2. **kinetic energy above its bound**: the particles can only gain kinetic energy from what they
   hold, from gravity and from moving walls and bodies. With M the mass of the particles present,
   v_ref = max(1 m/s, sqrt(2 g H) (free fall over the domain's height H along gravity), the fastest
   particle at the start, the fastest wall and insertion speed) + 2 x the fastest body-surface speed
   seen so far (a particle bouncing off a surface moving at V gains at most 2 V), 1/2 M v_ref^2
   bounds that energy; the check fires above `ENERGY_FACTOR` (10) times it, i.e. when the
   mass-weighted rms speed exceeds sqrt(10) v_ref.
3. **particles leaving the domain**: more than `LOST_FRACTION` (5 %) of the particles present at the
   last check, and more than `LOST_MIN` (10), left the domain box between two checks (at most
   `CHECK_EVERY` steps). In a stable step a particle moves a fraction of its radius, so only those
   next to the boundary can leave; a burst like that means particles are being flung out.
   Deletion regions (intended outlets) do not count.

The diagnosis names the check, the step and time, what was found, the likely cause (the time step
against its critical estimates, `time_step_check`) and the remedy.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from numba import njit

from dembody.engine import time_step_check
from dembody.physics.timestep import CONTACT_SAFE_FRACTION, RAYLEIGH_SAFE_FRACTION, assess_time_step

__all__ = ["CHECK_EVERY", "ENERGY_FACTOR", "LOST_FRACTION", "LOST_MIN", "Diagnosis", "InstabilityError",
           "StabilityMonitor", "count_nonfinite_rows", "scan_particles"]

CHECK_EVERY = 10        # steps between checks at most (the runner's stepping chunk)
ENERGY_FACTOR = 10.0    # the kinetic energy may reach this many times 1/2 M v_ref^2
LOST_FRACTION = 0.05    # of the particles present, leaving the domain between two checks
LOST_MIN = 10           # ... and more than this many


@njit(cache=True)
def scan_particles(position, velocity, angular_velocity, mass, inertia):
    """One pass over the particles: (rows holding a non-finite value, the first such row or -1,
    kinetic energy [J] of the other rows = sum of 1/2 m v^2 + 1/2 I w^2, their mass [kg]). Arrays
    [n, 3] (m, m/s, rad/s) and [n] (kg, kg m^2). Loads need no pass of their own: every step ends
    with the half kick by its loads, so a non-finite force or torque is in the velocities then."""
    n = position.shape[0]
    bad = 0
    first = -1
    energy = 0.0
    total_mass = 0.0
    for i in range(n):
        v2 = 0.0
        w2 = 0.0
        finite = True
        for k in range(3):
            v2 += velocity[i, k] * velocity[i, k]
            w2 += angular_velocity[i, k] * angular_velocity[i, k]
            finite = finite and math.isfinite(position[i, k]) and math.isfinite(velocity[i, k]) \
                and math.isfinite(angular_velocity[i, k])
        if not finite:
            bad += 1
            if first < 0:
                first = i
        else:
            energy += 0.5 * (mass[i] * v2 + inertia[i] * w2)
            total_mass += mass[i]
    return bad, first, energy, total_mass


@njit(cache=True)
def count_nonfinite_rows(values):
    """Rows of `values` [n, 3] holding a NaN or infinite entry."""
    bad = 0
    for i in range(values.shape[0]):
        if not (math.isfinite(values[i, 0]) and math.isfinite(values[i, 1]) and math.isfinite(values[i, 2])):
            bad += 1
    return bad


@dataclass(frozen=True)
class Diagnosis:
    """Why a run was stopped: the check that fired (`non-finite values`, `kinetic energy`,
    `particles leaving the domain`), the step and time [s] it was seen at, the last step that passed
    every check, what was found, the likely cause and the remedy."""

    check: str
    step: int
    time: float
    last_good_step: int
    detail: str
    cause: str
    remedy: str

    def text(self) -> str:
        """The diagnosis as one paragraph."""
        return (f"unstable at t = {self.time:.6g} s (step {self.step}; step {self.last_good_step} passed the "
                f"checks): {self.check}: {self.detail}. Likely cause: {self.cause}. Remedy: {self.remedy}")

    def to_dict(self) -> dict:
        """JSON-safe fields."""
        return asdict(self)


class InstabilityError(RuntimeError):
    """A simulation that became unstable; `diagnosis` says how."""

    def __init__(self, diagnosis: Diagnosis) -> None:
        super().__init__(diagnosis.text())
        self.diagnosis = diagnosis


def _body_radii(sim) -> np.ndarray:
    """Each body's reach [m] about its origin: the farthest triangle vertex or carried particle."""
    nb = len(sim.bodies)
    radii = np.zeros(nb)
    tri = sim.model.triangles
    if len(tri.local):
        np.maximum.at(radii, tri.body, np.linalg.norm(tri.local, axis=2).max(axis=1))
    s = sim.state
    if len(s.attached_ids):
        np.maximum.at(radii, s.attached_body, np.linalg.norm(s.attached_offset, axis=1))
    return radii


class StabilityMonitor:
    """The three checks of the module docstring on `sim` (a `Simulation`), from its current state
    on (which must be good: a fresh or restored one). `check(sim)` after each chunk of steps."""

    def __init__(self, sim, energy_factor: float = ENERGY_FACTOR, lost_fraction: float = LOST_FRACTION,
                 lost_min: int = LOST_MIN) -> None:
        self.energy_factor = energy_factor
        self.lost_fraction = lost_fraction
        self.lost_min = lost_min
        p = sim.particles
        speed = time_step_check.default_impact_speed(sim.model, p, sim.walls) if p.count else 1.0
        for ins in sim.insertions:
            speed = max(speed, float(np.linalg.norm(ins.velocity)))
        self.base_speed = speed if math.isfinite(speed) else 1.0  # m/s
        self.body_radii = _body_radii(sim)
        self.body_speed = 0.0  # m/s, the fastest body surface so far
        self._update_body_speed(sim)
        self.last_good_step = sim.step_count
        self.last_count = p.count
        self.last_lost = sim.lost_count
        self.last_nonfinite_deleted = sim.nonfinite_deleted

    def _update_body_speed(self, sim) -> None:
        if len(self.body_radii):
            arrays = sim.meshes.body_arrays
            speeds = np.linalg.norm(arrays[1], axis=1) + np.linalg.norm(arrays[2], axis=1) * self.body_radii
            if np.isfinite(speeds).all():
                self.body_speed = max(self.body_speed, float(speeds.max()))

    def reference_speed(self) -> float:
        """v_ref [m/s] of the energy bound (module docstring)."""
        return self.base_speed + 2.0 * self.body_speed

    def energy_bound(self, mass: float) -> float:
        """The kinetic energy [J] above which particles of total `mass` [kg] count as unstable."""
        return self.energy_factor * 0.5 * mass * self.reference_speed() ** 2

    def check(self, sim, loads: bool = False) -> Diagnosis | None:
        """None when the state passes the checks (it then becomes the last good one), else the
        diagnosis. `loads`: also test the particles' forces and torques (for a state that no kick
        has used yet, such as the first: a NaN in gravity is only in the loads then)."""
        p = sim.particles
        bad, first, energy, mass = scan_particles(p.position, p.velocity, p.angular_velocity, p.mass, p.inertia)
        if loads and not bad and p.count:
            broken = ~(np.isfinite(p.force).all(axis=1) & np.isfinite(p.torque).all(axis=1))
            if broken.any():
                bad, first = int(broken.sum()), int(np.argmax(broken))
        found = None
        deleted = sim.nonfinite_deleted - self.last_nonfinite_deleted
        if bad or deleted:
            parts = []
            if bad:
                names = [name for name in ("position", "velocity", "angular_velocity", "force", "torque")
                         if not np.isfinite(getattr(p, name)[first]).all()]
                parts.append(f"{bad} of {p.count} particles hold a NaN or infinite value (first: id "
                             f"{int(p.ids[first])}, in {', '.join(names)})")
            if deleted:
                parts.append(f"{deleted} particles with a non-finite position were removed as lost since "
                             f"step {self.last_good_step}")
            found = ("non-finite values", "; ".join(parts))
        if found is None and len(self.body_radii):
            m = sim.meshes
            if not (np.isfinite(m.body_arrays).all() and np.isfinite(m.force).all() and np.isfinite(m.torque).all()):
                rows = ~(np.isfinite(m.body_arrays).all(axis=(0, 2)) & np.isfinite(m.force).all(axis=1)
                         & np.isfinite(m.torque).all(axis=1))
                names = [sim.bodies[k].name for k in np.flatnonzero(rows)]
                found = ("non-finite values", f"bodies {', '.join(map(repr, names))} hold a NaN or infinite "
                         "pose, velocity or load")
            else:
                self._update_body_speed(sim)
        if found is None and p.count:
            bound = self.energy_bound(mass)
            if not energy <= bound:
                found = ("kinetic energy", f"the particles' kinetic energy {energy:.4g} J exceeds its bound "
                         f"{bound:.4g} J ({self.energy_factor:g} x 1/2 M v_ref^2 with M = {mass:.4g} kg, "
                         f"v_ref = {self.reference_speed():.4g} m/s from gravity over the domain height, "
                         "the initial, wall and body speeds)")
        lost = sim.lost_count - self.last_lost
        if found is None and lost > max(self.lost_min, self.lost_fraction * self.last_count):
            found = ("particles leaving the domain", f"{lost} of {self.last_count} particles left the domain "
                     f"between step {self.last_good_step} and {sim.step_count} (limit: more than "
                     f"{self.lost_fraction:.0%} and more than {self.lost_min})")
        if found is None:
            self.last_good_step = sim.step_count
            self.last_count = p.count
            self.last_lost = sim.lost_count
            self.last_nonfinite_deleted = sim.nonfinite_deleted
            return None
        cause, remedy = self._cause_and_remedy(sim)
        return Diagnosis(check=found[0], step=sim.step_count, time=sim.time, last_good_step=self.last_good_step,
                         detail=found[1], cause=cause, remedy=remedy)

    def _cause_and_remedy(self, sim) -> tuple[str, str]:
        """The time step against its critical estimates (at the impact speed v_ref: the particles'
        own velocities may be broken now), and what to change."""
        p = sim.particles
        if p.count == 0:
            return ("no particles are left to assess the time step with",
                    "check the case with `dembody check` and look at the last frames in ParaView")
        speed = sim.max_impact_speed or self.reference_speed()
        rayleigh, contact = time_step_check.time_step_estimates(sim.model, p, sim.walls, speed)
        sticking = time_step_check.sticking_critical_step(sim.model, p, sim.walls, speed)
        level, text = assess_time_step(sim.dt, rayleigh, contact, sticking)
        unsafe = " (time.allow_unsafe_step: true let it run)" if sim.allow_unsafe_time_step else ""
        suggested = min(RAYLEIGH_SAFE_FRACTION * rayleigh, CONTACT_SAFE_FRACTION * contact, sticking)
        if level == "refuse":
            return (f"the time step is above its critical estimate{unsafe}: {text}",
                    f"lower time.step to {suggested:.3g} s or less"
                    + (" and remove time.allow_unsafe_step" if sim.allow_unsafe_time_step else ""))
        if level == "warn":
            return (f"the time step is above its safe fraction of the estimates: {text}",
                    f"lower time.step to {suggested:.3g} s or less")
        return ("the time step is within its estimates (" + text + "), so look elsewhere: particles inserted "
                "into each other or into walls (large initial overlaps), a wall or body moving faster than the "
                "impact speed the estimate assumed (time.max_impact_speed), a machine model returning bad "
                "states, or non-finite inputs (gravity, velocities, wall motions)",
                "check the case with `dembody check`, look at the last frames in ParaView, and try a smaller "
                "time.step")
