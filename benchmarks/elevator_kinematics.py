"""Benchmark: 89 buckets of `MachineBucketBelt` over one full revolution at 4.22 m/s, dt = 5e-5 s.

Coupling steps of the machine model only (no particles): every step is `step(t, dt)` followed by
`body_states()`, as a DEM coupling loop would call it. Prints the wall time, steps per second and
the machine. Usage: .venv/bin/python benchmarks/elevator_kinematics.py [--speed V] [--dt DT] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

from dembody.elevator.bucket_belt import BucketBeltParams, MachineBucketBelt


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def run(speed: float = 4.22, dt: float = 5e-5) -> dict:
    model = MachineBucketBelt(BucketBeltParams(belt_speed_m_per_s=speed))
    period = model.trajectory.length / speed
    steps = int(round(period / dt))
    t = 0.0
    start = time.perf_counter()
    for i in range(steps):
        model.step(t, dt)
        model.body_states()
        t = (i + 1) * dt
    wall = time.perf_counter() - start
    return {"buckets": model.n, "belt_speed_m_per_s": speed, "dt_s": dt, "steps": steps,
            "substep_max_s": model.h_max, "simulated_time_s": steps * dt, "wall_time_s": wall,
            "steps_per_s": steps / wall, "bucket_steps_per_s": steps * model.n / wall,
            "max_abs_deviation_deg": model.signals()["max_abs_deviation_angle_rad"] * 57.29577951308232,
            "cpu": cpu_model(), "cores": os.cpu_count(), "python": platform.python_version()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, default=4.22)
    ap.add_argument("--dt", type=float, default=5e-5)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    r = run(a.speed, a.dt)
    if a.json:
        print(json.dumps(r, indent=2))
        return
    print(f"{r['buckets']} buckets, one revolution at {r['belt_speed_m_per_s']} m/s "
          f"({r['simulated_time_s']:.4f} s simulated), dt = {r['dt_s']:g} s: {r['steps']} steps")
    print(f"wall time {r['wall_time_s']:.2f} s = {1e6 * r['wall_time_s'] / r['steps']:.1f} us/step "
          f"({r['steps_per_s']:.0f} steps/s, {r['bucket_steps_per_s']:.3g} bucket-steps/s, "
          f"{r['wall_time_s'] / r['simulated_time_s']:.2f} x real time)")
    print(f"machine: {r['cpu']}, {r['cores']} cores, Python {r['python']} (single-threaded numpy)")


if __name__ == "__main__":
    main()
