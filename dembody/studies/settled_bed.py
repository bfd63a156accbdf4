"""A bed of spheres poured into a steel box and settled under gravity (also the benchmark case)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dembody.engine.simulation import Simulation
from dembody.io.build import build_simulation
from dembody.io.case import Case, parse_case
from dembody.particles.distributions import SizeUniform
from dembody.studies.common import pvc_steel_case_part


def settling_bed_case(count: int = 5000, min_diameter: float = 0.0025, max_diameter: float = 0.006,
                      dt: float = 5e-5, seed: int = 1, insertion_fraction: float = 0.3,
                      bed_aspect: float = 1.2, rolling: str = "epsd2", **material_changes) -> Case:
    """The case of `build_settling_bed` (same arguments). `time.end` is nominal (1 s): the caller
    settles the bed as long as it needs; the step is not refused (`allow_unsafe_step`), as the
    benchmarks of the time-step limit build beds above it."""
    distribution = SizeUniform(min_diameter, max_diameter)
    solid = count * distribution.mean_volume()
    settled_height = (solid / 0.6 / bed_aspect ** 2) ** (1.0 / 3.0)
    side = bed_aspect * settled_height
    fill_height = solid / insertion_fraction / side ** 2
    top = fill_height + 2.0 * max_diameter
    return parse_case({
        "name": "settled_bed",
        "description": f"{count} PVC spheres settling in an open steel box",
        "domain": {"min": (0.0, 0.0, 0.0), "max": (side, side, top)},
        "gravity": (0.0, 0.0, -9.81),
        **pvc_steel_case_part(material_changes, rolling=rolling),
        "walls": [{"type": "box", "name": "box", "material": "steel", "min": (0.0, 0.0, 0.0), "max": (side, side, top),
                   "open_top": True}],
        "particles": [{"material": "pvc", "size": {"distribution": "uniform", "min_diameter": min_diameter,
                                                   "max_diameter": max_diameter},
                       "region": {"type": "box", "min": (0.0, 0.0, 0.0), "max": (side, side, fill_height)},
                       "count": count, "seed": seed}],
        "time": {"step": dt, "end": 1.0, "allow_unsafe_step": True},
    }, "settled bed")
from dembody.studies.result import StudyResult


def build_settling_bed(count: int = 5000, min_diameter: float = 0.0025, max_diameter: float = 0.006,
                       dt: float = 5e-5, seed: int = 1, insertion_fraction: float = 0.3,
                       bed_aspect: float = 1.2, rolling: str = "epsd2", **material_changes) -> Simulation:
    """PVC spheres (uniform in diameter [m]) packed at random at `insertion_fraction` solid fraction in a
    square steel box whose side is `bed_aspect` x the expected settled bed height, ready to settle.
    `material_changes` alter the PVC preset (e.g. youngs_modulus). Its case: `settling_bed_case`."""
    return build_simulation(settling_bed_case(count, min_diameter, max_diameter, dt, seed, insertion_fraction,
                                              bed_aspect, rolling, **material_changes))


@dataclass
class BedMeasures(StudyResult):
    """Settled-bed measures: max overlap / radius, packing fraction in the interior, bed height [m],
    kinetic energy [J]. No figure (`save` writes result.json)."""

    max_overlap_ratio: float
    packing_fraction: float
    bed_height: float
    kinetic_energy: float


def measure_bed(sim: Simulation, wall_margin: float | None = None, samples: int = 200_000,
                seed: int = 0) -> BedMeasures:
    """Packing fraction by point sampling in the interior (away from the walls and the free surface
    by `wall_margin`, default 2 largest diameters), the largest overlap and the bed height."""
    from scipy.spatial import cKDTree

    p = sim.particles
    x, r = p.position, p.radius
    margin = wall_margin if wall_margin is not None else 4.0 * float(r.max())
    lo_box, hi_box = sim.domain
    top = float(np.percentile(x[:, 2] + r, 99.0))
    lo = np.array([lo_box[0] + margin, lo_box[1] + margin, lo_box[2] + margin])
    hi = np.array([hi_box[0] - margin, hi_box[1] - margin, top - margin])
    if np.any(hi <= lo):
        raise ValueError("bed too small to measure its packing away from walls and surface")
    rng = np.random.default_rng(seed)
    points = lo + (hi - lo) * rng.random((samples, 3))
    dist, idx = cKDTree(x).query(points, k=min(8, len(r)))
    inside = np.any(dist < r[idx], axis=1)
    d = sim.diagnostics()
    return BedMeasures(max_overlap_ratio=d.max_overlap_ratio, packing_fraction=float(inside.mean()),
                       bed_height=top, kinetic_energy=d.kinetic_energy)


def settle(sim: Simulation, duration: float, check_every: int = 1000) -> None:
    """Run for `duration` [s]."""
    steps = int(math.ceil(duration / sim.dt))
    while steps > 0:
        k = min(check_every, steps)
        sim.step(k)
        steps -= k
