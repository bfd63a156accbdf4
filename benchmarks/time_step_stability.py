"""Is the dissertation's time step stable at high friction? dembody and LIGGGHTS 3.8 side by side.

The filled column of the reduced cylinder-lift test (`dembody.calibration.cylinder_lift`, 60 mm
cylinder, 4,301 PVC spheres 2.5-6 mm, E = 1e7 Pa, e = 0.2, EPSD2) settles for `--time` seconds from
the same random packing in both engines, for each (particle friction, rolling friction) point and
time step. Printed per run: the grains still in the domain, the largest speed / spin at the end
(dembody) or the kinetic energy (LIGGGHTS). A run that lost grains blew up. In LIGGGHTS the floor is
the primitive `zplane` and the cylinder the infinite primitive `zcylinder` (the column stays far
below the dembody cylinder's top, so the two are the same walls here).

    .venv/bin/python benchmarks/time_step_stability.py --json docs/results/calibration_stability/stability.json
"""

from __future__ import annotations

import argparse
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
import numba  # noqa: E402
import numpy as np  # noqa: E402

from dembody.calibration.common import BulkParameters  # noqa: E402
from dembody.calibration.cylinder_lift import build_cylinder_lift, config_for  # noqa: E402


def parse_points(text: str) -> list[tuple[float, float]]:
    """'0.6,0.3;0.3,0.4' -> [(0.6, 0.3), (0.3, 0.4)]."""
    out = []
    for item in text.split(";"):
        mu, mur = (float(v) for v in item.split(","))
        out.append((mu, mur))
    return out


def dembody_run(mu: float, mur: float, dt: float, duration: float) -> dict:
    """Settle the reduced column in dembody for `duration` s; grains kept, largest speed and spin."""
    sim, _ = build_cylinder_lift(BulkParameters(friction=mu, rolling_friction=mur), config_for("reduced", dt=dt))
    start = int(sim.particles.count)
    t0 = time.perf_counter()
    sim.step(int(round(duration / dt)))
    p = sim.particles
    n = p.count
    lost = int(sim.lost_count)
    return {"engine": "dembody", "grains_start": start, "grains_end": start - lost, "lost": lost,
            "max_speed": float(np.linalg.norm(p.velocity[:n], axis=1).max()),
            "max_spin": float(np.linalg.norm(p.angular_velocity[:n], axis=1).max()),
            "wall_s": time.perf_counter() - t0}


def liggghts_run(mu: float, mur: float, dt: float, duration: float, binary: str) -> dict:
    """The same settling in LIGGGHTS 3.8 on one rank; grains kept and kinetic energy over time."""
    cfg = config_for("reduced", dt=dt)
    sim, _ = build_cylinder_lift(BulkParameters(friction=mu, rolling_friction=mur), cfg)
    steel = int(sim.materials.index("steel")) + 1
    walls = [f"fix wall_floor all wall/gran {{models}} primitive type {steel} zplane 0.0",
             f"fix wall_cylinder all wall/gran {{models}} primitive type {steel} zcylinder "
             f"{0.5 * cfg.cylinder_diameter:.10g} 0.0 0.0"]
    steps = int(round(duration / dt))
    every = max(1, int(round(0.02 / dt)))
    work = Path(tempfile.mkdtemp(prefix="dembody_stability_"))
    try:
        harness.write_liggghts_data(sim, work / "column.data")
        (work / "in.column").write_text(harness.liggghts_deck(sim, "column.data", 0, steps, wall_lines=walls,
                                                              thermo_every=every))
        cmd = [shutil.which("mpirun"), "--oversubscribe", "-np", "1", binary, "-in", "in.column", "-log", "log",
               "-echo", "none"]
        if os.geteuid() == 0:
            cmd.insert(1, "--allow-run-as-root")
        t0 = time.perf_counter()
        run = subprocess.run(cmd, cwd=work, capture_output=True, text=True,
                             env=dict(os.environ, OMP_NUM_THREADS="1"))
        if run.returncode != 0:
            raise RuntimeError(run.stdout[-2000:] + run.stderr[-2000:])
        rows = harness.thermo_rows((work / "log").read_text())
    finally:
        shutil.rmtree(work, ignore_errors=True)
    start = int(sim.particles.count)
    end = int(rows[-1][1])
    return {"engine": "liggghts", "grains_start": start, "grains_end": end, "lost": start - end,
            "kinetic_energy": [[r[0] * dt, r[2]] for r in rows], "wall_s": time.perf_counter() - t0}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=parse_points, default=parse_points("0.3,0.4;0.5,0.2;0.5,0.3;0.6,0.3"),
                    help="'mu,mu_r;mu,mu_r;...' (default 0.3,0.4;0.5,0.2;0.5,0.3;0.6,0.3)")
    ap.add_argument("--dt", default="5e-5,2.5e-5", help="time steps [s], comma-separated (default 5e-5,2.5e-5)")
    ap.add_argument("--time", type=float, default=0.4, help="settling time [s] (default 0.4)")
    ap.add_argument("--no-liggghts", action="store_true")
    ap.add_argument("--json", default=None, metavar="PATH")
    args = ap.parse_args(argv)
    numba.set_num_threads(1)
    binary = None if args.no_liggghts else harness.liggghts_binary()
    dts = [float(v) for v in args.dt.split(",")]
    report = {"benchmark": "time_step_stability", "machine": harness.machine_info(), "time_s": args.time,
              "command": " ".join(sys.argv), "runs": []}
    print(f"{'mu':>4} {'mu_r':>5} {'dt [s]':>8}  {'dembody kept':>13} {'max spin':>10}  {'LIGGGHTS kept':>14}")
    for mu, mur in args.points:
        for dt in dts:
            ours = dembody_run(mu, mur, dt, args.time)
            theirs = liggghts_run(mu, mur, dt, args.time, binary) if binary else None
            report["runs"].append({"friction": mu, "rolling_friction": mur, "dt": dt, "dembody": ours,
                                   "liggghts": theirs})
            lig = f"{theirs['grains_end']:>6} / {theirs['grains_start']}" if theirs else "-"
            print(f"{mu:>4g} {mur:>5g} {dt:>8.2g}  {ours['grains_end']:>6} / {ours['grains_start']}"
                  f" {ours['max_spin']:>10.0f}  {lig:>14}", flush=True)
    harness.write_report(report, args.json, print)
    return 0


if __name__ == "__main__":
    sys.exit(main())
