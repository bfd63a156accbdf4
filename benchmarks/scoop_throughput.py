"""Benchmark: what the elevator's meshes and the coupling cost in the boot scooping run (issue 18).

From a scoop run's checkpoint (a folder of `dembody elevator scoop`, its `checkpoint.npz`), the
coupled boot run is stepped for `--steps` steps and timed; then a settled bed of the same particle
count and grain sizes (benchmarks/settled_bed.py's bed: PVC in an open steel box, no meshes, no
machine) is timed at the same step. Printed: particle-steps per second of both, their ratio (the
share of the step the 89 bucket meshes, the housing mesh, the belt walls and the coupling take), the
machine, and from the run's result.json the wall time it took to reach its end or steady state.

    .venv/bin/python benchmarks/scoop_throughput.py RUN_FOLDER [--steps 600] [--threads 1,2] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import harness  # noqa: E402
import numba  # noqa: E402

from dembody.elevator.scoop import CHECKPOINT_FILE, ScoopRun, ScoopSpec  # noqa: E402
from dembody.io.output import read_checkpoint  # noqa: E402
from dembody.studies.settled_bed import build_settling_bed  # noqa: E402


def time_scoop(folder: Path, steps: int, warmup: int, threads: int) -> dict:
    """Coupled boot run from the folder's checkpoint: `warmup` steps, then `steps` timed."""
    state = read_checkpoint(folder / CHECKPOINT_FILE)
    book = json.loads(str(state["scoop/book"][()]))
    run = ScoopRun(ScoopSpec(**book["spec"]))
    run.load_state_dict(state)
    numba.set_num_threads(threads)
    run.coupled.step(warmup)
    t0 = time.perf_counter()
    run.coupled.step(steps)
    seconds = time.perf_counter() - t0
    n = run.sim.particles.count
    d = 2.0 * run.sim.particles.radius
    return {"case": "scoop", "label": run.spec.label(), "particles": n, "threads": threads, "steps": steps,
            "seconds": seconds, "particle_steps_per_s": n * steps / seconds, "dt": run.sim.dt,
            "simulated_time_s": run.time, "diameters": (float(d.min()), float(d.max())),
            "triangles": len(run.sim.meshes.tri_world)}


def time_bed(count: int, dt: float, diameters: tuple[float, float], steps: int, warmup: int, threads: int,
             settle_s: float = 0.3) -> dict:
    """A bed of `count` spheres of the same sizes in a box, settled for `settle_s` [s], then timed."""
    sim = build_settling_bed(count=count, dt=dt, min_diameter=diameters[0], max_diameter=diameters[1], seed=1)
    numba.set_num_threads(threads)
    sim.step(int(settle_s / dt))
    state = sim.state_dict()
    return harness.time_dembody(sim, state, threads, steps, warmup) | {"case": "settled_bed"}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a `dembody elevator scoop` output folder with checkpoint.npz")
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--warmup", type=int, default=50)
    ap.add_argument("--threads", type=harness.parse_list, default=[1, 2])
    ap.add_argument("--settle", type=float, default=0.3, help="settling of the comparison bed [s] (default 0.3)")
    ap.add_argument("--json", default=None, help="write the report to this file ('-' for stdout)")
    args = ap.parse_args(argv)
    machine = harness.machine_info()
    out = sys.stderr if args.json == "-" else sys.stdout
    for line in harness.format_machine(machine):
        print(line, file=out)
    rows = []
    for threads in args.threads:
        scoop = time_scoop(args.run, args.steps, args.warmup, threads)
        bed = time_bed(scoop["particles"], scoop["dt"], scoop["diameters"], args.steps, args.warmup, threads,
                       args.settle)
        ratio = scoop["particle_steps_per_s"] / bed["particle_steps_per_s"]
        rows.append({"threads": threads, "scoop": scoop, "settled_bed": bed, "ratio_scoop_to_bed": ratio})
        print(f"{threads} thread(s): boot run {scoop['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s "
              f"({scoop['particles']:,} grains, {scoop['triangles']:,} triangles, {1e3 * scoop['seconds'] / args.steps:.1f} "
              f"ms/step); settled bed of the same count {bed['particle_steps_per_s'] / 1e6:.2f} M; ratio {ratio:.2f}",
              file=out)
    result_path = args.run / "result.json"
    reached = None
    if result_path.exists():
        r = json.loads(result_path.read_text())
        reached = {"wall_seconds": r.get("wall_seconds"), "simulated_time_s": r.get("simulated_time_s"),
                   "stopped": r.get("stopped"), "particles_peak": r.get("particles_peak"),
                   "coarse_grain": r.get("coarse_grain", {}).get("factor")}
        print(f"the run: {reached['simulated_time_s']:.2f} s simulated in {reached['wall_seconds'] / 60:.1f} min of "
              f"wall time (stopped: {reached['stopped']}; peak {reached['particles_peak']:,} grains, coarse grain "
              f"{reached['coarse_grain']})", file=out)
    report = {"benchmark": "scoop_throughput", "machine": machine, "rows": rows, "run": reached}
    if args.json:
        text = json.dumps(report, indent=2)
        if args.json == "-":
            print(text)
        else:
            Path(args.json).write_text(text + "\n")


if __name__ == "__main__":
    main()
