"""CPU-time comparison with LIGGGHTS on one core (issue 7): robust where other jobs share the cores.

Wall-clock timings on a shared machine measure the other jobs as much as the engines. The CPU time
an engine's process spends on a run does not depend much on who else is running (caches and
frequency aside), so for ONE thread / ONE rank it gives a fairer ratio:

  dembody   `time.process_time()` around `--steps` steps at 1 thread (after `--warmup` steps);
  LIGGGHTS  the CPU time of the finished child processes (`getrusage(RUSAGE_CHILDREN)`: mpirun and
            liggghts, user + system) of a run with `--liggghts-warmup` + `--steps` steps minus that of a
            run with `--liggghts-warmup` steps only: set-up, reading the data and the warm-up cancel.

It says nothing about two threads or ranks (idle waiting is not CPU time). Best of `--repeat`.

    .venv/bin/python benchmarks/cpu_time_compare.py --case settled_bed --particles 20000,100000
"""

from __future__ import annotations

import argparse
import gc
import resource
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import harness  # noqa: E402
import numba  # noqa: E402
import run_all  # noqa: E402
import settled_bed as bed  # noqa: E402


def children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def liggghts_cpu(sim, steps: int, warmup: int, binary: str) -> float:
    """CPU seconds LIGGGHTS (1 rank) spends on `steps` steps after `warmup`."""
    c0 = children_cpu()
    harness.run_liggghts(sim, 1, steps, warmup, binary)
    full = children_cpu() - c0
    c0 = children_cpu()
    harness.run_liggghts(sim, 1, 1, warmup, binary)  # the same set-up and warm-up, one step
    base = children_cpu() - c0
    return full - base


def dembody_cpu(sim, state, steps: int, warmup: int) -> float:
    numba.set_num_threads(1)
    sim.load_state_dict(state)
    sim.step(warmup)
    gc.collect()
    gc.disable()
    try:
        c0 = time.process_time()
        sim.step(steps)
        return time.process_time() - c0
    finally:
        gc.enable()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", default="settled_bed")
    ap.add_argument("--particles", type=bed.parse_list, default=None)
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--warmup", type=int, default=50)
    ap.add_argument("--liggghts-warmup", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--no-liggghts", action="store_true", help="dembody only (for before/after comparisons)")
    ap.add_argument("--json", default=None, metavar="PATH")
    args = ap.parse_args(argv)
    binary = None if args.no_liggghts else harness.liggghts_binary()
    if not binary and not args.no_liggghts:
        raise SystemExit("LIGGGHTS is not installed")
    cases = [c.strip() for c in args.case.split(",") if c.strip()]
    ns = argparse.Namespace(cache_dir=bed.CACHE_DIR, rebuild=False)
    out = {"benchmark": "cpu_time_compare", "machine": harness.machine_info(), "steps": args.steps, "rows": []}
    for case in cases:
        for count in (args.particles or run_all.DEFAULT_PARTICLES[case]):
            sim, state, _ = run_all.case_state(case, count, ns, 1, print)
            n = sim.particles.count
            ours, theirs = [], []
            for _ in range(args.repeat):
                ours.append(dembody_cpu(sim, state, args.steps, args.warmup))
                if binary:
                    sim.load_state_dict(state)
                    theirs.append(liggghts_cpu(sim, args.steps, args.liggghts_warmup, binary))
            a = min(ours)
            if not binary:
                row = {"case": case, "particles": n, "steps": args.steps, "dembody_cpu_s": a,
                       "dembody_particle_steps_per_cpu_s": n * args.steps / a, "all_dembody_cpu_s": ours}
                out["rows"].append(row)
                print(f"{case} {n:,} spheres, {args.steps} steps on one core: dembody {a:.2f} CPU s "
                      f"({row['dembody_particle_steps_per_cpu_s'] / 1e6:.2f} M particle-steps per CPU second)")
                del sim, state
                continue
            b = min(theirs)
            row = {"case": case, "particles": n, "steps": args.steps, "dembody_cpu_s": a, "liggghts_cpu_s": b,
                   "dembody_particle_steps_per_cpu_s": n * args.steps / a,
                   "liggghts_particle_steps_per_cpu_s": n * args.steps / b, "ratio": b / a,
                   "all_dembody_cpu_s": ours, "all_liggghts_cpu_s": theirs}
            out["rows"].append(row)
            print(f"{case} {n:,} spheres, {args.steps} steps on one core: dembody {a:.2f} CPU s "
                  f"({row['dembody_particle_steps_per_cpu_s'] / 1e6:.2f} M particle-steps per CPU second), LIGGGHTS "
                  f"{b:.2f} CPU s ({row['liggghts_particle_steps_per_cpu_s'] / 1e6:.2f} M); ratio {row['ratio']:.2f}")
            del sim, state
    harness.write_report(out, args.json, print)
    return 0


if __name__ == "__main__":
    sys.exit(main())
