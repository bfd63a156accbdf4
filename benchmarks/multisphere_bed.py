"""Benchmark: a settled bed of 3-sphere grains against a bed of free spheres (issue 20).

Both beds hold the same number of spheres of one size (diameter 3 mm, PVC, Hertz-Mindlin with
history, no rolling resistance, dt 2e-5 s) in an open steel box: bed A as multisphere grains of three
overlapping members on a line (centres 1.5 mm apart: 6 mm long, 3 mm thick, aspect ratio 2), bed B
as free spheres. Each bed is settled (0.25 s), then stepped for --steps steps, A and B in turns
(--repeat times; the best of each is taken, the machines are shared and noisy). Printed: ms per step,
the cost per member sphere against a free sphere (goal: within 1.3x), the split of a grain step
(the grains' own kernels: loads gathered, kicks, rotation, members placed), the memory per grain and
per sphere, and the machine.

With LIGGGHTS 3.8 on the path (Debian: `apt-get install liggghts`) the same two beds are also built,
settled and timed there, on one MPI rank: the same box, materials and contact model, dt and skin,
the grains as `particletemplate/multisphere` integrated by `fix multisphere`, the spheres by
`fix nve/sphere`, each inserted by `insert/pack` (its own random packing) and settled for the same
time, then `run --steps` --repeat times (the best taken). Printed beside dembody's: ms per step,
the cost per member sphere against a free sphere in LIGGGHTS, dembody / LIGGGHTS per bed.

    .venv/bin/python benchmarks/multisphere_bed.py [--grains 3000] [--steps 1000] [--repeat 3] [--threads 1]
    .venv/bin/python benchmarks/multisphere_bed.py --quick        # 600 grains, 300 steps
    .venv/bin/python benchmarks/multisphere_bed.py --no-liggghts  # dembody only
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
import numpy as np  # noqa: E402

from dembody.engine.simulation import Simulation  # noqa: E402
from dembody.engine.walls import WallBox  # noqa: E402
from dembody.materials import MaterialTable, preset  # noqa: E402
from dembody.particles.insertion import RegionBox  # noqa: E402
from dembody.particles.multisphere import Template  # noqa: E402

RADIUS = 1.5e-3
TRIMER = Template(np.array([[-1.5e-3, 0.0, 0.0], [0.0, 0.0, 0.0], [1.5e-3, 0.0, 0.0]]), np.full(3, RADIUS), "trimer")
DT = 2e-5


def _box(grains: int) -> tuple[float, float]:
    """(side, insertion height) [m] of a square box holding `grains` bounding spheres loosely."""
    bound = 2.0 * TRIMER.bounding_radius()
    side = max(0.04, (grains / 4.0) ** (1 / 3) * bound * 1.6)
    height = grains * bound ** 3 / 0.25 / side ** 2
    return side, height


def build(grains: int, as_grains: bool, seed: int = 1) -> Simulation:
    """Bed A (as_grains) or B: the same box, spheres packed loosely (grains at random orientations)."""
    table = MaterialTable()
    table.add(preset("pvc", rolling_friction=0.0), "pvc")
    table.add(preset("steel"), "steel")
    side, height = _box(grains)
    top = height + 0.02
    sim = Simulation(table, dt=DT, gravity=(0, 0, -9.81), domain=((0, 0, 0), (side, side, top)),
                     walls=[WallBox((0, 0, 0), (side, side, top), "steel", open_top=True)])
    region = RegionBox((0.0, 0.0, 0.0), (side, side, height))
    if as_grains:
        sim.insert_packed_clumps(region, TRIMER, "pvc", grains, seed=seed)
    else:
        sim.insert_packed(region, _fixed(2 * RADIUS), "pvc", seed=seed, count=3 * grains)
    return sim


def _fixed(d: float):
    from dembody.particles.distributions import SizeFixed
    return SizeFixed(d)


def settle(sim: Simulation, seconds: float) -> None:
    sim.step(int(round(seconds / DT)))


def timed(sim: Simulation, steps: int) -> float:
    """Seconds per step over `steps` steps."""
    t0 = time.perf_counter()
    sim.step(steps)
    return (time.perf_counter() - t0) / steps


def grain_kernel_share(sim: Simulation, steps: int) -> float:
    """Seconds per step the grains' own work takes (gather, begin, finish), timed around them."""
    c, p = sim.state.clumps, sim.particles
    s = sim.state
    t0 = time.perf_counter()
    c.member_rows(p)   # as in a step between rebuilds: the rows are known
    for _ in range(steps):
        c.gather_loads(p, sim.gravity)
        c.begin(p, 0.0, s.x_ref, s.displacement2)     # dt 0: the same work, the state unchanged
        c.finish(p, 0.0)
    return (time.perf_counter() - t0) / steps


def memory_per(sim: Simulation, grains: bool) -> dict:
    rep = harness.memory_report(sim)
    out = {"bytes_per_sphere": rep["bytes_per_particle"]}
    if grains:
        c = sim.state.clumps
        grain_bytes = sum(getattr(c, name).nbytes for name in ("ids", "mass", "inertia", "position", "quaternion",
                                                                 "velocity", "angular_momentum", "force", "torque"))
        out["grain_table_bytes_per_grain"] = grain_bytes / max(c.count, 1)
        out["bytes_per_grain"] = rep["array_bytes"] / max(c.count, 1)
    return out


def liggghts_deck(sim: Simulation, grains: int, as_grains: bool, settle_steps: int, steps: int, repeat: int) -> str:
    """A LIGGGHTS 3.8 deck of bed A (as_grains: `TRIMER` grains, fix multisphere) or B (3 x grains
    spheres, fix nve/sphere) in `sim`'s box with its materials, contact model, dt and skin: insert,
    settle `settle_steps`, then `repeat` timed runs of `steps`."""
    side, height = _box(grains)
    top = float(sim.domain[1][2])
    models = harness.liggghts_models(sim)
    mats = sim.materials.materials
    rho = mats[sim.materials.index("pvc")].density
    skin = sim.skin if sim.skin is not None else 0.4 * RADIUS
    if as_grains:
        spheres = " ".join(f"{x:.10g} {y:.10g} {z:.10g} {r:.10g}" for (x, y, z), r in zip(TRIMER.offsets, TRIMER.radii))
        template = (f"fix pts1 all particletemplate/multisphere 15485863 atom_type 1 density constant {rho:.10g} "
                    f"nspheres {TRIMER.count} ntry 1000000 spheres {spheres} type 1")
        count, integrator = grains, "fix integr all multisphere"
    else:
        template = (f"fix pts1 all particletemplate/sphere 15485863 atom_type 1 density constant {rho:.10g} "
                    f"radius constant {RADIUS:.10g}")
        count, integrator = 3 * grains, "fix integr all nve/sphere"
    lines = [
        "atom_style granular", "atom_modify map array", "boundary f f f", "newton off",
        "communicate single vel yes", "units si", "processors * * 1",
        f"region domain block 0 {side:.10g} 0 {side:.10g} 0 {top:.10g} units box",
        f"create_box {len(mats)} domain",
        "hard_particles yes" if max(m.young for m in mats) > 1e9 else "",
        f"neighbor {skin:.10g} bin", "neigh_modify delay 0",
        f"fix m1 all property/global youngsModulus peratomtype {harness.peratomtype(m.young for m in mats)}",
        f"fix m2 all property/global poissonsRatio peratomtype {harness.peratomtype(m.poisson_ratio for m in mats)}",
        f"fix m3 all property/global coefficientRestitution peratomtypepair "
        f"{harness.peratomtypepair(sim, lambda q: q.restitution)}",
        f"fix m4 all property/global coefficientFriction peratomtypepair "
        f"{harness.peratomtypepair(sim, lambda q: q.friction)}",
        f"fix m5 all property/global coefficientRollingFriction peratomtypepair "
        f"{harness.peratomtypepair(sim, lambda q: q.rolling_friction)}" if sim.contact.rolling != "none" else "",
        f"pair_style gran {models}", "pair_coeff * *", f"timestep {DT:.10g}",
        "fix grav all gravity 9.81 vector 0 0 -1",
        *harness.liggghts_walls(sim, models),
        f"region fill block 0 {side:.10g} 0 {side:.10g} 0 {top - 1e-3:.10g} units box",
        template,
        "fix pdd1 all particledistribution/discrete 32452843 1 pts1 1.0",
        f"fix ins all insert/pack seed 49979687 distributiontemplate pdd1 insert_every once overlapcheck yes "
        f"all_in yes particles_in_region {count} region fill",
        integrator,
        "thermo_style custom step atoms ke", f"thermo {max(settle_steps, 1)}", "thermo_modify lost ignore norm no",
        f"run {settle_steps}",
    ]
    lines += [f"run {steps}"] * repeat
    return "\n".join(line for line in lines if line) + "\n"


def run_liggghts_bed(binary: str, deck: str, repeat: int) -> dict:
    """Run `deck` on one rank; the best of the last `repeat` loop times per step, atoms, settling wall time."""
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory(prefix="dembody_ms_liggghts_") as work:
        Path(work, "in.bed").write_text(deck)
        t0 = time.perf_counter()
        out = subprocess.run([binary, "-in", "in.bed", "-log", "log.liggghts", "-echo", "none"], cwd=work,
                             capture_output=True, text=True, errors="replace", timeout=7200,
                             env=dict(__import__("os").environ, OMP_NUM_THREADS="1"))
        wall = time.perf_counter() - t0
        text = out.stdout + out.stderr
        loops = harness.LOOP_RE.findall(text)
        if out.returncode != 0 or len(loops) < repeat + 1:
            tail = "\n".join(text.strip().splitlines()[-20:])
            raise RuntimeError(f"LIGGGHTS failed (rc {out.returncode}):\n{tail}")
        timed_loops = loops[-repeat:]
        best = min(float(sec) / int(n) for sec, _procs, n, _atoms in timed_loops)
        return {"ms_per_step": 1e3 * best, "atoms": int(timed_loops[-1][3]), "settle_loop_s": float(loops[-repeat - 1][0]),
                "process_wall_s": wall}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grains", type=int, default=3000)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--settle", type=float, default=0.25, help="settling time [s] before timing")
    ap.add_argument("--quick", action="store_true", help="600 grains, 300 steps, 2 repeats, 0.1 s settling")
    ap.add_argument("--json", help="write the figures to this file")
    ap.add_argument("--no-liggghts", action="store_true", help="leave LIGGGHTS out")
    args = ap.parse_args()
    if args.quick:
        args.grains, args.steps, args.repeat, args.settle = 600, 300, 2, 0.1
    numba.set_num_threads(args.threads)
    machine = harness.machine_info()
    for line in harness.format_machine(machine):
        print(line)
    beds = {}
    for name, as_grains in (("grains", True), ("spheres", False)):
        t0 = time.perf_counter()
        sim = build(args.grains, as_grains)
        settle(sim, args.settle)
        beds[name] = sim
        print(f"{name:8s}: {sim.particles.count} spheres settled for {args.settle:g} s in "
              f"{time.perf_counter() - t0:.1f} s; kinetic energy {sim.diagnostics().kinetic_energy:.2e} J")
    best = {name: float("inf") for name in beds}
    for _ in range(args.repeat):
        for name, sim in beds.items():
            best[name] = min(best[name], timed(sim, args.steps))
    n = beds["spheres"].particles.count
    per_member = best["grains"] / beds["grains"].particles.count
    per_sphere = best["spheres"] / n
    share = grain_kernel_share(beds["grains"], max(args.steps // 4, 20))
    result = {
        "machine": machine, "threads": args.threads, "grains": beds["grains"].state.clumps.count,
        "spheres_in_grain_bed": beds["grains"].particles.count, "spheres_in_sphere_bed": n, "steps": args.steps,
        "ms_per_step": {k: 1e3 * v for k, v in best.items()},
        "cost_per_member_over_free_sphere": per_member / per_sphere,
        "grain_kernels_ms_per_step": 1e3 * share,
        "grain_pairs_per_sphere": len(beds["grains"].state.partners) / beds["grains"].particles.count,
        "sphere_pairs_per_sphere": len(beds["spheres"].state.partners) / n,
        "memory": {k: memory_per(sim, k == "grains") for k, sim in beds.items()},
    }
    print(f"step    : grains {result['ms_per_step']['grains']:.2f} ms, spheres {result['ms_per_step']['spheres']:.2f} ms "
          f"({args.threads} thread(s), best of {args.repeat} x {args.steps} steps)")
    print(f"ratio   : cost per member sphere / free sphere = {result['cost_per_member_over_free_sphere']:.2f} "
          "(goal <= 1.3)")
    print(f"grains  : their own kernels {result['grain_kernels_ms_per_step']:.2f} ms per step; neighbour pairs per "
          f"sphere {result['grain_pairs_per_sphere']:.2f} (spheres {result['sphere_pairs_per_sphere']:.2f})")
    mem = result["memory"]
    print(f"memory  : {mem['grains']['bytes_per_grain']:.0f} B per grain in all ({mem['grains']['grain_table_bytes_per_grain']:.0f} B "
          f"of it the grain table), {mem['spheres']['bytes_per_sphere']:.0f} B per free sphere")
    binary = None if args.no_liggghts else harness.liggghts_binary()
    if binary is None:
        print("liggghts: not run (" + ("--no-liggghts" if args.no_liggghts else "no `liggghts` on the path") + ")")
    else:
        settle_steps = int(round(args.settle / DT))
        lig = {}
        for name, as_grains in (("grains", True), ("spheres", False)):
            lig[name] = run_liggghts_bed(binary, liggghts_deck(beds[name], args.grains, as_grains, settle_steps,
                                                               args.steps, args.repeat), args.repeat)
            print(f"liggghts: {name:8s} {lig[name]['atoms']} spheres, {lig[name]['ms_per_step']:.2f} ms per step "
                  f"(settled {settle_steps} steps in {lig[name]['settle_loop_s']:.0f} s)")
        lig_ratio = (lig["grains"]["ms_per_step"] / lig["grains"]["atoms"]) / (lig["spheres"]["ms_per_step"]
                                                                                / lig["spheres"]["atoms"])
        result["liggghts"] = {"version": harness.liggghts_versions(binary)["liggghts"], "ranks": 1, "beds": lig,
                              "cost_per_member_over_free_sphere": lig_ratio,
                              "dembody_over_liggghts_per_sphere_step": {
                                  name: (result["ms_per_step"][name] / beds[name].particles.count)
                                  / (lig[name]["ms_per_step"] / lig[name]["atoms"]) for name in lig}}
        d = result["liggghts"]["dembody_over_liggghts_per_sphere_step"]
        print(f"liggghts: cost per member sphere / free sphere = {lig_ratio:.2f}; dembody / LIGGGHTS per sphere-step: "
              f"grains {d['grains']:.2f}, spheres {d['spheres']:.2f} (dembody {args.threads} thread(s), LIGGGHTS 1 rank)")
    result["others_busy_cores"] = harness.others_busy_cores()
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
