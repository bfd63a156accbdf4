"""Runnable elevator example: loaded buckets of the coupled bucket belt carried over the head drum.

The bucket belt machine (`MachineBucketBelt`) is not a machine kind of the case file yet, so this
example builds its case in code from `belt_case` (89 steel bucket bodies driven by the belt, PVC
grains resting in a few buckets on the up-leg just below the head) and writes the usual outputs:
particles.pvd / meshes.pvd (ParaView), timeseries.csv, case.yaml and summary.json. At the default
4.22 m/s the Froude number Fr^2 = v^2 / (g r_T) is about 8.9: the grains are thrown off the buckets
as they go round the head drum (centrifugal discharge) and leave the head region.

Used by `dembody elevator belt`; expected results in cases/elevator/README.md.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from dembody.elevator.bucket_belt import BucketBeltParams, MachineBucketBelt
from dembody.elevator.coupled_belt import COUPLED_BUCKET_GEOMETRY, belt_case
from dembody.io.case import parse_case

#: Buckets loaded in the example: the ones on the up-leg just below the head drum at t = 0
#: (belt positions 5.66 ... 6.07 m; the head arc runs from 6.14 m to 6.79 m).
LOADED_BUCKETS = (41, 42, 43, 44)
QUICK_LOADED_BUCKETS = (41, 42)


@dataclass(frozen=True)
class BeltExampleSettings:
    """Settings of the belt example, SI units."""

    end_time_s: float = 0.4             # simulated time [s]: the last loaded bucket is 1 m past the head
    output_interval_s: float = 0.01     # VTK frame and CSV row spacing [s]
    dt_s: float = 4e-5                  # DEM step = coupling interval [s], below the sticking limit
    grain_diameter_m: float = 0.006     # PVC grains [m]
    grains_per_bucket: int = 8          # side by side along the bucket width
    loaded_buckets: tuple[int, ...] = LOADED_BUCKETS
    belt_speed_m_per_s: float = 4.22    # v [m/s]

    def __post_init__(self) -> None:
        for name in ("end_time_s", "output_interval_s", "dt_s", "grain_diameter_m", "belt_speed_m_per_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} = {value!r} is invalid; allowed: finite, > 0")
        if not (isinstance(self.grains_per_bucket, int) and 1 <= self.grains_per_bucket <= 15):
            raise ValueError(f"grains_per_bucket = {self.grains_per_bucket!r} is invalid; allowed: 1 ... 15 "
                             "(side by side across the 0.125 m bucket width)")


#: A short run for a first look and the tests: the two lowest loaded buckets, 0.35 s, 4 grains each.
QUICK_SETTINGS = BeltExampleSettings(end_time_s=0.35, grains_per_bucket=4, loaded_buckets=QUICK_LOADED_BUCKETS)


#: A grain within this distance [m] of a bucket's joint lies in that bucket (the farthest point of the
#: 0.125 x 0.106 x 0.1 m bucket is 0.16 m from its joint).
IN_BUCKET_DISTANCE_M = 0.18


def grains_in_buckets(grain_positions: np.ndarray, joint_positions: np.ndarray) -> int:
    """Number of grains (positions [n, 3], m) within `IN_BUCKET_DISTANCE_M` of any of the joints
    (positions [m, 3], m) of the buckets they were loaded into."""
    if len(grain_positions) == 0:
        return 0
    d2 = ((grain_positions[:, None, :] - joint_positions[None, :, :]) ** 2).sum(axis=2)
    return int((d2.min(axis=1) <= IN_BUCKET_DISTANCE_M ** 2).sum())


def belt_example_case(settings: BeltExampleSettings):
    """(case, machine) of the example: `belt_case` with the loaded buckets of `settings`, its domain
    widened towards +x and above the head so that the discharged grains stay visible for a while."""
    params = BucketBeltParams(belt_speed_m_per_s=settings.belt_speed_m_per_s)
    machine = MachineBucketBelt(params)
    case = belt_case(machine, COUPLED_BUCKET_GEOMETRY, settings.loaded_buckets, settings.grain_diameter_m,
                     settings.grains_per_bucket, settings.dt_s)
    data = case.model_dump(mode="json")
    head = params.axis_distance_m
    lo, hi = data["domain"]["min"], data["domain"]["max"]
    data["domain"] = {"min": [lo[0], lo[1], head - 1.5], "max": [1.5, hi[1], head + 1.0]}
    data["name"] = "elevator_belt_head"
    data["description"] = ("bucket belt at %.2f m/s carrying PVC grains in buckets %s over the head drum"
                           % (settings.belt_speed_m_per_s, list(settings.loaded_buckets)))
    data["time"]["end"] = settings.end_time_s
    data["output"] = {"interval": settings.output_interval_s, "vtk": True}
    return parse_case(data, "elevator belt example"), machine


def run_belt_example(out_dir: str | Path, settings: BeltExampleSettings = BeltExampleSettings(),
                     until: float | None = None, progress=None, threads: int | None = None) -> dict:
    """Run the example into `out_dir` up to `until` [s] (default `settings.end_time_s`). `progress`,
    if given, is called with the simulated time [s] after each chunk. Returns the summary (also in
    summary.json): grains, grains in the buckets / above the head / discharged at the end, highest
    grain [m], simulated time [s], steps, wall time [s]."""
    import numba

    from dembody.coupling import CoupledSimulation
    from dembody.io.build import build_simulation
    from dembody.io.files import atomic_write_text, ensure_writable_folder
    from dembody.io.output import TimeSeries, write_collection, write_meshes_vtk, write_particles_vtk

    end_time = settings.end_time_s if until is None else until
    if not (math.isfinite(end_time) and end_time > 0.0):
        raise ValueError(f"until = {end_time!r} is invalid; allowed: finite, > 0 s")
    if threads:
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    out = ensure_writable_folder(Path(out_dir))
    for sub in ("particles", "meshes"):
        ensure_writable_folder(out / sub)
        for old in (out / sub).glob(f"{sub}_*.vtu"):  # frames of an earlier run of the example
            old.unlink()
    case, machine = belt_example_case(settings)
    atomic_write_text(out / "case.yaml", yaml.safe_dump(case.model_dump(mode="json"), sort_keys=False))
    wall0 = time.perf_counter()
    sim = build_simulation(case)
    grains = sim.particles.count
    coupled = CoupledSimulation(sim, machine, use_arrays=True)
    coupled.initialize()
    series = TimeSeries(out / "timeseries.csv")
    particles_pvd, meshes_pvd = [], []

    def write_outputs() -> None:
        series.append(sim.diagnostics())
        name = f"particles/particles_{sim.step_count:09d}.vtu"
        write_particles_vtk(sim, out / name)
        particles_pvd.append((sim.time, name))
        write_collection(out / "particles.pvd", particles_pvd)
        mesh_name = f"meshes/meshes_{sim.step_count:09d}.vtu"
        write_meshes_vtk(sim, out / mesh_name)
        meshes_pvd.append((sim.time, mesh_name))
        write_collection(out / "meshes.pvd", meshes_pvd)

    end_step = int(round(end_time / sim.dt))
    out_every = max(1, int(round(settings.output_interval_s / sim.dt)))
    chunk = max(1, out_every // 5)
    z_max = float(sim.particles.position[:, 2].max()) if grains else 0.0
    write_outputs()
    try:
        while sim.step_count < end_step:
            coupled.step(min(chunk, end_step - sim.step_count))
            if sim.particles.count:
                z_max = max(z_max, float(sim.particles.position[:, 2].max()))
            if sim.step_count % out_every == 0 or sim.step_count == end_step:
                write_outputs()
            if progress is not None:
                progress(sim.time)
    finally:
        coupled.close()
    wall = time.perf_counter() - wall0
    head = machine.params.axis_distance_m
    r_t = machine.params.pitch_radius_m
    joints = machine.body_state_arrays()[0][list(settings.loaded_buckets)]
    in_buckets = grains_in_buckets(sim.particles.position, joints)
    summary = {
        "case": case.name, "belt_speed_m_per_s": settings.belt_speed_m_per_s,
        "froude_squared": settings.belt_speed_m_per_s ** 2 / (machine.params.gravity_m_per_s2 * r_t),
        "loaded_buckets": list(settings.loaded_buckets), "grains": grains,
        "grain_diameter_m": settings.grain_diameter_m,
        "grains_in_their_buckets_at_end": in_buckets,
        "grains_thrown_off_at_end": int(grains - in_buckets),
        "grains_left_domain": int(sim.lost_count),
        "highest_grain_m": z_max, "head_drum_axis_m": head,
        "simulated_time_s": sim.time, "steps": int(sim.step_count), "dt_s": sim.dt,
        "wall_seconds": wall, "threads": numba.get_num_threads(),
        "files": ["particles.pvd", "meshes.pvd", "timeseries.csv", "case.yaml", "summary.json"],
    }
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary
