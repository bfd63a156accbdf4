"""Before/after timing of two source trees of dembody on the cases of `run_all.py` (dembody only).

Each round runs `run_all.py --no-liggghts --repeat 1` once per tree, alternating the trees (A, B, A, B,
...), each in a fresh process with PYTHONPATH set to that tree; the best round per tree, case and
thread count is kept and the speed-up B / A printed. The benchmark code and the cached case states
are this tree's for both, so only the engine differs (`--own-scripts`: each tree runs its own
benchmark scripts on the shared cached states, for a refactoring that changed the engine's API).

    .venv/bin/python benchmarks/compare_trees.py /work/main /work/perf --case settled_bed,hopper \\
        --rounds 2 --json docs/results/benchmarks_issue7/before_after.json
    .venv/bin/python benchmarks/compare_trees.py /work/main /work/perf --cpu --case settled_bed,drum,hopper \
        --json docs/results/benchmarks_issue7/before_after_cpu.json      # one-thread CPU time instead
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("before", type=Path, help="source tree A (its dembody package is imported)")
    ap.add_argument("after", type=Path, help="source tree B")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--cpu", action="store_true",
                    help="compare one-thread CPU time (`cpu_time_compare.py --no-liggghts`) instead of wall-clock "
                         "particle-steps per second: robust while other jobs share the cores")
    ap.add_argument("--own-scripts", action="store_true",
                    help="run each tree's own benchmarks/ scripts (for trees whose engine API differs, e.g. before "
                         "and after a refactoring); the cached case states are still shared (--cache-dir)")
    ap.add_argument("--json", default=None, metavar="PATH")
    args, rest = ap.parse_known_args(argv)
    best: dict[tuple, dict] = {}
    runs = []
    for round_ in range(args.rounds):
        for label, tree in (("before", args.before), ("after", args.after)):
            with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as tmp:
                out = tmp.name
            env = dict(os.environ, PYTHONPATH=str(tree.resolve()))
            scripts = tree.resolve() / "benchmarks" if args.own_scripts else HERE
            if args.cpu:
                cmd = [sys.executable, str(scripts / "cpu_time_compare.py"), "--no-liggghts", "--repeat", "1",
                       "--json", out, *rest]
            else:
                cmd = [sys.executable, str(scripts / "run_all.py"), "--no-liggghts", "--repeat", "1", "--json", out, *rest]
            proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
            if proc.returncode != 0:
                print(proc.stdout[-3000:], proc.stderr[-3000:])
                raise SystemExit(f"run_all.py failed for {tree}")
            report = json.loads(Path(out).read_text())
            Path(out).unlink()
            if args.cpu:  # the same shape as run_all's results: one row per case at 1 thread
                report = {"results": [{"case": r["case"], "case_particles": r["particles"], "threads": 1,
                                       "particle_steps_per_s": r["dembody_particle_steps_per_cpu_s"],
                                       "cpu_s": r["dembody_cpu_s"]} for r in report["rows"]],
                          "cases": [], "machine": {"load_at_start": {"load_average": list(os.getloadavg())}}}
            runs.append({"round": round_, "tree": str(tree), "label": label, "results": report["results"],
                         "memory": {f"{c['case']}_{c['particles_at_start']}": c["memory"]["bytes_per_particle"]
                                    for c in report["cases"] if "memory" in c},
                         "load_average": report["machine"]["load_at_start"]["load_average"]})
            for r in report["results"]:
                key = (label, r["case"], r["case_particles"], r["threads"])
                if key not in best or r["particle_steps_per_s"] > best[key]["particle_steps_per_s"]:
                    best[key] = r
            print(f"round {round_ + 1} {label:<6} ({tree}): " + ", ".join(
                f"{r['case']} {r['case_particles']} {r['threads']}t {r['particle_steps_per_s'] / 1e6:.2f} M"
                for r in report["results"]), flush=True)
    rows = []
    for (label, case, n, k), r in sorted(best.items()):
        if label != "after" or ("before", case, n, k) not in best:
            continue
        a = best[("before", case, n, k)]["particle_steps_per_s"]
        b = r["particle_steps_per_s"]
        rows.append({"case": case, "particles": n, "threads": k, "before": a, "after": b, "speedup": b / a})
        print(f"  {case:<12} {n:>7,} {k} thread{'s' if k > 1 else ' '}: before {a / 1e6:.2f} M, after {b / 1e6:.2f} M "
              f"particle-steps/s, x{b / a:.2f}")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({"benchmark": "compare_trees", "before": str(args.before),
                                               "after": str(args.after), "arguments": rest, "rows": rows,
                                               "runs": runs}, indent=2) + "\n")
        print(f"results written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
