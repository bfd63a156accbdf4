"""Benchmark: a settled bed of PVC spheres in an open steel box (issue 8).

Prints particle-steps per second of dembody for beds of 20,000 and 100,000 spheres (2.5-6 mm,
Hertz-Mindlin with tangential history + EPSD2 rolling resistance, dt 5e-5 s) at 1 and 2 threads,
the JIT compile time and the memory per particle. If LIGGGHTS is installed (Debian package
`liggghts`) the same state is run there on 1 and 2 MPI ranks and the ratio dembody / LIGGGHTS is
printed (> 1: dembody is faster).

The settled beds are cached in benchmarks/.cache/bed_<N>.npz (a dembody checkpoint) with the
settling parameters in bed_<N>.json; a bed is settled again when the parameters change or with
--resettle. Every timed run starts from the cached state.

    .venv/bin/python benchmarks/settled_bed.py                  # 20,000 and 100,000; 1000 steps
    .venv/bin/python benchmarks/settled_bed.py --quick          # 3,000 spheres, 200 steps, ~1 min
    .venv/bin/python benchmarks/settled_bed.py --particles 20000 --steps 2000 --json out.json

More cases: add a module next to this one that builds its own `Simulation` and uses harness.py for
timing, memory, compile time and the LIGGGHTS comparison (the deck is written from the simulation).
"""

from __future__ import annotations

import argparse
import gc
import math
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import harness  # noqa: E402  (imports dembody first: it selects the threading layer)
import numba  # noqa: E402
import numpy as np  # noqa: E402

from dembody.studies.settled_bed import build_settling_bed, measure_bed, settle  # noqa: E402

CASE = "settled_bed"
CACHE_DIR = HERE / ".cache"

# The bed: build_settling_bed's PVC spheres 2.5-6 mm in a steel box; a denser initial packing than
# its default (0.35 instead of 0.3) shortens the fall.
BED = {"dt": 5e-5, "seed": 1, "insertion_fraction": 0.35}
# Settling: the free-fall time of the top of the initial packing plus RELAX_TIME, then more chunks
# of CHUNK_TIME (at most EXTRA_TIME in all) until the rms speed is below QUIET_SPEED.
RELAX_TIME = 0.15    # s
CHUNK_TIME = 0.05    # s
EXTRA_TIME = 0.30    # s
QUIET_SPEED = 0.01   # m/s
SETTLE_RULE = 1      # bump when the settling procedure changes (invalidates the cache)


def bed_parameters(count: int) -> dict:
    """What determines a cached bed."""
    return {"count": int(count), **BED, "relax_time": RELAX_TIME, "chunk_time": CHUNK_TIME,
            "extra_time": EXTRA_TIME, "quiet_speed": QUIET_SPEED, "settle_rule": SETTLE_RULE}


def build_bed(count: int):
    """The unsettled bed (also the container a cached state is loaded into)."""
    return build_settling_bed(count=count, **BED)


def rms_speed(sim) -> float:
    v = sim.particles.velocity
    return float(np.sqrt(np.mean(np.sum(v * v, axis=1)))) if len(v) else 0.0


def settle_bed(sim, log) -> dict:
    """Settle under gravity; returns what happened."""
    p = sim.particles
    top = float(np.max(p.position[:, 2] + p.radius))
    g = float(np.linalg.norm(sim.gravity))
    duration = math.sqrt(2.0 * top / g) + RELAX_TIME
    t0 = time.perf_counter()
    settle(sim, duration)
    extra = 0.0
    while rms_speed(sim) > QUIET_SPEED and extra < EXTRA_TIME - 1e-12:
        settle(sim, CHUNK_TIME)
        extra += CHUNK_TIME
    wall = time.perf_counter() - t0
    info = {"simulated_s": sim.time, "wall_s": wall, "rms_speed": rms_speed(sim),
            "quiet": rms_speed(sim) <= QUIET_SPEED, "rebuilds": sim.rebuilds}
    try:
        m = measure_bed(sim)
        info.update(packing_fraction=m.packing_fraction, bed_height=m.bed_height,
                    max_overlap_ratio=m.max_overlap_ratio, kinetic_energy=m.kinetic_energy)
    except ValueError as err:  # bed too small to measure away from the walls
        info["measure"] = str(err)
    log(f"  settled in {wall:.1f} s wall ({sim.time:.3f} s simulated, {sim.step_count} steps, "
        f"rms speed {info['rms_speed'] * 1e3:.2f} mm/s{'' if info['quiet'] else ', NOT quiet'})")
    return info


def settled_bed(count: int, cache_dir: Path, resettle: bool, threads: int, log):
    """(simulation holding the settled state, the state dict, the settling record); from the cache
    when it matches the parameters, else settled now and cached."""
    npz = cache_dir / f"bed_{count}.npz"
    meta_path = cache_dir / f"bed_{count}.json"
    params = bed_parameters(count)
    cached = None if resettle else harness.cached_state(npz, meta_path, params, lambda meta: build_bed(count), log,
                                                        "settled state", "settling again")
    if cached:
        sim, state, meta = cached
        return sim, state, {**meta["settling"], "from_cache": True}
    numba.set_num_threads(threads)
    sim = build_bed(count)
    log(f"  settling {sim.particles.count:,} spheres in a {sim.domain[1][0] * 1e3:.0f} mm square box "
        f"({threads} thread{'s' if threads != 1 else ''}) ...")
    info = settle_bed(sim, log)
    sim, state = harness.store_state(sim, npz, meta_path, {"parameters": params, "settling": info},
                                     lambda: build_bed(count))
    return sim, state, {**info, "from_cache": False}


parse_list = harness.parse_list  # the other benchmarks read it from here


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=parse_list, default=None,
                    help="bed sizes, comma-separated (default 20000,100000; --quick: 3000)")
    harness.add_engine_arguments(ap)
    harness.add_quick_timing_arguments(ap, "decks, data files and logs")
    ap.add_argument("--no-compile", action="store_true", help="skip the compile-time measurement")
    ap.add_argument("--cache-dir", type=Path, default=CACHE_DIR, help=f"settled beds (default {CACHE_DIR})")
    ap.add_argument("--resettle", action="store_true", help="settle the beds again even if cached")
    args = ap.parse_args(argv)
    harness.finish_timing_arguments(args, ap, full_particles=[20000, 100000])
    return args


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    log, machine, binary, threads, refused = harness.begin(args)
    report = {"benchmark": CASE, "machine": machine,
              "settings": {"particles": args.particles, "steps": args.steps, "warmup": args.warmup,
                           "liggghts_warmup": args.liggghts_warmup, "threads": threads, "ranks": args.ranks,
                           "repeat": args.repeat, "quick": args.quick, "bed": BED},
              "compile": None, "cases": [], "results": [], "ratios": []}

    log("dembody benchmark: settled bed of PVC spheres 2.5-6 mm in an open steel box")
    log(f"  Hertz-Mindlin + tangential history + EPSD2 rolling resistance, dt {BED['dt']:g} s")
    harness.log_preamble(log, machine, binary, refused, args.no_liggghts)

    if not args.no_compile:
        log("compile time (fresh process, empty NUMBA_CACHE_DIR) ...")
        try:
            c = harness.compile_time()
            report["compile"] = c
            log(f"  JIT compile {c['cold']['total_s']:.1f} s (packing kernel {c['cold']['packing_s']:.1f} s, "
                f"first step {c['cold']['first_step_s']:.1f} s); with the cache filled: "
                f"{c['cached']['total_s']:.1f} s; import {c['cold']['import_s']:.1f} s")
        except Exception as err:  # noqa: BLE001  (report and go on with the timings)
            report["compile"] = {"error": str(err)}
            log(f"  compile-time probe failed: {err}")
        log()

    # Load (or compile) the kernels in this process before any timing.
    warm = build_bed(300)
    warm.step(2)
    del warm

    settle_threads = max(threads) if threads else 1
    for count in args.particles:
        log(f"bed of {count:,} spheres")
        sim, state, settling = settled_bed(count, args.cache_dir, args.resettle, settle_threads, log)
        gc.collect()
        rss0 = harness.rss_bytes()
        n = sim.particles.count
        mem = harness.memory_report(sim)
        case = {"case": CASE, "particles": n, "settling": settling, "memory": mem}
        if "packing_fraction" in settling:
            log(f"  bed height {settling['bed_height'] * 1e3:.1f} mm, packing fraction "
                f"{settling['packing_fraction']:.3f}, max overlap/radius {settling['max_overlap_ratio']:.4f}, "
                f"{mem['pairs_per_particle']:.1f} listed pairs per particle")
        rows = []
        for k in threads:
            r = {"case": CASE, **harness.time_dembody(sim, state, k, args.steps, args.warmup, args.repeat)}
            rows.append(r)
            report["results"].append(r)
            log(harness.result_table([r])[1] if len(rows) > 1 else "\n".join(harness.result_table([r])))
        case["rss_growth_bytes_per_particle"] = max(0, harness.rss_bytes() - rss0) / n
        case["peak_rss_bytes"] = harness.peak_rss_bytes()
        if binary:
            harness.time_liggghts_ranks(sim, state, CASE, count, args, binary, rows, report, log)
        log(f"  memory: {mem['bytes_per_particle']:,.0f} B/particle in the simulation's arrays "
            f"({mem['particle_field_bytes_per_particle']:,.0f} particle fields + "
            f"{mem['pair_bytes_per_particle']:,.0f} neighbour lists, pair loads and histories); "
            f"process RSS grew {case['rss_growth_bytes_per_particle']:,.0f} B/particle while timing, "
            f"peak RSS {case['peak_rss_bytes'] / 2 ** 20:,.0f} MiB")
        del sim, state
        harness.end_case(rows, CASE, n, case, report, log)

    harness.write_report(report, args.json, log)
    return 0


if __name__ == "__main__":
    sys.exit(main())
