"""Stability at the dissertation's step: a paddle driven fast through a settled PVC bed.

docs/reference_dissertation.md section 5: with the 1e7 Pa read as *shear* modulus, dt = 5e-5 s is about 63 % of the
Rayleigh time of a 4 mm sphere and LIGGGHTS 3.8 blew up when a paddle moved fast through the bed;
read as *Young's* modulus it is 39 %. This study runs both readings and reports what our engine does.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from dembody.engine.walls import WallMotion, WallRectangle
from dembody.studies.result import StudyResult
from dembody.studies.settled_bed import build_settling_bed, settle


@dataclass
class PaddleResult(StudyResult):
    """Outcome of one paddle run: the modulus reading, Young's modulus [Pa], step [s] and its fraction
    of the Rayleigh time, paddle speed [m/s], largest overlap / radius, largest particle speed [m/s],
    particles lost, and whether the run stayed stable. No figure (`save` writes result.json)."""

    reading: str
    youngs_modulus: float
    dt: float
    rayleigh_fraction: float
    paddle_speed: float
    max_overlap_ratio: float
    max_particle_speed: float
    lost_particles: int
    stable: bool


def run_paddle(reading: str = "young", paddle_speed: float = 1.0, count: int = 3000, dt: float = 5e-5,
               settle_time: float = 0.3, paddle_time: float = 0.05) -> PaddleResult:
    """Settle a bed of 4 mm PVC spheres, then push a vertical plate (40 % of the box depth, 60 % of the
    bed height) from the left wall through the bed at `paddle_speed` [m/s] like a bulldozer blade.
    Stable = no particle faster than 10x the paddle, overlaps below 20 %, none lost."""
    changes = {"youngs_modulus": 1e7} if reading == "young" else {"shear_modulus": 1e7}
    sim = build_settling_bed(count=count, min_diameter=0.004, max_diameter=0.004, dt=dt,
                             insertion_fraction=0.22, **changes)
    sim.allow_unsafe_time_step = True
    settle(sim, settle_time)
    lo, hi = sim.domain
    bed_top = float(np.max(sim.particles.position[:, 2] + sim.particles.radius))
    side = hi[0] - lo[0]
    start = sim.time
    paddle = WallRectangle(center=(0.0, 0.5 * side, 0.5 * bed_top), normal=(1, 0, 0), u_axis=(0, 1, 0),
                           size_u=0.4 * side, size_v=0.6 * bed_top, material="steel",
                           motion=WallMotion(velocity=(paddle_speed, 0, 0), start=start,
                                             end=start + 0.7 * side / paddle_speed), name="paddle")
    sim.add_walls([paddle])
    max_overlap = 0.0
    max_speed = 0.0
    lost0 = sim.lost_count
    steps = int(round(min(paddle_time, 0.7 * side / paddle_speed) / dt))
    for _ in range(max(1, steps // 50)):
        sim.step(50)
        d = sim.diagnostics()
        max_overlap = max(max_overlap, d.max_overlap_ratio)
        v = sim.particles.velocity
        max_speed = max(max_speed, float(np.sqrt((v ** 2).sum(axis=1).max(initial=0.0))))
        if not math.isfinite(max_speed) or max_speed > 100.0:
            break
    mat = sim.materials.materials[sim.materials.index("pvc")]
    from dembody.physics.timestep import rayleigh_time

    fraction = dt / rayleigh_time(0.002, mat.density, mat.shear, mat.poisson_ratio)
    lost = sim.lost_count - lost0
    stable = bool(math.isfinite(max_speed) and max_speed < 10 * paddle_speed and max_overlap < 0.2 and lost == 0)
    return PaddleResult(reading=reading, youngs_modulus=mat.young, dt=dt, rayleigh_fraction=fraction,
                        paddle_speed=paddle_speed, max_overlap_ratio=max_overlap, max_particle_speed=max_speed,
                        lost_particles=lost, stable=stable)


if __name__ == "__main__":
    results = [run_paddle(reading, speed).to_dict() for reading in ("young", "shear") for speed in (0.5, 2.0)]
    print(json.dumps(results, indent=2))
