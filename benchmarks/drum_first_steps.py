"""Drum loads step by step from one shared state, dembody against LIGGGHTS 3.8 (issue 7).

The window means of `drum_torque_probe.py` differ by 14 % (torque) and 30 % (vertical force), and they
cannot tell a difference in the contact law from one in the dynamics. Here both engines start from
the same drum state without contact history (LIGGGHTS cannot read ours) and the drum's force and
torque are printed at every one of the first `--steps` steps. Over a few steps the grains barely
move, so the loads depend only on the overlaps, the relative velocities and the young tangential
springs: a contact-law or contact-detection difference shows from step 1 on, a dynamical one grows
from zero. dembody runs with both friction conventions (`ContactSettings.friction_convention`).
Result: `docs/results/benchmarks_issue7/drum_first_steps.json`.

    .venv/bin/python benchmarks/drum_first_steps.py --steps 20 --json docs/results/benchmarks_issue7/drum_first_steps.json
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import harness  # noqa: E402
import mesh_cases  # noqa: E402
import numba  # noqa: E402
import numpy as np  # noqa: E402
import settled_bed as bed  # noqa: E402
from drum_torque_probe import restart_drum  # noqa: E402


def dembody_steps(drum, state: dict, steps: int, friction_convention: str) -> np.ndarray:
    """Drum loads [Fx, Fy, Fz, Tx, Ty, Tz] (N, N m) at each of `steps` steps from `state`, history cleared."""
    restart_drum(drum, state, True, friction_convention)
    drum.take_mean_body_loads()
    rows = []
    for _ in range(steps):
        drum.step(1)
        rows.append(drum.take_mean_body_loads()[0].copy())
    return np.array(rows)


def liggghts_steps(drum, state: dict, steps: int, binary: str) -> np.ndarray:
    """The same loads from LIGGGHTS 3.8 (1 rank), one thermo row per step."""
    drum.load_state_dict(state)
    with tempfile.TemporaryDirectory(prefix="dembody_drum_steps_") as work:
        harness.run_liggghts(drum, 1, steps, 0, binary, keep_dir=Path(work), mesh_loads_every=1)
        text = (Path(work) / "stdout.txt").read_text()
    rows = np.array([r for r in harness.thermo_rows(text) if len(r) > 3])
    return rows[1:, 3:9]  # row 0 is the run's start (step 0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--json", default=None, metavar="PATH")
    args = ap.parse_args(argv)
    numba.set_num_threads(1)
    ns = argparse.Namespace(cache_dir=bed.CACHE_DIR, resettle=False)
    drum, state, _ = mesh_cases.case_state("drum", 20000, 0, ns, 1, print)
    binary = harness.liggghts_binary()
    if not binary:
        raise SystemExit("LIGGGHTS not found (apt-get install liggghts)")
    ours = {conv: dembody_steps(drum, state, args.steps, conv) for conv in ("dembody", "liggghts")}
    theirs = liggghts_steps(drum, state, args.steps, binary)
    print("ratios dembody / LIGGGHTS of the drum's vertical force Fz and torque about its axis Tx,")
    print("dembody with its own friction convention and with LIGGGHTS'")
    print(f"{'step':>4} | {'Fz LIGGGHTS':>11} {'own':>6} {'LIGGGHTS':>8} | {'Tx LIGGGHTS':>11} {'own':>6} {'LIGGGHTS':>8}")
    for k in range(min(args.steps, len(theirs))):
        fz = [ours[c][k, 2] / theirs[k, 2] for c in ours]
        tx = [ours[c][k, 3] / theirs[k, 3] for c in ours]
        print(f"{k + 1:4d} | {theirs[k, 2]:11.5f} {fz[0]:6.3f} {fz[1]:8.3f} | {theirs[k, 3]:11.6f} {tx[0]:6.3f} {tx[1]:8.3f}")
    if args.json:
        out = {"machine": harness.machine_info(), "particles": int(drum.particles.count),
               "columns": ["Fx", "Fy", "Fz", "Tx", "Ty", "Tz"], "liggghts": theirs.tolist(),
               **{f"dembody_{c}_friction": v.tolist() for c, v in ours.items()}}
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
