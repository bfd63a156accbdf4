"""Validation of the coarse-graining law (`dembody.particles.coarse_grain`, docs/coarse_graining.md):
the cylinder-lift test and the slot discharge of the draw-down rig at grain scale factors 1, 1.5
and 2 side by side, in ONE geometry large enough for the coarsest grains, so that a case run at a
factor can state what that factor costs in accuracy.

Per factor F the real grains' diameters are multiplied by F and the time step by F; the geometry,
the bulk mass (the same settled fill), the materials and every other setting are kept. Measured per
factor: particle counts, the time step and the engine's own check of it, the cylinder-lift heap
angle [deg], the discharge mass flow [kg/s] (and the draw-down's angles), the wall time, and the
differences against factor 1. The physics is that of `cylinder_lift.run_cylinder_lift` and
`drawdown.run_drawdown`; this module only sets their configurations.

Modes: "full" (the stored validation, docs/results/coarse_grain/: 120 mm cylinder filled to
0.7 diameters, a 120 x 75 mm box filled to 100 mm over a 50 mm slot, real grains uniform
2.5-6 mm, dt 2.5e-5 s at factor 1) and "quick" (seconds per factor: 3.5-4.5 mm grains, smallest
geometry the factor-2 grains allow, fast lift; for tests, not for accuracy statements).
"""

from __future__ import annotations

import math
import time as _time
import warnings
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Callable

import numpy as np

from dembody.calibration.common import DT_HALVINGS, BulkParameters
from dembody.calibration.cylinder_lift import (
    CylinderLiftConfig,
    CylinderLiftResult,
    cylinder_lift_case,
    run_cylinder_lift,
)
from dembody.calibration.drawdown import DrawdownConfig, DrawdownResult, drawdown_case, run_drawdown
from dembody.particles.coarse_grain import CoarseGrain
from dembody.studies.result import StudyResult

# The calibration's run-to-run scatter (docs/calibration.md): a factor whose angle moves by more
# than this from factor 1 costs more accuracy than the calibration itself has.
CYLINDER_SCATTER_DEG = 2.0
DRAWDOWN_SCATTER_DEG = 1.5
# Beverloo's empty-annulus coefficient k (W ~ (a - k d)^1.5 (L - k d) for a slot a x L): 1.5 is the
# usual value for spheres; BEVERLOO_K_RANGE brackets the values reported in the literature.
BEVERLOO_K = 1.5
BEVERLOO_K_RANGE = (1.0, 2.0)
# The discharge counts as finished when the upper box lost less than this fraction of the drained
# mass over the last DISCHARGE_TAIL_S seconds of the run.
DISCHARGE_TAIL_S = 0.3
DISCHARGE_TAIL_FRACTION = 0.005


@dataclass(frozen=True)
class CoarseGrainValidationConfig:
    """The two tests at factor 1 (real grains, their diameters [m] and dt [s] in each config);
    per factor F `at_factor` scales the diameters and dt by F and keeps everything else."""

    cylinder: CylinderLiftConfig
    drawdown: DrawdownConfig

    def at_factor(self, factor: float) -> tuple[CylinderLiftConfig, DrawdownConfig]:
        """(cylinder, draw-down) configs for grains F times larger; a geometry too small for them
        is refused by the configs' own checks (ValueError naming the field and the factor)."""
        cg = CoarseGrain(factor)
        out = []
        for name, cfg in (("cylinder", self.cylinder), ("drawdown", self.drawdown)):
            try:
                out.append(replace(cfg, min_diameter=cg.diameter(cfg.min_diameter),
                                   max_diameter=cg.diameter(cfg.max_diameter), dt=cg.time_step(cfg.dt)))
            except ValueError as err:
                raise ValueError(f"coarse_grain factor = {factor:g}, {name}: {err}") from None
        return out[0], out[1]


MODES: dict[str, CoarseGrainValidationConfig] = {
    # 12 mm grains at factor 2 need a cylinder of >= 120 mm, a slot of >= 36 mm and a box >= 72 mm
    # deep; about 12,000 spheres each at factor 1, lift at the experiment's 8 mm/s.
    "full": CoarseGrainValidationConfig(
        cylinder=CylinderLiftConfig(cylinder_diameter=0.12, fill_ratio=0.7, min_diameter=0.0025, max_diameter=0.006,
                                    lift_speed=0.008, dt=2.5e-5),
        drawdown=DrawdownConfig(upper_width=0.12, depth=0.075, fill_height=0.10, orifice=0.05, lower_width=0.40,
                                gap=0.12, min_diameter=0.0025, max_diameter=0.006, dt=2.5e-5, flow_max=2.5)),
    # Seconds per factor (about 2,500 / 3,000 spheres at factor 1): the plumbing and the invariants.
    "quick": CoarseGrainValidationConfig(
        cylinder=CylinderLiftConfig(cylinder_diameter=0.09, fill_ratio=0.45, min_diameter=0.0035, max_diameter=0.0045,
                                    lift_speed=0.1, dt=4e-5, settle_max=0.4, settle_min=0.15, rest_min=0.1,
                                    rest_max=0.6, rest_speed=0.03, retry_unsettled=False),
        drawdown=DrawdownConfig(upper_width=0.075, depth=0.055, fill_height=0.04, orifice=0.03, lower_width=0.2,
                                gap=0.07, min_diameter=0.0035, max_diameter=0.0045, dt=4e-5, settle_min=0.15,
                                settle_max=0.4, flow_max=0.9, rest_speed=0.03)),
}


def config_for(mode: str) -> CoarseGrainValidationConfig:
    """The preset of `mode` ('quick', 'full')."""
    if mode not in MODES:
        raise ValueError(f"mode = {mode!r} is unknown; allowed: {', '.join(MODES)}")
    return MODES[mode]


def check_factors(factors) -> tuple[float, ...]:
    """The factors sorted, each checked by `CoarseGrain`; 1 (the reference) must be among them and
    none may repeat (ValueError naming the field)."""
    try:
        values = tuple(factors)
    except TypeError:
        raise ValueError(f"factors = {factors!r} is invalid; allowed: a list of numbers 1 ... 4 including 1") from None
    if not values:
        raise ValueError("factors = () is invalid; allowed: a list of numbers 1 ... 4 including 1")
    checked = [CoarseGrain(f).factor for f in values]
    if 1.0 not in checked:
        raise ValueError(f"factors = {list(values)} is invalid; allowed: a list that includes 1 (the reference)")
    if len(set(checked)) != len(checked):
        raise ValueError(f"factors = {list(values)} is invalid; allowed: each factor once")
    return tuple(sorted(float(f) for f in checked))


def engine_time_step_check(case) -> dict:
    """The engine's own judgement of the case's step (`Simulation.check_time_step`, with the unsafe
    override off): {"level": 'ok' | 'warn', "text"}; a refused step raises ValueError naming it."""
    from dembody.io.build import build_simulation
    from dembody.physics.timestep import TimeStepError

    strict = case.model_copy(update={"time": case.time.model_copy(update={"allow_unsafe_step": False})})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            sim = build_simulation(strict)
        except TimeStepError as err:
            raise ValueError(f"time.step = {case.time.step:g} s is refused by the engine's time-step check: "
                             f"{err}") from None
        text = sim.check_time_step()
    level = "warn" if any("time step" in str(w.message) for w in caught) else "ok"
    return {"level": level, "text": text}


def beverloo_slot_ratio(orifice: float, length: float, d_ref: float, d: float, k: float = BEVERLOO_K) -> float:
    """Beverloo's mass-flow ratio W(d) / W(d_ref) for a slot `orifice` x `length` [m] and grain
    diameters d, d_ref [m]: ((a - k d) / (a - k d_ref))^1.5 ((L - k d) / (L - k d_ref)); nan when
    the effective slot closes."""
    a1, a2, l1, l2 = orifice - k * d_ref, orifice - k * d, length - k * d_ref, length - k * d
    if min(a1, a2, l1, l2) <= 0:
        return float("nan")
    return (a2 / a1) ** 1.5 * (l2 / l1)


def beverloo_circular_ratio(orifice: float, d_ref: float, d: float, k: float = BEVERLOO_K) -> float:
    """Beverloo's ratio for a circular orifice of diameter `orifice` [m]: ((D - k d) / (D - k d_ref))^2.5."""
    a1, a2 = orifice - k * d_ref, orifice - k * d
    if min(a1, a2) <= 0:
        return float("nan")
    return (a2 / a1) ** 2.5


def beverloo_k_fit(ratio: float, orifice: float, length: float, d_ref: float, d: float) -> float:
    """The k for which `beverloo_slot_ratio` equals the measured `ratio` (bisection; nan when no k
    in 0 ... the closing value gives it, e.g. a ratio above 1)."""
    if not (math.isfinite(ratio) and 0.0 < ratio < 1.0 and d > d_ref):
        return float("nan")
    lo, hi = 0.0, min(orifice, length) / d * (1 - 1e-9)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if beverloo_slot_ratio(orifice, length, d_ref, d, mid) > ratio:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@dataclass
class FactorRun:
    """One factor's measurements (SI units; angles in deg). Relative fields compare with factor 1:
    *_difference_deg = value(F) - value(1), mass_flow_relative = W(F) / W(1) - 1."""

    factor: float
    min_diameter: float
    max_diameter: float
    dt: float
    # cylinder lift
    cylinder_particles: int | None = None
    cylinder_bulk_mass: float | None = None
    cylinder_angle: float | None = None
    cylinder_angle_std: float | None = None
    cylinder_column_packing: float | None = None
    cylinder_column_at_rest: bool | None = None
    cylinder_heap_at_rest: bool | None = None
    cylinder_particles_lost: int | None = None
    cylinder_dt_run: float | None = None
    cylinder_simulated_time: float | None = None
    cylinder_wall_seconds: float | None = None
    cylinder_time_step_check: dict | None = None
    # slot discharge (draw-down rig)
    drawdown_particles: int | None = None
    drawdown_bulk_mass: float | None = None
    mass_flow: float | None = None
    mass_initial: float | None = None
    mass_lower: float | None = None
    mass_left_upper: float | None = None
    discharge_complete: bool | None = None
    drawdown_shear_angle: float | None = None
    drawdown_lower_angle: float | None = None
    drawdown_particles_lost: int | None = None
    drawdown_dt_run: float | None = None
    drawdown_simulated_time: float | None = None
    drawdown_wall_seconds: float | None = None
    drawdown_time_step_check: dict | None = None
    discharge_history: list = field(default_factory=list)  # [(t after opening [s], upper-box mass [kg])]
    # against factor 1
    cylinder_angle_difference_deg: float | None = None
    drawdown_shear_angle_difference_deg: float | None = None
    drawdown_lower_angle_difference_deg: float | None = None
    mass_flow_relative: float | None = None
    particle_ratio_cylinder: float | None = None  # N(1) / N(F), F^3 for the same bulk
    particle_ratio_drawdown: float | None = None
    wall_seconds: float | None = None


@dataclass
class CoarseGrainValidationResult(StudyResult):
    """The validation's outcome: per factor a `FactorRun` (`runs`), the law (`law`), the Beverloo
    expectation for the mass flow (`beverloo`), verdicts against the calibration scatter
    (`verdicts`), the parameters and configurations at factor 1. `complete` is False while a run
    is missing. `save` writes result.json, coarse_grain.png and per factor its heap and draw-down
    figures (factor_<F>/heap.png, drawdown.png)."""

    plot_file = "coarse_grain.png"
    dict_excluded = ("sub_results",)

    mode: str
    factors: list
    runs: list
    law: dict
    parameters: dict
    cylinder_config: dict
    drawdown_config: dict
    beverloo: dict = field(default_factory=dict)
    verdicts: dict = field(default_factory=dict)
    complete: bool = False
    wall_seconds: float = float("nan")
    sub_results: dict = field(default_factory=dict, repr=False)  # {(factor, "cylinder"|"drawdown"): result}

    def run(self, factor: float) -> FactorRun:
        """The `FactorRun` of `factor`."""
        for r in self.runs:
            if r.factor == float(factor):
                return r
        raise KeyError(f"factor {factor:g} was not run; run: {', '.join(f'{r.factor:g}' for r in self.runs)}")

    def table(self) -> str:
        """The measured table (markdown)."""
        rows = ["| factor | grains [mm] | dt [s] | cylinder spheres | heap angle [deg] | d angle [deg] | "
                "draw-down spheres | mass flow [kg/s] | d mass flow | Beverloo slot (k=1.5) | "
                "draw-down lower angle [deg] | wall [s] |",
                "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        expect = self.beverloo.get("slot_ratio", {})
        for r in self.runs:
            exp = expect.get(f"{r.factor:g}")
            rows.append(
                f"| {r.factor:g} | {r.min_diameter * 1e3:.3g}-{r.max_diameter * 1e3:.3g} | {r.dt:.3g} | "
                f"{_fmt(r.cylinder_particles, 'd')} | {_fmt(r.cylinder_angle, '.2f')} | "
                f"{_fmt(r.cylinder_angle_difference_deg, '+.2f')} | {_fmt(r.drawdown_particles, 'd')} | "
                f"{_fmt(r.mass_flow, '.4f')} | {_pct(r.mass_flow_relative)} | "
                f"{_pct(None if exp is None else exp - 1.0)} | {_fmt(r.drawdown_lower_angle, '.2f')} | "
                f"{_fmt(r.wall_seconds, '.0f')} |")
        return "\n".join(rows)

    def plot(self, path: str | Path) -> Path:
        """Heap angle and draw-down angles versus factor (scatter bands around factor 1), mass flow
        versus factor with the Beverloo expectation, and the upper box's mass over time."""
        return plot_coarse_grain(self, path)

    def save(self, folder: str | Path, command: str | None = None, *, wall_seconds: float | None = None) -> Path:
        """`StudyResult.save` plus the heap and draw-down figures of each factor."""
        folder = super().save(folder, command, wall_seconds=wall_seconds)
        from dembody.studies.result import _atomic_plot

        for (factor, test), sub in self.sub_results.items():
            sub_folder = Path(folder) / f"factor_{factor:g}"
            sub_folder.mkdir(exist_ok=True)
            _atomic_plot(sub, sub_folder / sub.plot_file)
        return folder


def _fmt(value, spec: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value, spec)


def _pct(value) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{100 * value:+.1f} %"


def _discharge_complete(history: list, tail_s: float = DISCHARGE_TAIL_S) -> bool:
    """True when the upper box's mass changed by less than DISCHARGE_TAIL_FRACTION of the drained
    mass over the run's last `tail_s` seconds (the discharge ended before the run did)."""
    t = np.array([h[0] for h in history])
    m = np.array([h[1] for h in history])
    drained = m[0] - m[-1]
    if drained <= 0 or t[-1] < tail_s:
        return False
    before = m[t <= t[-1] - tail_s][-1]
    return bool(before - m[-1] <= DISCHARGE_TAIL_FRACTION * drained)


def _fill_cylinder(run: FactorRun, r: CylinderLiftResult, check: dict) -> None:
    run.cylinder_particles = r.particles
    run.cylinder_bulk_mass = float(np.sum(r.parameters["density"] * 4.0 / 3.0 * np.pi * r.radii ** 3))
    run.cylinder_angle, run.cylinder_angle_std = r.angle, r.angle_std
    run.cylinder_column_packing = r.column_packing
    run.cylinder_column_at_rest, run.cylinder_heap_at_rest = r.column_at_rest, r.heap_at_rest
    run.cylinder_particles_lost, run.cylinder_dt_run = r.particles_lost, r.config["dt"]
    run.cylinder_simulated_time, run.cylinder_wall_seconds = r.simulated_time, r.wall_seconds
    run.cylinder_time_step_check = check


def _fill_drawdown(run: FactorRun, r: DrawdownResult, check: dict) -> None:
    run.drawdown_particles = r.particles
    run.drawdown_bulk_mass = float(np.sum(r.parameters["density"] * 4.0 / 3.0 * np.pi * r.radii ** 3))
    run.mass_flow, run.mass_initial = r.mass_flow, r.mass_initial
    run.mass_lower, run.mass_left_upper = r.mass_lower, r.mass_left_upper
    run.discharge_complete = _discharge_complete(r.history)
    run.drawdown_shear_angle, run.drawdown_lower_angle = r.shear_angle, r.lower_angle
    run.drawdown_particles_lost, run.drawdown_dt_run = r.particles_lost, r.config["dt"]
    run.drawdown_simulated_time, run.drawdown_wall_seconds = r.simulated_time, r.wall_seconds
    run.drawdown_time_step_check = check
    run.discharge_history = [(round(t, 6), m) for t, m in r.history]


def _compare(result: CoarseGrainValidationResult, config: CoarseGrainValidationConfig) -> None:
    """Differences against factor 1, the Beverloo expectation and the verdicts (what has been run)."""
    try:
        ref = result.run(1.0)
    except KeyError:
        return
    dd = config.drawdown
    d1 = 0.5 * (dd.min_diameter + dd.max_diameter)  # number-mean diameter of the uniform size range
    bev = {"mean_diameter_factor_1": d1, "orifice": dd.orifice, "slot_length": dd.depth, "k": BEVERLOO_K,
           "k_range": list(BEVERLOO_K_RANGE), "slot_ratio": {}, "slot_ratio_k_range": {}, "circular_ratio": {},
           "explained_fraction": {}, "k_fit": {},
           "form": "slot: W ~ (a - k d)^1.5 (L - k d); circular (for comparison): W ~ (D - k d)^2.5"}
    verdicts = {}
    for r in result.runs:
        d = d1 * r.factor
        if ref.cylinder_angle is not None and r.cylinder_angle is not None:
            r.cylinder_angle_difference_deg = r.cylinder_angle - ref.cylinder_angle
            r.particle_ratio_cylinder = ref.cylinder_particles / r.cylinder_particles
        if ref.mass_flow is not None and r.mass_flow is not None:
            r.mass_flow_relative = r.mass_flow / ref.mass_flow - 1.0
            r.drawdown_shear_angle_difference_deg = r.drawdown_shear_angle - ref.drawdown_shear_angle
            r.drawdown_lower_angle_difference_deg = r.drawdown_lower_angle - ref.drawdown_lower_angle
            r.particle_ratio_drawdown = ref.drawdown_particles / r.drawdown_particles
        key = f"{r.factor:g}"
        expected = beverloo_slot_ratio(dd.orifice, dd.depth, d1, d)
        bev["slot_ratio"][key] = expected
        bev["slot_ratio_k_range"][key] = [beverloo_slot_ratio(dd.orifice, dd.depth, d1, d, k) for k in BEVERLOO_K_RANGE]
        bev["circular_ratio"][key] = beverloo_circular_ratio(dd.orifice, d1, d)
        if r.mass_flow_relative is not None and r.factor != 1.0:
            measured = r.mass_flow_relative
            bev["explained_fraction"][key] = (expected - 1.0) / measured if measured != 0 else float("nan")
            bev["k_fit"][key] = beverloo_k_fit(1.0 + measured, dd.orifice, dd.depth, d1, d)
        if r.factor != 1.0:
            v = {}
            if r.cylinder_angle_difference_deg is not None:
                v["cylinder_angle_within_scatter"] = bool(abs(r.cylinder_angle_difference_deg) <= CYLINDER_SCATTER_DEG)
            if r.drawdown_lower_angle_difference_deg is not None:
                v["drawdown_lower_angle_within_scatter"] = bool(
                    abs(r.drawdown_lower_angle_difference_deg) <= DRAWDOWN_SCATTER_DEG)
                v["drawdown_shear_angle_within_scatter"] = bool(
                    abs(r.drawdown_shear_angle_difference_deg) <= DRAWDOWN_SCATTER_DEG)
            if r.mass_flow_relative is not None:
                v["mass_flow_relative"] = r.mass_flow_relative
                v["mass_flow_relative_beverloo"] = expected - 1.0
                v["mass_flow_residual_after_beverloo"] = (1.0 + r.mass_flow_relative) / expected - 1.0
            verdicts[key] = v
    bev["scatter_deg"] = {"cylinder": CYLINDER_SCATTER_DEG, "drawdown": DRAWDOWN_SCATTER_DEG}
    result.beverloo, result.verdicts = bev, verdicts


def run_coarse_grain_validation(factors=(1, 1.5, 2), mode: str = "full", params: BulkParameters | None = None,
                                config: CoarseGrainValidationConfig | None = None, seed: int = 1,
                                tests: tuple[str, ...] = ("cylinder", "drawdown"),
                                progress: Callable[[str, float], None] | None = None,
                                on_run_done: Callable[[CoarseGrainValidationResult], None] | None = None,
                                dt_halvings: int = DT_HALVINGS) -> CoarseGrainValidationResult:
    """Run the cylinder lift and the slot discharge at each of `factors` (1 = real grains, must be
    among them) in `mode` ('full' | 'quick', or an explicit `config`) with `params` (default: the
    calibrated PVC set) and packing `seed`. Every configuration is checked before the first run
    (geometry against the largest grains, the engine's time-step check); `progress(phase, t [s])`
    is called every few hundred steps, `on_run_done(result)` after each finished test (the result
    so far, for storing partial results). `tests` picks 'cylinder' and/or 'drawdown'."""
    wall0 = _time.perf_counter()
    factors = check_factors(factors)
    params = params or BulkParameters()
    config = config or config_for(mode)
    unknown = set(tests) - {"cylinder", "drawdown"}
    if not tests or unknown:
        raise ValueError(f"tests = {tests!r} is invalid; allowed: 'cylinder' and/or 'drawdown'")
    # Every factor's geometry is checked against its grains before the first run.
    configs = {f: tuple(replace(c, seed=seed) for c in config.at_factor(f)) for f in factors}
    checks = {}
    for f in factors:
        cyl, dd = configs[f]
        checks[f] = {"cylinder": engine_time_step_check(cylinder_lift_case(params, cyl)) if "cylinder" in tests else None,
                     "drawdown": engine_time_step_check(drawdown_case(params, dd)) if "drawdown" in tests else None}
    result = CoarseGrainValidationResult(
        mode=mode, factors=list(factors),
        runs=[FactorRun(factor=f, min_diameter=configs[f][0].min_diameter, max_diameter=configs[f][0].max_diameter,
                        dt=configs[f][0].dt) for f in factors],
        law=CoarseGrain(1.0).to_dict() | {"factor": None}, parameters=params.to_dict(),
        cylinder_config=asdict(configs[1.0][0]), drawdown_config=asdict(configs[1.0][1]))
    for f in factors:
        run = result.run(f)
        cyl, dd = configs[f]
        if "cylinder" in tests:
            r = run_cylinder_lift(params, mode=mode, config=cyl, progress=_labelled(progress, f, "cylinder"),
                                  dt_halvings=dt_halvings)
            _fill_cylinder(run, r, checks[f]["cylinder"])
            result.sub_results[(f, "cylinder")] = r
            _finish_run(result, run, config, on_run_done, wall0)
        if "drawdown" in tests:
            r = run_drawdown(params, mode=mode, config=dd, progress=_labelled(progress, f, "drawdown"),
                             dt_halvings=dt_halvings)
            _fill_drawdown(run, r, checks[f]["drawdown"])
            result.sub_results[(f, "drawdown")] = r
            _finish_run(result, run, config, on_run_done, wall0)
    result.complete = True
    result.wall_seconds = _time.perf_counter() - wall0
    return result


def _finish_run(result: CoarseGrainValidationResult, run: FactorRun, config: CoarseGrainValidationConfig,
                on_run_done, wall0: float) -> None:
    run.wall_seconds = (run.cylinder_wall_seconds or 0.0) + (run.drawdown_wall_seconds or 0.0)
    _compare(result, config)
    result.wall_seconds = _time.perf_counter() - wall0
    if on_run_done is not None:
        on_run_done(result)


def _labelled(progress, factor: float, test: str):
    if progress is None:
        return None
    return lambda phase, t: progress(f"factor {factor:g} {test} {phase}", t)


def plot_coarse_grain(result: CoarseGrainValidationResult, path: str | Path) -> Path:
    """The validation figure (`CoarseGrainValidationResult.plot`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dembody.calibration.plots import _finish

    path = Path(path)
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(16, 4.8))
    runs = result.runs
    f = np.array([r.factor for r in runs])

    def series(name):
        return np.array([np.nan if getattr(r, name) is None else getattr(r, name) for r in runs], float)

    for name, label, band, color in (("cylinder_angle", "cylinder lift heap", CYLINDER_SCATTER_DEG, "C0"),
                                     ("drawdown_lower_angle", "draw-down lower heap", DRAWDOWN_SCATTER_DEG, "C1"),
                                     ("drawdown_shear_angle", "draw-down shear (upper box)", DRAWDOWN_SCATTER_DEG, "C2")):
        y = series(name)
        if np.all(np.isnan(y)):
            continue
        a1.plot(f, y, "o-", color=color, label=label)
        if name == "cylinder_angle":
            a1.errorbar(f, y, yerr=series("cylinder_angle_std"), fmt="none", color=color, capsize=3, lw=0.8)
        ref = y[f == 1.0]
        if ref.size and np.isfinite(ref[0]):
            a1.axhspan(ref[0] - band, ref[0] + band, color=color, alpha=0.12, lw=0)
    a1.set_xlabel("coarse-graining factor F")
    a1.set_ylabel("angle [deg]")
    a1.set_title("angles (bands: calibration scatter around F = 1)", fontsize=10)
    a1.legend(fontsize=8)
    w = series("mass_flow")
    if not np.all(np.isnan(w)):
        a2.plot(f, w, "o-", color="C3", label="measured (slot discharge)")
        ref = w[f == 1.0]
        if ref.size and np.isfinite(ref[0]) and result.beverloo:
            dd = result.drawdown_config
            d1 = 0.5 * (dd["min_diameter"] + dd["max_diameter"])
            ff = np.linspace(1.0, max(f.max(), 1.01), 50)
            for k, style in ((BEVERLOO_K, "-"), (BEVERLOO_K_RANGE[0], ":"), (BEVERLOO_K_RANGE[1], ":")):
                a2.plot(ff, [ref[0] * beverloo_slot_ratio(dd["orifice"], dd["depth"], d1, d1 * x, k) for x in ff],
                        style, color="0.4", lw=1.0, label=f"Beverloo slot, k = {k:g}")
            a2.plot(ff, [ref[0] * beverloo_circular_ratio(dd["orifice"], d1, d1 * x) for x in ff], "--",
                    color="0.6", lw=1.0, label="(D - k d)^2.5, k = 1.5")
    a2.set_xlabel("coarse-graining factor F")
    a2.set_ylabel("mass flow [kg/s]")
    a2.set_title("slot discharge mass flow", fontsize=10)
    a2.legend(fontsize=8)
    for i, r in enumerate(runs):
        if r.discharge_history:
            h = np.array(r.discharge_history)
            a3.plot(h[:, 0], h[:, 1], color=f"C{i}", label=f"F = {r.factor:g}")
    a3.set_xlabel("time after opening [s]")
    a3.set_ylabel("mass in the upper box [kg]")
    a3.set_title("discharge", fontsize=10)
    if any(r.discharge_history for r in runs):
        a3.legend(fontsize=8)
    fig.suptitle(f"coarse-graining validation ({result.mode}){'' if result.complete else ' - incomplete'}", fontsize=11)
    return _finish(fig, path)
