"""Coupling overhead of the machine side: microseconds per coupling step for the built-in pendulum,
the co-simulation FMU and the model-exchange FMU, each exchanging loads and body states every step
(apply_loads -> step -> body_states), as the DEM coupling loop will (docs/theory.md, section Coupling).

For reference it also times FMPy's high-level API (setReal / doStep / getReal per step) and a bare
ctypes loop on the same co-simulation FMU, i.e. the floor of any Python driver.

    .venv/bin/python benchmarks/coupling_overhead.py [--steps N] [--dt DT] [--json]

The step count is small by default (a few seconds in all): this machine is shared. Each variant's
integrator takes one RK4 sub-step per coupling step (step size = dt), so the physics cost is equal.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import tempfile
import time
from ctypes import POINTER, c_double, c_int, c_size_t, c_uint, c_void_p
from pathlib import Path

import numpy as np

from dembody.fmi import MachineFmu, build_fmus
from dembody.mbs import BodyLoad, MachinePendulum
from dembody.mbs.integrators import IntegratorRK4

MAP = {"bodies": {"bob": {
    "inputs": {"force_x": "force_x", "force_y": "force_y", "torque_z": "torque_z"},
    "outputs": {"position_x": "x", "position_y": "y", "angle_z": "phi", "velocity_x": "vx", "velocity_y": "vy",
                "angular_velocity_z": "omega"}}}}


def time_machine(machine, steps: int, dt: float, repeats: int) -> list[float]:
    """us per step of apply_loads + step(t0 + n dt, dt) + body_states, best of `repeats` runs."""
    loads = {"bob": BodyLoad(force=[1.0, -2.0, 0.0], torque=[0.0, 0.0, 0.1])}
    out = []
    for _ in range(repeats):
        machine.initialize(0.0)
        t0 = time.perf_counter()
        for n in range(steps):
            machine.apply_loads(loads)
            machine.step(n * dt, dt)
            states = machine.body_states()
        out.append((time.perf_counter() - t0) / steps * 1e6)
        assert np.isfinite(states["bob"].position).all()
    machine.terminate()
    return out


INPUTS = ("force_x", "force_y", "torque_z")  # the FMU's load inputs, set each step
OUTPUTS = ("x", "y", "phi", "vx", "vy", "omega")  # its body-state outputs, read each step


def initialized_slaves(path: Path, dt: float, repeats: int):
    """`repeats` times (a fresh FMPy FMU2Slave of the FMU at `path`, initialized with the communication
    step `dt` [s]; variable name -> value reference); each instance is terminated and freed once the
    caller asks for the next."""
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    md = fmpy.read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = fmpy.extract(str(path))
    for _ in range(repeats):
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier)
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.setReal([vr["cs_step"]], [dt])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        yield fmu, vr
        fmu.terminate()
        fmu.freeInstance()


def time_fmpy_high_level(path: Path, steps: int, dt: float, repeats: int) -> list[float]:
    """FMPy's FMU2Slave.setReal / doStep / getReal each step (lists in, lists out) [us per step]."""
    out = []
    for fmu, vr in initialized_slaves(path, dt, repeats):
        vin, vout = [vr[n] for n in INPUTS], [vr[n] for n in OUTPUTS]
        t0 = time.perf_counter()
        for n in range(steps):
            fmu.setReal(vin, [1.0, -2.0, 0.1])
            fmu.doStep(n * dt, dt)
            fmu.getReal(vout)
        out.append((time.perf_counter() - t0) / steps * 1e6)
    return out


def time_bare_ctypes(path: Path, steps: int, dt: float, repeats: int) -> list[float]:
    """The same three calls through ctypes functions with argtypes and preallocated arrays, no wrapper
    [us per step]."""
    out = []
    for fmu, vr in initialized_slaves(path, dt, repeats):
        dll = fmu.dll
        set_real, get_real, do_step = dll["fmi2SetReal"], dll["fmi2GetReal"], dll["fmi2DoStep"]
        for f in (set_real, get_real):
            f.argtypes = [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double)]
            f.restype = c_int
        do_step.argtypes = [c_void_p, c_double, c_double, c_int]
        do_step.restype = c_int
        comp = c_void_p(fmu.component)
        vin = (c_uint * 3)(*[vr[n] for n in INPUTS])
        vout = (c_uint * 6)(*[vr[n] for n in OUTPUTS])
        xin, xout = (c_double * 3)(1.0, -2.0, 0.1), (c_double * 6)()
        t0 = time.perf_counter()
        for n in range(steps):
            set_real(comp, vin, 3, xin)
            do_step(comp, n * dt, dt, 1)
            get_real(comp, vout, 6, xout)
        out.append((time.perf_counter() - t0) / steps * 1e6)
    return out


def numba_threads() -> int:
    import numba

    return numba.get_num_threads()


def dem_step_us(count: int, repeats: int) -> float:
    """Best time [us] of one DEM step of the settled PVC bed of `count` spheres (settled_bed.py's
    cached state; settled first if not cached)."""
    import settled_bed

    sim, _, _ = settled_bed.settled_bed(count, settled_bed.CACHE_DIR, False, numba_threads(), lambda *_: None)
    sim.step(20)
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        sim.step(50)
        best = min(best, (time.perf_counter() - t0) / 50 * 1e6)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=20000, help="coupling steps per run (default 20000)")
    ap.add_argument("--dt", type=float, default=5e-5, help="coupling step [s] (default 5e-5, the thesis' DEM step)")
    ap.add_argument("--repeats", type=int, default=3, help="runs per variant; the best is reported")
    ap.add_argument("--json", action="store_true", help="print JSON instead of text")
    ap.add_argument("--bed", type=int, default=20000,
                    help="particles of the settled bed whose DEM step is the yardstick (0: skip; cached by settled_bed.py)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmu = build_fmus(tmp, ["pendulum"])["pendulum"]
        variants = {
            "builtin MachinePendulum (RK4)": lambda: time_machine(
                MachinePendulum(integrator=IntegratorRK4(step=a.dt)), a.steps, a.dt, a.repeats),
            "MachineFmu co-simulation": lambda: time_machine(
                MachineFmu(fmu, MAP, "co-simulation", {"cs_step": a.dt}), a.steps, a.dt, a.repeats),
            "MachineFmu model exchange (our RK4)": lambda: time_machine(
                MachineFmu(fmu, MAP, "model-exchange", integrator=IntegratorRK4(step=a.dt)), a.steps, a.dt, a.repeats),
            "reference: FMPy setReal/doStep/getReal": lambda: time_fmpy_high_level(fmu, a.steps, a.dt, a.repeats),
            "reference: bare ctypes set/doStep/get": lambda: time_bare_ctypes(fmu, a.steps, a.dt, a.repeats),
        }
        results = {}
        for name, fn in variants.items():
            runs = fn()
            results[name] = {"us_per_step_best": min(runs), "us_per_step_median": statistics.median(runs)}
    dem_step = dem_step_us(a.bed, a.repeats) if a.bed else None
    info = {"steps": a.steps, "dt": a.dt, "repeats": a.repeats, "python": platform.python_version(),
            "machine": platform.processor() or platform.machine(), "results": results,
            "dem_step_us": dem_step, "bed_particles": a.bed}
    if a.json:
        print(json.dumps(info, indent=2))
        return
    print(f"coupling overhead, {a.steps} steps of dt = {a.dt:g} s, best of {a.repeats} (us per step: "
          "loads in, step, states out)")
    for name, r in results.items():
        share = f"   = {100 * r['us_per_step_best'] / dem_step:.3f} % of the DEM step" if dem_step else ""
        print(f"  {name:<42} {r['us_per_step_best']:8.2f} us   (median {r['us_per_step_median']:.2f}){share}")
    if dem_step:
        print(f"  DEM step of the settled bed of {a.bed:,} spheres ({numba_threads()} threads): {dem_step:.0f} us")


if __name__ == "__main__":
    main()
