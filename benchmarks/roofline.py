"""Roofline estimate of the particle step (issue 7): bytes and flops per contact and per particle-step
of the kernels against the machine's measured bandwidths (STREAM triad, `stream_triad.py`).

The byte model counts the compulsory traffic of one step of the settled bed without meshes (each
array element the kernels read or write, once; partner rows re-read from cache are not counted):

  per particle  x, v, w, force, torque read (120 B), force, torque, x, v, w written (120 B), radius,
                mass, inertia, material (28 B), x_ref and displacement (32 B), per-particle
                diagnostics (contacts, largest overlap: 32 B), wall flags (1 B per wall)
  per listed pair  partner index (4 B), contact flag read + written (2 B), reverse slot (4 B),
                flag read again by the gathering (1 B)
  per contact   history read and written (96 B); for a pair across pair blocks also its load,
                written and read back by the gathering (96 B; a partner in the owner's block gets
                its share added to its force and torque rows, counted per particle)

The flop model counts the operations of the code (a square root or a division as one):
  per contact 236 (geometry 61, contact law 146 for Hertz-Mindlin + EPSD2 while sticking, torques and
  sums 29; 5 square roots, 5 divisions), per listed pair out of contact 10, per particle 70 (plane
  walls 6 each, integration 40).

    .venv/bin/python benchmarks/roofline.py --particles 20000,100000 --json docs/results/benchmarks_issue7/roofline.json
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import harness  # noqa: E402
import settled_bed as bed  # noqa: E402
import stream_triad  # noqa: E402

BYTES_PER_PARTICLE = 120 + 120 + 28 + 32 + 32  # + 1 per wall
BYTES_PER_PAIR = 4 + 2 + 4 + 1
BYTES_PER_CONTACT = 96
BYTES_PER_CROSS_CONTACT = 96  # pairs across pair blocks: the partner's load row
FLOPS_PER_CONTACT = 236
FLOPS_PER_PAIR_OUT = 10
FLOPS_PER_PARTICLE = 40  # + 6 per plane wall
FLOPS_PER_WALL = 6


def step_model(sim) -> dict:
    """Counts of the current state and the bytes and flops of one step (one step is run first: a
    restored state flags every listed pair until its first load evaluation)."""
    sim.step(1)
    n = sim.particles.count
    pairs = len(sim.state.partners)
    active = sim.state.pair_active.astype(bool)
    contacts = int(active.sum())
    cross = int(np.sum(sim.state.rev_slot[active] >= 0))
    walls = sim.walls.count
    b = (n * (BYTES_PER_PARTICLE + walls) + pairs * BYTES_PER_PAIR + contacts * BYTES_PER_CONTACT
         + cross * BYTES_PER_CROSS_CONTACT)
    f = (n * (FLOPS_PER_PARTICLE + FLOPS_PER_WALL * walls) + contacts * FLOPS_PER_CONTACT
         + (pairs - contacts) * FLOPS_PER_PAIR_OUT)
    return {"particles": n, "listed_pairs": pairs, "contacts": contacts, "contacts_across_blocks": cross,
            "walls": walls,
            "bytes_per_step": b, "flops_per_step": f, "bytes_per_particle_step": b / n,
            "flops_per_particle_step": f / n, "flops_per_byte": f / b,
            "bytes_per_contact": BYTES_PER_CONTACT + 2 * BYTES_PER_PAIR + BYTES_PER_CROSS_CONTACT * cross / max(contacts, 1),
            "flops_per_contact": FLOPS_PER_CONTACT}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--particles", type=bed.parse_list, default=[20000, 100000])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=bed.parse_list, default=[1, 2])
    ap.add_argument("--json", default=None, metavar="PATH")
    args = ap.parse_args(argv)
    machine = harness.machine_info()
    for line in harness.format_machine(machine):
        print(line)
    bw = {}
    for k in args.threads:
        bw[k] = {"dram": stream_triad.measure(256 * 2 ** 17, k, 5),      # 256 MiB arrays
                 "l3": stream_triad.measure(16 * 2 ** 17, k, 10, 10),    # 16 MiB arrays (48 MiB)
                 "l2": stream_triad.measure(2 ** 16, k, 10, 200)}        # 512 KiB arrays
        print(f"triad {k} thread(s): DRAM {bw[k]['dram'] / 1e9:.1f} GB/s, L3-sized {bw[k]['l3'] / 1e9:.1f} GB/s, "
              f"L2-sized {bw[k]['l2'] / 1e9:.1f} GB/s")
    out = {"benchmark": "roofline", "machine": machine, "triad_bytes_per_s": bw, "cases": []}
    for count in args.particles:
        sim, state, _ = bed.settled_bed(count, bed.CACHE_DIR, False, max(args.threads), print)
        model = step_model(sim)
        mem = harness.memory_report(sim)
        case = {"particles": count, "model": model, "working_set_bytes": mem["array_bytes"], "timings": {}}
        print(f"{count:,} spheres: {model['contacts'] / count:.2f} contacts and {model['listed_pairs'] / count:.2f} "
              f"listed pairs per particle; {model['bytes_per_particle_step']:.0f} B and "
              f"{model['flops_per_particle_step']:.0f} flops per particle-step ({model['flops_per_byte']:.2f} flop/B); "
              f"working set {mem['array_bytes'] / 2 ** 20:.0f} MiB")
        for k in args.threads:
            r = harness.time_dembody(sim, state, k, args.steps, 20, args.repeat)
            step_s = r["seconds"] / r["steps"]
            achieved_bw = model["bytes_per_step"] / step_s
            achieved_f = model["flops_per_step"] / step_s
            level = "l3" if mem["array_bytes"] > 4 * 2 ** 20 else "l2"
            case["timings"][k] = {"step_s": step_s, "particle_steps_per_s": r["particle_steps_per_s"],
                                  "bytes_per_s": achieved_bw, "flops_per_s": achieved_f,
                                  "fraction_of_dram_triad": achieved_bw / bw[k]["dram"],
                                  "fraction_of_cache_triad": achieved_bw / bw[k][level], "cache_level": level,
                                  "bandwidth_bound_particle_steps_per_s":
                                      bw[k]["dram"] / model["bytes_per_particle_step"],
                                  "others_busy_cores": r["others_busy_cores"]}
            t = case["timings"][k]
            print(f"  {k} thread(s): {step_s * 1e3:.2f} ms/step, {r['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s; "
                  f"{achieved_bw / 1e9:.2f} GB/s = {100 * t['fraction_of_dram_triad']:.0f} % of the DRAM triad, "
                  f"{100 * t['fraction_of_cache_triad']:.0f} % of the {level.upper()}-sized triad; "
                  f"{achieved_f / 1e9:.2f} GFlop/s; DRAM bound {t['bandwidth_bound_particle_steps_per_s'] / 1e6:.1f} M/s "
                  f"(others busy on {r['others_busy_cores'] or 0:.1f} cores)")
        out["cases"].append(case)
        del sim, state
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(out, indent=2, default=float) + "\n")
        print(f"results written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
