"""Physics checks against LIGGGHTS 3.8 (issue 7): the packing fraction of the settled bed and the
torque on the drum turning in the bed.

Packing fraction:
The unsettled bed of `settled_bed.py` (same builder, seed and insertion fraction: PVC spheres 2.5-6 mm
in an open steel box, Hertz-Mindlin + tangential history + EPSD2, dt 5e-5 s) settles for the same
simulated time in both engines: the free-fall time of the top of the packing plus `--extra` seconds.
LIGGGHTS gets the initial state as a data file and the deck of `harness.liggghts_deck` and dumps the
final positions; both final states are measured by `dembody.studies.settled_bed.measure_bed`
(point sampling in the interior, away from walls and surface by 4 largest radii) with the same
samples, and the bed heights (99th percentile of the sphere tops) are compared.

Drum torque (`--drum-steps` > 0): the drum case of `run_all.py` (`mesh_cases.py`, 20,000 spheres)
continues in both engines for `--drum-warmup` steps (LIGGGHTS builds its contact history from zero
there), then the force and torque on the drum about its axis are averaged over `--drum-steps` steps
(LIGGGHTS: every 10th step from `fix mesh/surface/stress`; dembody: every step).
`--friction-convention liggghts` runs dembody with LIGGGHTS' way of applying the Coulomb and rolling
limits (`ContactSettings.friction_convention`).

    .venv/bin/python benchmarks/physics_compare.py --particles 20000 --json docs/results/benchmarks_issue7/physics.json
    .venv/bin/python benchmarks/physics_compare.py --particles 20000 --drum-steps 0 --friction-convention liggghts \
        --json docs/results/benchmarks_issue7/physics_liggghts_friction.json
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import harness  # noqa: E402
import mesh_cases  # noqa: E402
import numba  # noqa: E402
import numpy as np  # noqa: E402
import settled_bed as bed  # noqa: E402

from dembody.engine.model import ContactSettings  # noqa: E402
from dembody.studies.settled_bed import measure_bed, settle  # noqa: E402


def read_dump(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(positions [m], radii [m]) of the last snapshot of a LIGGGHTS custom dump (id x y z radius)."""
    lines = path.read_text().splitlines()
    start = max(i for i, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    data = np.array([[float(v) for v in line.split()] for line in lines[start + 1:] if line.strip()])
    data = data[np.argsort(data[:, 0])]
    return data[:, 1:4], data[:, 4]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--particles", type=int, default=20000)
    ap.add_argument("--extra", type=float, default=0.25, help="s of settling after the free-fall time (default 0.25)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--ranks", type=int, default=2)
    ap.add_argument("--drum-steps", type=int, default=4000, help="steps averaged for the drum torque (0: skip)")
    ap.add_argument("--drum-warmup", type=int, default=1000)
    ap.add_argument("--drum-particles", type=int, default=20000)
    ap.add_argument("--friction-convention", default="dembody", choices=("dembody", "liggghts"),
                    help="dembody's friction convention (ContactSettings.friction_convention)")
    ap.add_argument("--json", default=None, metavar="PATH")
    args = ap.parse_args(argv)
    binary = harness.liggghts_binary()
    if not binary:
        raise SystemExit("LIGGGHTS is not installed (Debian package liggghts)")
    sim = bed.build_bed(args.particles)
    sim.set_contact(ContactSettings(**{**sim.contact.model_dump(), "friction_convention": args.friction_convention}))
    p = sim.particles
    top = float(np.max(p.position[:, 2] + p.radius))
    duration = math.sqrt(2.0 * top / float(np.linalg.norm(sim.gravity))) + args.extra
    steps = int(math.ceil(duration / sim.dt))
    out = {"benchmark": "physics_compare", "friction_convention": args.friction_convention, "particles": p.count, "steps": steps, "simulated_s": steps * sim.dt,
           "machine": harness.machine_info()}
    work = Path(tempfile.mkdtemp(prefix="dembody_packing_"))
    try:
        harness.write_liggghts_data(sim, work / "bed.data")
        deck = harness.liggghts_deck(sim, "bed.data", 0, steps)
        deck = deck.replace(f"run {steps}", f"dump final all custom {steps} final.dump id x y z radius\nrun {steps}")
        (work / "in.settle").write_text(deck)
        cmd = [shutil.which("mpirun"), "--oversubscribe", "-np", str(args.ranks), binary, "-in", "in.settle",
               "-log", "log.liggghts", "-echo", "none"]
        if os.geteuid() == 0:
            cmd.insert(1, "--allow-run-as-root")
        env = dict(os.environ, OMP_NUM_THREADS="1", OMPI_MCA_btl_vader_single_copy_mechanism="none")
        t0 = time.perf_counter()
        run = subprocess.run(cmd, cwd=work, capture_output=True, text=True, env=env)
        if run.returncode != 0:
            raise SystemExit(run.stdout[-3000:] + run.stderr[-3000:])
        out["liggghts_wall_s"] = time.perf_counter() - t0
        x_l, r_l = read_dump(work / "final.dump")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    numba.set_num_threads(args.threads)
    t0 = time.perf_counter()
    settle(sim, steps * sim.dt)
    out["dembody_wall_s"] = time.perf_counter() - t0
    ours = measure_bed(sim)
    theirs_sim = bed.build_bed(args.particles)  # the same box; the LIGGGHTS positions inserted at rest
    theirs_sim.particles.count = 0
    theirs_sim.insert_spheres(x_l, 2.0 * r_l, "pvc", np.zeros_like(x_l))
    theirs = measure_bed(theirs_sim, wall_margin=4.0 * float(p.radius.max()))
    out["dembody"] = {"packing_fraction": ours.packing_fraction, "bed_height": ours.bed_height,
                      "particles": sim.particles.count}
    out["liggghts"] = {"packing_fraction": theirs.packing_fraction, "bed_height": theirs.bed_height,
                       "particles": int(len(r_l))}
    out["difference"] = {"packing_fraction_relative": ours.packing_fraction / theirs.packing_fraction - 1.0,
                         "bed_height_relative": ours.bed_height / theirs.bed_height - 1.0}
    print(f"{p.count:,} spheres settled {steps} steps ({steps * sim.dt:.3f} s): packing fraction dembody "
          f"{ours.packing_fraction:.4f}, LIGGGHTS {theirs.packing_fraction:.4f} "
          f"({100 * out['difference']['packing_fraction_relative']:+.2f} %); bed height dembody "
          f"{ours.bed_height * 1e3:.2f} mm, LIGGGHTS {theirs.bed_height * 1e3:.2f} mm "
          f"({100 * out['difference']['bed_height_relative']:+.2f} %)")
    if args.drum_steps > 0:
        ns = argparse.Namespace(cache_dir=bed.CACHE_DIR, resettle=False)
        drum, state, _ = mesh_cases.case_state("drum", args.drum_particles, 0, ns, args.threads, print)
        drum.set_contact(ContactSettings(**{**drum.contact.model_dump(), "friction_convention": args.friction_convention}))
        lig = harness.run_liggghts(drum, args.ranks, args.drum_steps, args.drum_warmup, binary, mesh_loads_every=10)
        drum.load_state_dict(state)
        drum.step(args.drum_warmup)
        drum.take_mean_body_loads()
        drum.step(args.drum_steps)
        ours_loads = drum.take_mean_body_loads()[0]
        theirs_loads = np.asarray(lig["mesh_loads"][0])
        out["drum"] = {"particles": drum.particles.count, "warmup_steps": args.drum_warmup, "steps": args.drum_steps,
                       "dembody_loads": ours_loads.tolist(), "liggghts_loads": theirs_loads.tolist(),
                       "liggghts_samples": lig.get("mesh_loads_samples"),
                       "torque_axis_relative": float(ours_loads[3] / theirs_loads[3] - 1.0)}
        print(f"drum ({drum.particles.count:,} spheres), mean over {args.drum_steps} steps after {args.drum_warmup}: "
              f"torque about the axis dembody {ours_loads[3]:.5f} N m, LIGGGHTS {theirs_loads[3]:.5f} N m "
              f"({100 * out['drum']['torque_axis_relative']:+.1f} %); vertical force dembody {ours_loads[2]:.4f} N, "
              f"LIGGGHTS {theirs_loads[2]:.4f} N")
    harness.write_report(out, args.json, print)
    return 0


if __name__ == "__main__":
    sys.exit(main())
