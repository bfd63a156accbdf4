"""Benchmark: the vectorised body-state door on the coupled elevator (issue 5).

89 bucket bodies (the parametric bucket, 512 triangles each: 45,568 triangles) driven by
`MachineBucketBelt` at 4.22 m/s, dt = 5e-5 s, through `CoupledSimulation`, with a few PVC spheres in
ten buckets. In one process, from the same start, for the dict path (`body_states` ->
`RigidBody.set_reference_state` per body, `_update_meshes` loop per body) and the array path
(`body_state_arrays` -> `Simulation.set_body_states`, one compiled re-posing call):
- door: us per coupling step of machine step + state transfer + mesh re-posing (no DEM kernels);
- full: us per coupled DEM step (everything, including the triangle-grid rebuild), for the dict path
  with the grid over all triangles (the code before issue 5's door: "before"), the array path with
  that grid, and the array path with the grid of only the triangles near the particles ("after",
  the default; `body_meshes.SUBSET_GRID_FRACTION`).
Usage: .venv/bin/python benchmarks/elevator_coupling.py [--steps N] [--repeat R] [--json]
"""

from __future__ import annotations

import argparse
import json
import time
import warnings

import numpy as np
from harness import format_machine, machine_info  # noqa: E402  (benchmarks/ on sys.path when run as a script)

from dembody.elevator.coupled_belt import belt_simulation


def door_us(use_arrays: bool, steps: int, repeat: int) -> tuple[float, np.ndarray]:
    cs, machine = belt_simulation(loaded_buckets=range(10, 20), use_arrays=use_arrays)
    cs.initialize()
    sim = cs.sim
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(steps):
            machine.step(machine.t, sim.dt)
            cs.pull_states()             # outside a step: the meshes follow at once
        best = min(best, (time.perf_counter() - t0) / steps * 1e6)
    return best, sim.meshes.tri_world.copy()


def full_us(use_arrays: bool, steps: int, subset_grid: bool = True) -> tuple[float, np.ndarray]:
    import dembody.engine.body_meshes as body_meshes

    saved = body_meshes.SUBSET_GRID_FRACTION
    body_meshes.SUBSET_GRID_FRACTION = saved if subset_grid else 0.0
    try:
        cs, _ = belt_simulation(loaded_buckets=range(10, 20), use_arrays=use_arrays)
        cs.step(2)                        # compile, first lists
        t0 = time.perf_counter()
        cs.step(steps)
        wall = time.perf_counter() - t0
    finally:
        body_meshes.SUBSET_GRID_FRACTION = saved
    order = np.argsort(cs.sim.particles.ids)
    return wall / steps * 1e6, cs.sim.particles.position[order].copy()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--full-steps", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    warnings.simplefilter("ignore")
    door_us(True, 2, 1)                   # compile the pose kernel
    d_dict, tri_dict = door_us(False, a.steps, a.repeat)
    d_arr, tri_arr = door_us(True, a.steps, a.repeat)
    f_dict, x_dict = full_us(False, a.full_steps, subset_grid=False)
    f_arr_full, x_arr_full = full_us(True, a.full_steps, subset_grid=False)
    f_arr, x_arr = full_us(True, a.full_steps)
    r = {"bodies": 89, "triangles": int(tri_arr.shape[0]), "door_steps": a.steps, "full_steps": a.full_steps,
         "door_us_per_step": {"dict": d_dict, "arrays": d_arr, "speed_up": d_dict / d_arr},
         "full_us_per_step": {"before_dict_full_grid": f_dict, "arrays_full_grid": f_arr_full,
                              "after_arrays_subset_grid": f_arr, "speed_up": f_dict / f_arr},
         "max_triangle_difference_m": float(np.abs(tri_dict - tri_arr).max()),
         "max_particle_difference_m": float(max(np.abs(x_dict - x_arr).max(), np.abs(x_dict - x_arr_full).max())),
         "machine": machine_info()}
    if a.json:
        print(json.dumps(r, indent=2))
        return
    print("\n".join(format_machine(r["machine"])))
    print(f"89 bucket bodies, {r['triangles']} triangles, 4.22 m/s, dt 5e-5 s")
    print(f"door (machine step + states + re-posing), best of {a.repeat} x {a.steps} steps: "
          f"dict {d_dict:.0f} us, arrays {d_arr:.0f} us per step ({d_dict / d_arr:.1f} x)")
    print(f"full coupled DEM step ({a.full_steps} steps): before (dict, full grid) {f_dict:.0f} us, arrays with "
          f"the full grid {f_arr_full:.0f} us, after (arrays, subset grid) {f_arr:.0f} us ({f_dict / f_arr:.1f} x)")
    print(f"same results: triangles differ by {r['max_triangle_difference_m']:.2g} m, particles by "
          f"{r['max_particle_difference_m']:.2g} m")


if __name__ == "__main__":
    main()
