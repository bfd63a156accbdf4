"""All benchmark cases of issue 7 in one command: dembody (1 and 2 threads) against LIGGGHTS 3.8 (1 and
2 MPI ranks) on the same states, with ratios, thread scaling, memory per particle and the machine.

Cases (all PVC spheres 2.5-6 mm, Hertz-Mindlin with tangential history + EPSD2, dt 5e-5 s):

  settled_bed  the settled bed in an open steel box (`settled_bed.py`), 20,000 and 100,000 spheres
  drum         a closed cylinder mesh turning at 60 rpm about its horizontal axis, half immersed in
               the settled bed (`mesh_cases.py`, case drum), 20,000 spheres; also the mean torque on
               the drum in both engines
  paddles      the 100-body case of the mesh issue: 100 moving paddles in the bed (`mesh_cases.py`,
               case moving_bodies), 100,000 spheres
  hopper       discharge of a square hopper through a funnel mesh (`hopper.py`), 20,000 spheres: a
               flowing case, neighbour lists change often

Timing: for each case the settings are interleaved (dembody 1 thread, LIGGGHTS 1 rank, dembody 2
threads, LIGGGHTS 2 ranks, then again), `--repeat` rounds, best of the rounds kept; the load of the
machine is recorded before every timing (the cores are shared). Each dembody timing restores the
case state, runs `--warmup` steps, then times `--steps`; LIGGGHTS runs `--liggghts-warmup` steps
(its contact history starts at zero) then `--steps` timed ("Loop time"). Particle-steps per second
use the particles at the end of the timed run (the hopper loses some).

    .venv/bin/python benchmarks/run_all.py                          # everything (about 15-30 min)
    .venv/bin/python benchmarks/run_all.py --case settled_bed --particles 20000 --steps 500
    .venv/bin/python benchmarks/run_all.py --json docs/results/benchmarks_issue7/run_all.json
"""

from __future__ import annotations

import argparse
import gc
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import harness  # noqa: E402  (imports dembody first: it selects the threading layer)
import hopper  # noqa: E402
import mesh_cases  # noqa: E402
import settled_bed as bed  # noqa: E402

CASES = ("settled_bed", "drum", "paddles", "hopper")
DEFAULT_PARTICLES = {"settled_bed": [20000, 100000], "drum": [20000], "paddles": [100000], "hopper": [20000]}


def case_state(case: str, count: int, args, threads: int, log):
    """(simulation, state, record) of a case at `count` spheres, from the benchmark caches."""
    if case == "settled_bed":
        sim, state, settling = bed.settled_bed(count, args.cache_dir, args.rebuild, threads, log)
        return sim, state, {"settling": settling,
                            "description": f"{sim.particles.count:,} spheres settled in an open steel box"}
    if case == "hopper":
        sim, state, meta = hopper.case_state(count, args.cache_dir, args.rebuild, threads, log)
        return sim, state, {**meta, "description": hopper.describe(sim, meta)[0]}
    sub = "drum" if case == "drum" else "moving_bodies"
    size = mesh_cases.default_bodies(count)
    ns = argparse.Namespace(cache_dir=args.cache_dir, resettle=args.rebuild)
    sim, state, meta = mesh_cases.case_state(sub, count, size, ns, threads, log)
    return sim, state, {**meta, "description": " ".join(mesh_cases.describe_case(sub, sim, meta))}


def machine_load() -> dict:
    """Load average and the top of `top` now (other engineers share the cores)."""
    info = {"load_average": list(harness.os.getloadavg()), "others_busy_cores": harness.others_busy_cores()}
    try:
        out = subprocess.run(["top", "-bn1"], capture_output=True, text=True, timeout=20).stdout
        info["top"] = "\n".join(out.splitlines()[:15])
    except (OSError, subprocess.SubprocessError):
        pass
    return info


def drum_torque(sim, state, steps: int, warmup: int) -> list[float]:
    """Mean force [N] and torque [N m] on the drum over `steps` after `warmup` steps (dembody)."""
    sim.load_state_dict(state)
    sim.step(warmup)
    sim.take_mean_body_loads()
    sim.step(steps)
    return sim.take_mean_body_loads()[0].tolist()


def run_case(case: str, count: int, args, binary, threads, report, log) -> None:
    log(f"{case}: {count:,} spheres")
    try:
        sim, state, meta = case_state(case, count, args, max(threads) if threads else 1, log)
    except Exception as err:  # noqa: BLE001  (report and go on with the next case)
        log(f"  could not build the case: {type(err).__name__}: {err}")
        report["cases"].append({"case": case, "particles": count, "error": str(err)})
        return
    log(f"  {meta['description']}")
    n0 = sim.particles.count
    mesh_loads_every = 10 if case == "drum" else 0
    best: dict[tuple[str, int], dict] = {}
    loads = []

    def keep(row: dict, engine: str, k: int) -> None:
        """Record a timing with the load average now; keep it if it is the fastest of (engine, k)."""
        row["load_average"] = list(harness.os.getloadavg())
        loads.append(row)
        key = (engine, k)
        if key not in best or row["seconds"] < best[key]["seconds"]:
            best[key] = row

    for round_ in range(args.repeat):
        for k in threads:
            gc.collect()
            r = {"case": case, "case_particles": n0, "round": round_,
                 **harness.time_dembody(sim, state, k, args.steps, args.warmup, 1)}
            keep(r, "dembody", k)
            log(f"  round {round_ + 1}: dembody  {k} thread{'s' if k > 1 else ' '} "
                f"{r['particle_steps_per_s'] / 1e6:6.2f} M particle-steps/s  ({r['rebuilds']} rebuilds, "
                f"others busy on {r['others_busy_cores'] or 0:.1f} cores)")
            if binary and k in args.ranks:
                sim.load_state_dict(state)
                try:
                    q = {"case": case, "case_particles": n0, "round": round_,
                         **harness.run_liggghts(sim, k, args.steps, args.liggghts_warmup, binary,
                                                mesh_loads_every=mesh_loads_every)}
                except Exception as err:  # noqa: BLE001
                    log(f"  round {round_ + 1}: liggghts {k} rank(s) failed: {err}")
                    report["results"].append({"case": case, "engine": "liggghts", "particles": n0, "ranks": k,
                                              "error": str(err)})
                    continue
                keep(q, "liggghts", k)
                log(f"  round {round_ + 1}: liggghts {k} rank{'s' if k > 1 else ' '}   "
                    f"{q['particle_steps_per_s'] / 1e6:6.2f} M particle-steps/s  "
                    f"(others busy on {q['others_busy_cores'] or 0:.1f} cores)")
    rows = [best[key] for key in sorted(best)]
    report["results"].extend(rows)
    report["all_timings"].extend(loads)
    mem = harness.memory_report(sim)
    record = {"case": case, "particles": sim.particles.count, "particles_at_start": n0,
              "description": meta["description"], "memory": mem,
              "from_cache": meta.get("from_cache")}
    ours = {k: best[("dembody", k)] for k in threads if ("dembody", k) in best}
    theirs = {k: best[("liggghts", k)] for k in args.ranks if ("liggghts", k) in best}
    for k in sorted(set(ours) & set(theirs)):
        ratio = ours[k]["particle_steps_per_s"] / theirs[k]["particle_steps_per_s"]
        report["ratios"].append({"case": case, "particles": n0, "threads": k, "ranks": k,
                                 "dembody_over_liggghts": ratio})
    if 1 in ours and 2 in ours:
        record["thread_scaling"] = ours[2]["particle_steps_per_s"] / ours[1]["particle_steps_per_s"]
    if case == "drum":
        record["drum_loads_dembody"] = drum_torque(sim, state, args.steps, args.liggghts_warmup)
        record["drum_loads_liggghts"] = {k: theirs[k].get("mesh_loads", [None])[0] for k in sorted(theirs)}
        t_ours = record["drum_loads_dembody"][3]
        parts = [f"dembody {t_ours:.4f} N m"]
        for k, v in record["drum_loads_liggghts"].items():
            if v:
                parts.append(f"LIGGGHTS {k} rank(s) {v[3]:.4f} N m ({100 * (t_ours / v[3] - 1):+.1f} %)")
        log("  mean torque on the drum about its axis (x) over the timed steps: " + ", ".join(parts))
    report["cases"].append(record)
    log(f"  memory {mem['bytes_per_particle']:,.0f} B/particle in the simulation's arrays "
        f"({mem['pairs_per_particle']:.2f} listed pairs per particle)")
    for line in summary_lines(report, case, n0):
        log(line)
    log()
    del sim, state
    gc.collect()


def fmt(x) -> str:
    return "-" if x is None else f"{x / 1e6:.2f} M"


def summary_rows(report: dict) -> list[dict]:
    """One row per case and size: the table of the issue."""
    rows = []
    for c in report["cases"]:
        if "error" in c:
            continue
        n0 = c["particles_at_start"]
        pick = {}
        for r in report["results"]:
            if r["case"] == c["case"] and r.get("case_particles") == n0 and "error" not in r:
                pick[(r["engine"], r.get("threads") or r.get("ranks"))] = r["particle_steps_per_s"]
        ratio = {k: pick[("dembody", k)] / pick[("liggghts", k)] for k in (1, 2)
                 if ("dembody", k) in pick and ("liggghts", k) in pick}
        rows.append({"case": c["case"], "particles": n0, "dembody_1": pick.get(("dembody", 1)),
                     "dembody_2": pick.get(("dembody", 2)), "liggghts_1": pick.get(("liggghts", 1)),
                     "liggghts_2": pick.get(("liggghts", 2)), "ratio_1": ratio.get(1), "ratio_2": ratio.get(2),
                     "thread_scaling": c.get("thread_scaling"),
                     "bytes_per_particle": c["memory"]["bytes_per_particle"]})
    return rows


def table_lines(rows: list[dict]) -> list[str]:
    head = (f"  {'case':<12} {'particles':>9} {'ours 1 thr':>10} {'ours 2 thr':>10} {'LIG 1 rank':>10} "
            f"{'LIG 2 rank':>10} {'1/1':>5} {'2/2':>5} {'scaling':>7} {'B/particle':>10}")
    out = [head]
    for r in rows:
        ratio = lambda v: "-" if v is None else f"{v:.2f}"  # noqa: E731
        out.append(f"  {r['case']:<12} {r['particles']:>9,} {fmt(r['dembody_1']):>10} {fmt(r['dembody_2']):>10} "
                   f"{fmt(r['liggghts_1']):>10} {fmt(r['liggghts_2']):>10} {ratio(r['ratio_1']):>5} "
                   f"{ratio(r['ratio_2']):>5} {ratio(r['thread_scaling']):>7} {r['bytes_per_particle']:>10,.0f}")
    return out


def summary_lines(report: dict, case: str, count: int) -> list[str]:
    rows = [r for r in summary_rows(report) if r["case"] == case and r["particles"] == count]
    return table_lines(rows) if rows else []


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", default=",".join(CASES), help=f"comma-separated, of {', '.join(CASES)} (default all)")
    ap.add_argument("--particles", type=bed.parse_list, default=None,
                    help="sphere counts for every chosen case (default: settled_bed 20000,100000; drum 20000; "
                         "paddles 100000; hopper 20000)")
    ap.add_argument("--steps", type=int, default=500, help="timed steps per setting (default 500)")
    ap.add_argument("--warmup", type=int, default=50, help="untimed dembody steps before each timing (default 50)")
    ap.add_argument("--liggghts-warmup", type=int, default=200,
                    help="untimed LIGGGHTS steps before its timed run (default 200)")
    ap.add_argument("--repeat", type=int, default=2, help="interleaved rounds, best kept (default 2)")
    harness.add_engine_arguments(ap)
    ap.add_argument("--cache-dir", type=Path, default=bed.CACHE_DIR, help=f"case states (default {bed.CACHE_DIR})")
    ap.add_argument("--rebuild", action="store_true", help="build the case states again even if cached")
    args = ap.parse_args(argv)
    args.case = harness.parse_cases(args.case, CASES, ap, "--case")
    harness.finish_timing_arguments(args, ap)
    return args


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    log, machine, binary, threads, refused = harness.begin(args)
    machine["load_at_start"] = machine_load()
    report = {"benchmark": "run_all", "machine": machine,
              "settings": {"cases": args.case, "particles": args.particles, "steps": args.steps,
                           "warmup": args.warmup, "liggghts_warmup": args.liggghts_warmup, "repeat": args.repeat,
                           "threads": threads, "ranks": args.ranks, "dt": bed.BED["dt"],
                           "command": " ".join([Path(sys.argv[0]).name] + (sys.argv[1:] if argv is None else argv))},
              "cases": [], "results": [], "ratios": [], "all_timings": []}
    log("dembody against LIGGGHTS 3.8: PVC spheres 2.5-6 mm, Hertz-Mindlin + tangential history + EPSD2, "
        f"dt {bed.BED['dt']:g} s")
    harness.log_preamble(log, machine, binary, refused, args.no_liggghts,
                         extra=(machine["load_at_start"].get("top", ""),))
    warm = bed.build_bed(300)  # load (or compile) the kernels before any timing
    warm.step(2)
    del warm
    t0 = time.perf_counter()
    for case in args.case:
        for count in (args.particles or DEFAULT_PARTICLES[case]):
            run_case(case, count, args, binary, threads, report, log)
    report["summary"] = summary_rows(report)
    report["machine"]["load_at_end"] = machine_load()
    report["wall_s"] = time.perf_counter() - t0
    log("summary (particle-steps per second, best of the rounds; ratios dembody / LIGGGHTS, > 1: dembody faster)")
    for line in table_lines(report["summary"]):
        log(line)
    harness.write_report(report, args.json, log)
    return 0


if __name__ == "__main__":
    sys.exit(main())
