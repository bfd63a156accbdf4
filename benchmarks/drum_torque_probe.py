"""Drum torque against LIGGGHTS 3.8: which suspects explain the difference? (issue 7)

The drum case of `mesh_cases.py` (20,000-sphere bed, 17,389 spheres left around the drum) runs
1,000 steps, then the mean force and torque on the drum are taken over 3 windows of 4,000 steps
(0.2 s each), in LIGGGHTS (1 rank; 4,000 and 12,000 steps) and in dembody (1 thread) with the state as
it is, with all contact history cleared at the start (LIGGGHTS starts without history), and with the
positions jittered by 0.1 um (the chaotic spread of a window mean), and with LIGGGHTS' friction
convention (`ContactSettings(friction_convention='liggghts')`). Result:
`docs/results/benchmarks_issue7/drum_torque_probe.json` (read in docs/performance.md); `--variants`
runs a subset, `--no-liggghts` skips the LIGGGHTS runs.

    .venv/bin/python benchmarks/drum_torque_probe.py --json docs/results/benchmarks_issue7/drum_torque_probe_raw.json
    .venv/bin/python benchmarks/drum_torque_probe.py --no-liggghts --variants liggghts_friction \
        --json docs/results/benchmarks_issue7/drum_torque_probe_friction.json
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
import mesh_cases  # noqa: E402
import numba  # noqa: E402
import numpy as np  # noqa: E402
import settled_bed as bed  # noqa: E402

from dembody.engine.model import ContactSettings  # noqa: E402

WARMUP, WINDOW, WINDOWS = 1000, 4000, 3


# label: (clear the history, position jitter [m], friction convention)
VARIANTS = {"with_history": (False, 0.0, "dembody"), "zero_history": (True, 0.0, "dembody"),
            "jitter_1e-7m": (False, 1e-7, "dembody"), "liggghts_friction": (False, 0.0, "liggghts")}


def restart_drum(drum, state: dict, clear_history: bool, friction_convention: str) -> None:
    """Load `state` into `drum` with the given friction convention, optionally without any contact
    history (LIGGGHTS starts without it)."""
    drum.load_state_dict(state)
    drum.set_contact(ContactSettings(**{**drum.contact.model_dump(), "friction_convention": friction_convention}))
    if clear_history:
        drum.state.pair_hist[:] = 0.0
        drum.state.wall_hist[:] = 0.0
        drum.state.mesh_slots.history[:] = 0.0


def dembody_windows(drum, state: dict, clear_history: bool, jitter: float,
                    friction_convention: str = "dembody") -> list[list[float]]:
    """Mean drum loads [Fx, Fy, Fz, Tx, Ty, Tz] (N, N m) of each window, from `state`."""
    restart_drum(drum, state, clear_history, friction_convention)
    if jitter:
        p = drum.particles
        p.position[: p.count] += np.random.default_rng(1).normal(0.0, jitter, (p.count, 3))
    drum.step(WARMUP)
    drum.take_mean_body_loads()
    out = []
    for _ in range(WINDOWS):
        drum.step(WINDOW)
        out.append(drum.take_mean_body_loads()[0].tolist())
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", default=None, metavar="PATH")
    ap.add_argument("--variants", default=",".join(VARIANTS), help=f"comma-separated subset of {', '.join(VARIANTS)}")
    ap.add_argument("--no-liggghts", action="store_true", help="skip the LIGGGHTS runs")
    args = ap.parse_args(argv)
    variants = args.variants.split(",")
    unknown = sorted(set(variants) - set(VARIANTS))
    if unknown:
        raise SystemExit(f"--variants: {', '.join(unknown)} unknown; allowed: {', '.join(VARIANTS)}")
    numba.set_num_threads(1)
    ns = argparse.Namespace(cache_dir=bed.CACHE_DIR, resettle=False)
    drum, state, _ = mesh_cases.case_state("drum", 20000, 0, ns, 1, print)
    binary = None if args.no_liggghts else harness.liggghts_binary()
    out = {"machine": harness.machine_info(), "particles": int(drum.particles.count)}
    if binary:
        for steps in (WINDOW, WINDOWS * WINDOW):
            t0 = time.perf_counter()
            lig = harness.run_liggghts(drum, 1, steps, WARMUP, binary, mesh_loads_every=10)
            out[f"liggghts_{steps}"] = lig["mesh_loads"][0]
            print(f"LIGGGHTS, {steps} steps: {np.round(lig['mesh_loads'][0], 5)} ({time.perf_counter() - t0:.0f} s)")
    for label in variants:
        clear, jitter, friction = VARIANTS[label]
        t0 = time.perf_counter()
        windows = dembody_windows(drum, state, clear, jitter, friction)
        out[label] = windows
        print(f"dembody {label}: first window {np.round(windows[0], 5)}, all {np.round(np.mean(windows, axis=0), 5)} "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
