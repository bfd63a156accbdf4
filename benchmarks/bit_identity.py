"""Fingerprints of the example cases after a fixed number of steps, to show that a refactoring
leaves the results bit-identical on the same thread count.

    .venv/bin/python benchmarks/bit_identity.py [--steps N] [--threads T] > before.txt
    (change the code)
    .venv/bin/python benchmarks/bit_identity.py [--steps N] [--threads T] > after.txt
    diff before.txt after.txt     # empty: bit-identical

Each line: case, thread count, steps, particle count, SHA-256 of the particle state (positions,
velocities, angular velocities, loads; rows sorted by persistent id) and of the body loads.
"""

from __future__ import annotations

import argparse
import hashlib
from pathlib import Path

import numba
import numpy as np

from dembody.io.case import load_case

try:  # the builder's home moved in the engine-house change
    from dembody.io.build import build_coupled, build_simulation
except ImportError:  # pragma: no cover - the code before it
    from dembody.io.case import build_coupled, build_simulation

ROOT = Path(__file__).resolve().parents[1]
CASES = ["settling_bed", "hopper_discharge", "rotating_drum", "pendulum_impact"]
# The pendulum strikes at 0.59 s: 13,000 steps of 5e-5 s carry it through the contact.
CASE_STEPS = {"pendulum_impact": 13000}
# The time step the fingerprints were first taken with; the example cases have since lowered theirs
# (no time-step warning at their own settings), and the fingerprint keeps the old step so that
# fingerprints from before and after that change stay comparable.
FINGERPRINT_STEP = 5.0e-5


def fingerprint(sim) -> tuple[str, str]:
    """SHA-256 of the particle arrays (rows in id order) and of the bodies' force and torque."""
    p = sim.particles
    order = np.argsort(p.ids[: p.count], kind="stable")
    h = hashlib.sha256()
    for name in ("position", "velocity", "angular_velocity", "force", "torque", "radius", "mass"):
        h.update(np.ascontiguousarray(getattr(p, name)[: p.count][order]).tobytes())
    b = hashlib.sha256()
    for body in sim.bodies:
        b.update(np.r_[body.position, body.quaternion, body.force, body.torque].tobytes())
    return h.hexdigest()[:16], b.hexdigest()[:16]


def run_case(name: str, steps: int) -> str:
    case = load_case(ROOT / "cases" / f"{name}.yaml")
    case = case.model_copy(update={"time": case.time.model_copy(update={"step": FINGERPRINT_STEP})})
    sim = build_simulation(case)
    coupled = build_coupled(case, sim)
    runner = coupled if coupled is not None else sim
    runner.step(steps)
    particles, bodies = fingerprint(sim)
    if coupled is not None:
        coupled.close()
    return f"{name} threads={numba.get_num_threads()} steps={steps} n={sim.particles.count} " \
           f"particles={particles} bodies={bodies}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=None, help="steps per case (default 600, 13,000 for the pendulum)")
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--cases", nargs="+", default=CASES)
    args = parser.parse_args()
    for threads in args.threads:
        numba.set_num_threads(threads)
        for name in args.cases:
            print(run_case(name, args.steps or CASE_STEPS.get(name, 600)), flush=True)


if __name__ == "__main__":
    main()
