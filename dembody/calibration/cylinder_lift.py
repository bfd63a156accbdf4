"""Virtual cylinder-lift test (angle of repose, docs/reference_dissertation.md section 5, Table 4-3).

A steel cylinder standing on a steel floor is filled with PVC spheres (random packing, then settled),
lifted at `lift_speed` (8 mm/s in the experiment) until all bulk has run out of its lower end, and the
heap is left to come to rest. The heap angle is measured along 32 directions around the heap and
averaged (`dembody.calibration.heap`).

Modes: "full" is the size the issue asks for (80 mm cylinder filled to 2.6 diameters with spheres
uniform in diameter 2.5-6 mm, about 13,000 particles, lift at 8 mm/s); "quick" is a small test for
trends and unit tests (40 mm cylinder, 4 mm spheres, faster lift), "reduced" is the sweep size (see
docs/calibration.md for its check against the full size).
"""

from __future__ import annotations

import json
import math
import time as _time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from dembody.calibration.common import (
    DT_HALVINGS,
    BulkParameters,
    StudyUnstable,
    check_diameters,
    check_stable,
    max_speed,
    mode_config,
    run_with_time_step_fallback,
)
from dembody.calibration.heap import HeapFit, heap_angle
from dembody.engine.simulation import Simulation
from dembody.engine.walls import WallMotion
from dembody.io.build import build_simulation
from dembody.io.case import Case, parse_case
from dembody.studies.result import StudyResult

MIN_CYLINDER_DIAMETERS = 10.0  # cylinder diameter / largest particle diameter, at least
CHECK_INTERVAL = 0.02  # s of simulated time between the rest, stability and progress checks


@dataclass(frozen=True)
class CylinderLiftConfig:
    """Geometry and run control of the cylinder-lift test (SI units).

    cylinder_diameter [m]; fill_ratio: settled fill height / cylinder diameter (the particle count
    follows from it at `packing_fraction`); min/max_diameter [m] of the spheres (uniform by number);
    lift_speed [m/s]; dt [s]; settle_max [s]: longest settling of the filled column; rest_speed [m/s]:
    the column / heap counts as at rest when no particle is faster; rest_max [s]: longest wait for the
    heap after the lift; insertion_fraction: solid fraction of the random packing before settling;
    retry_unsettled: a column still moving after settle_max counts as unstable (the run starts again at
    half the step, as when it loses grains) unless no smaller step is left: at mu >= 0.5 and 5e-5 s a
    column can keep jittering without losing grains, and then it compacts and reads low."""

    cylinder_diameter: float = 0.08
    fill_ratio: float = 2.6
    min_diameter: float = 0.0025
    max_diameter: float = 0.006
    packing_fraction: float = 0.6
    lift_speed: float = 0.008
    dt: float = 5e-5
    settle_max: float = 1.5
    settle_min: float = 0.3
    rest_speed: float = 0.02
    rest_min: float = 0.3
    rest_max: float = 3.0
    insertion_fraction: float = 0.28
    directions: int = 32
    seed: int = 1
    retry_unsettled: bool = True
    # Multisphere grains instead of spheres: this aspect ratio (length / width), `grain_members`
    # overlapping spheres on a line, `max_diameter` long (`multisphere.aspect_template`); None: spheres.
    grain_aspect: float | None = None
    grain_members: int = 3
    # Or a named template: 'wheat' (`multisphere.WHEAT`, 6.8 mm long; min/max_diameter then only set
    # the heap fit's bin width and the cylinder-size check).
    grain: str | None = None
    # Domain half-width / the foot radius of a 25 deg heap: particles beyond are lost (and more than
    # 1 % lost counts as a blow-up); widen it for bulk that rolls far (spheres without rolling friction).
    domain_factor: float = 1.5

    def grain_template(self):
        """The grains' template, or None for spheres."""
        from dembody.particles.multisphere import WHEAT, aspect_template

        if self.grain is not None:
            if self.grain != "wheat" or self.grain_aspect is not None:
                raise ValueError(f"grain = {self.grain!r} with grain_aspect = {self.grain_aspect!r}; allowed: "
                                 "grain 'wheat' (no grain_aspect), or grain_aspect alone")
            return WHEAT
        if self.grain_aspect is None:
            return None
        return aspect_template(self.max_diameter, self.grain_aspect, self.grain_members)

    def __post_init__(self) -> None:
        check_diameters(self.min_diameter, self.max_diameter)
        if not self.cylinder_diameter >= MIN_CYLINDER_DIAMETERS * self.max_diameter * (1 - 1e-9):
            raise ValueError(f"cylinder_diameter = {self.cylinder_diameter} m is invalid; allowed: at least "
                             f"{MIN_CYLINDER_DIAMETERS:g} particle diameters, i.e. >= "
                             f"{MIN_CYLINDER_DIAMETERS * self.max_diameter:.4g} m for max_diameter "
                             f"{self.max_diameter} m")
        for name in ("fill_ratio", "lift_speed", "dt", "settle_max", "rest_speed", "rest_max", "domain_factor"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} = {getattr(self, name)} is invalid; allowed: > 0")
        if self.grain_aspect is not None or self.grain is not None:
            self.grain_template()   # refuses an unknown grain, an aspect below 1, a bad member count
        if not (0.05 <= self.insertion_fraction <= 0.35):
            raise ValueError(f"insertion_fraction = {self.insertion_fraction} is invalid; allowed: 0.05 ... 0.35")


MODES: dict[str, CylinderLiftConfig] = {
    "full": CylinderLiftConfig(),
    # Sweep size: same grains and lift speed, smaller cylinder (docs/calibration.md: size check).
    "reduced": CylinderLiftConfig(cylinder_diameter=0.06, fill_ratio=2.0),
    # Seconds: 4 mm spheres, 10 diameters wide cylinder, fast lift; for trends and tests only.
    "quick": CylinderLiftConfig(cylinder_diameter=0.04, fill_ratio=1.2, min_diameter=0.004, max_diameter=0.004,
                                lift_speed=0.1, settle_max=0.4, settle_min=0.15, rest_min=0.1, rest_max=0.6,
                                rest_speed=0.03, retry_unsettled=False),
}


def config_for(mode: str, **changes) -> CylinderLiftConfig:
    """The preset of `mode` ('quick', 'reduced', 'full') with fields changed."""
    return mode_config(MODES, mode, changes)


@dataclass
class CylinderLiftResult(StudyResult):
    """Outcome of one cylinder-lift run: the heap angle [deg] (mean of the directions), its spread,
    particle count, settled column packing fraction and height [m], heap height [m] and foot radius
    [m], simulated [s] and wall-clock [s] time, the parameters and configuration, and the fit.
    `save` writes result.json, heap.npz (final particle positions and radii) and heap.png."""

    plot_file = "heap.png"
    array_file = "heap.npz"
    array_fields = ("positions", "radii")
    dict_excluded = ("fit",)

    angle: float
    angle_std: float
    particles: int
    particles_lost: int
    column_height: float
    column_packing: float
    heap_height: float
    heap_foot_radius: float
    lift_time: float
    simulated_time: float
    wall_seconds: float
    parameters: dict
    config: dict
    mode: str
    fit: HeapFit = field(repr=False)
    positions: np.ndarray = field(repr=False)
    radii: np.ndarray = field(repr=False)
    dt_attempts: list = field(default_factory=list)  # [{"dt": s, "unstable": reason or None}], the last one ran
    # Whether the settled column / the final heap reached rest_speed before settle_max / rest_max: a
    # run that never comes to rest may be on the edge of the time-step instability (docs/calibration.md).
    column_at_rest: bool | None = None
    heap_at_rest: bool | None = None
    case: Case | None = field(default=None, repr=False)  # the case of the run (the last attempt)

    def to_dict(self) -> dict:
        """JSON-ready result (without the particle arrays), the fit's summary last."""
        d = super().to_dict()
        d["fit"] = self.fit.summary()
        return d

    def plot(self, path: str | Path) -> Path:
        """The heap's 32 surface profiles with their fitted lines, and a top view."""
        from dembody.calibration.plots import plot_heap

        return plot_heap(self, path)


def cylinder_lift_case(params: BulkParameters, config: CylinderLiftConfig) -> Case:
    """The case of the filled, unsettled cylinder on the floor. The cylinder's motion starts at
    infinity (the study sets its start when the lift begins); `time.end` is an upper bound: the
    longest settling, the lift of the whole packing region and the longest rest."""
    radius = 0.5 * config.cylinder_diameter
    fill_height = config.fill_ratio * config.cylinder_diameter
    region_height = fill_height * config.packing_fraction / config.insertion_fraction
    if config.grain_template() is not None:   # grains are packed as their bounding spheres: more room
        count, bound = _grain_count(config, radius, fill_height)
        region_height = max(region_height, count * bound / config.insertion_fraction / (math.pi * radius ** 2))
    # Heap foot for a 25 deg heap of the bulk volume, with margin: the domain (particles leaving it are lost).
    bulk_volume = math.pi * radius ** 2 * fill_height
    foot = (3.0 * bulk_volume / (math.pi * math.tan(math.radians(25.0)))) ** (1.0 / 3.0)
    half = config.domain_factor * foot + 2 * config.max_diameter
    top = region_height + 4 * config.max_diameter
    end = config.settle_max + top / config.lift_speed + config.rest_max
    return parse_case({
        "name": "cylinder_lift",
        "description": "virtual cylinder-lift test (angle of repose)",
        "domain": {"min": (-half, -half, -0.05), "max": (half, half, top + 0.5)},
        **params.case_part(),
        "walls": [{"type": "plane", "name": "floor", "material": "steel", "point": (0.0, 0.0, 0.0),
                   "normal": (0.0, 0.0, 1.0)},
                  {"type": "cylinder", "name": "cylinder", "material": "steel", "point": (0.0, 0.0, 0.0),
                   "axis": (0.0, 0.0, 1.0), "radius": radius, "side": "inner", "axial_min": 0.0, "axial_max": top,
                   "motion": {"velocity": (0.0, 0.0, config.lift_speed), "start": math.inf}}],
        **_bulk_part(config, radius, fill_height, region_height),
        "time": {"step": config.dt, "end": end, "allow_unsafe_step": True},
    }, "cylinder lift")


def _bulk_part(config: CylinderLiftConfig, radius: float, fill_height: float, region_height: float) -> dict:
    """The case's `particles` (spheres up to the fill height) or `grains` section (as many grains as
    fill the column at the packing fraction)."""
    region = {"type": "cylinder", "center": (0.0, 0.0), "radius": radius - 0.5 * config.max_diameter * 0.05,
              "z_min": 0.0, "z_max": region_height}
    template = config.grain_template()
    if template is None:
        return {"particles": [{"material": "pvc",
                               "size": {"distribution": "uniform", "min_diameter": config.min_diameter,
                                        "max_diameter": config.max_diameter},
                               "region": region, "fill_height": fill_height,
                               "packing_fraction": config.packing_fraction, "seed": config.seed}]}
    count, _ = _grain_count(config, radius, fill_height)
    spheres = [{"offset": tuple(o), "diameter": 2.0 * r} for o, r in zip(template.offsets.tolist(), template.radii)]
    return {"grains": [{"material": "pvc", "template": {"name": template.name, "spheres": spheres},
                        "region": region, "count": count, "seed": config.seed}]}


def _grain_count(config: CylinderLiftConfig, radius: float, fill_height: float) -> tuple[int, float]:
    """(grains filling the column to `fill_height` [m] at the packing fraction, volume [m^3] of one
    grain's bounding sphere)."""
    from dembody.particles.multisphere import mass_properties

    template = config.grain_template()
    volume = mass_properties(template, 1.0).volume
    count = int(round(math.pi * radius ** 2 * fill_height * config.packing_fraction / volume))
    return count, 4.0 / 3.0 * math.pi * template.bounding_radius() ** 3


def _simulation_of(case: Case) -> tuple[Simulation, WallMotion]:
    sim = build_simulation(case)
    return sim, next(w.motion for w in sim.walls_spec if w.name == "cylinder")


def build_cylinder_lift(params: BulkParameters, config: CylinderLiftConfig) -> tuple[Simulation, WallMotion]:
    """The filled, unsettled cylinder on the floor (`cylinder_lift_case`); returns the simulation and
    the cylinder's motion (its start is set when the lift begins)."""
    return _simulation_of(cylinder_lift_case(params, config))


def _run_until_rest(sim: Simulation, minimum: float, maximum: float, speed: float, chunk: float,
                    progress: Callable[[str, float], None] | None, phase: str, grains: int) -> bool:
    """Step until no particle is faster than `speed` (after `minimum` s) or `maximum` s have passed;
    True when the rest was reached."""
    t0 = sim.time
    steps = max(1, int(round(chunk / sim.dt)))
    while sim.time - t0 < maximum:
        sim.step(steps)
        check_stable(sim, grains)
        if progress:
            progress(phase, sim.time)
        if sim.time - t0 >= minimum and max_speed(sim) < speed:
            return True
    return False


def column_measures(sim: Simulation, radius: float) -> tuple[float, float]:
    """Height [m] (99th percentile of particle tops) and mean solid fraction of the settled column
    (solid volume = mass / density: exact for multisphere grains, whose members overlap)."""
    p = sim.particles
    height = float(np.percentile(p.position[:, 2] + p.radius, 99.5))
    density = np.array([m.density for m in sim.materials.materials])[p.material]
    solid = float(np.sum(p.mass / density))
    return height, solid / (math.pi * radius ** 2 * height)


def run_cylinder_lift(params: BulkParameters | None = None, mode: str = "quick",
                      config: CylinderLiftConfig | None = None,
                      progress: Callable[[str, float], None] | None = None,
                      dt_halvings: int = DT_HALVINGS) -> CylinderLiftResult:
    """Run the cylinder-lift test with `params` (default: the calibrated PVC set) in `mode` (or with an
    explicit `config`); `progress(phase, t)` is called every few hundred steps. A run that blows up
    (loses more than 1 % of its grains) starts again at half the time step, up to `dt_halvings`
    times, and so does one whose column is still moving after `settle_max` (`retry_unsettled`);
    `result.dt_attempts` lists the steps tried."""
    params = params or BulkParameters()
    config = config or config_for(mode)
    wall0 = _time.perf_counter()
    result = run_with_time_step_fallback(
        lambda cfg, last: _run_cylinder_lift_once(params, mode, cfg, progress, may_retry=not last),
        config, dt_halvings)
    result.wall_seconds = _time.perf_counter() - wall0
    return result


def _run_cylinder_lift_once(params: BulkParameters, mode: str, config: CylinderLiftConfig,
                            progress: Callable[[str, float], None] | None,
                            may_retry: bool = False) -> CylinderLiftResult:
    wall0 = _time.perf_counter()
    case = cylinder_lift_case(params, config)
    sim, motion = _simulation_of(case)
    grains = int(sim.particles.count)
    radius = 0.5 * config.cylinder_diameter
    # 1. Settle the filled column.
    column_at_rest = _run_until_rest(sim, config.settle_min, config.settle_max, config.rest_speed, CHECK_INTERVAL, progress,
                                     "settle", grains)
    if not column_at_rest and config.retry_unsettled and may_retry:
        raise StudyUnstable(f"the column was still moving after settle_max = {config.settle_max:g} s at dt = "
                            f"{config.dt:g} s (fastest grain {max_speed(sim):.3g} m/s, rest below "
                            f"{config.rest_speed:g} m/s)")
    column_height, column_packing = column_measures(sim, radius)
    # 2. Lift until no particle is inside the cylinder any more (centres below its lower edge are out).
    motion.start = sim.time
    lift_start = sim.time
    chunk = max(1, int(round(CHECK_INTERVAL / sim.dt)))
    max_lift = (column_height + 4 * config.max_diameter) / config.lift_speed
    while sim.time - lift_start < max_lift:
        sim.step(chunk)
        check_stable(sim, grains)
        if progress:
            progress("lift", sim.time)
        bottom = config.lift_speed * (sim.time - lift_start)
        x = sim.particles.position
        inside = (np.hypot(x[:, 0], x[:, 1]) < radius) & (x[:, 2] > bottom)
        if not inside.any():
            break
    # Park the cylinder where it is (no further motion) and let the heap come to rest.
    motion.end = sim.time
    lift_time = sim.time - lift_start
    heap_at_rest = _run_until_rest(sim, config.rest_min, config.rest_max, config.rest_speed, CHECK_INTERVAL, progress, "rest",
                                   grains)
    p = sim.particles
    x, r = p.position[: p.count].copy(), p.radius[: p.count].copy()
    fit = heap_angle(x, r, directions=config.directions, bin_width=config.min_diameter + config.max_diameter)
    rho = np.hypot(x[:, 0], x[:, 1])
    return CylinderLiftResult(
        angle=fit.angle, angle_std=fit.angle_std, particles=int(p.count), particles_lost=int(sim.lost_count),
        column_height=column_height, column_packing=column_packing, heap_height=fit.heap_height,
        heap_foot_radius=float(np.percentile(rho, 99.0)), lift_time=lift_time, simulated_time=sim.time,
        wall_seconds=_time.perf_counter() - wall0, parameters=params.to_dict(), config=asdict(config),
        mode=mode, fit=fit, positions=x, radii=r, column_at_rest=column_at_rest, heap_at_rest=heap_at_rest,
        case=case)


def refit_stored(folder: str | Path, low: float = 0.15, high: float = 0.85, command: str | None = None) -> HeapFit:
    """Fit the heap of a stored result (`heap.npz`, `result.json` in `folder`) again with the current
    method; writes `refit.json` and `heap_refit.png` there and returns the fit."""
    from dembody.calibration.plots import plot_heap
    from dembody.io.files import atomic_write_text

    folder = Path(folder)
    stored = json.loads((folder / "result.json").read_text())
    data = np.load(folder / "heap.npz")
    x, r = data["positions"], data["radii"]
    cfg = stored["config"]
    fit = heap_angle(x, r, directions=cfg["directions"], bin_width=cfg["min_diameter"] + cfg["max_diameter"],
                     low=low, high=high)
    out = {"fit": fit.summary(), "angle": fit.angle, "angle_std": fit.angle_std, "low": low, "high": high,
           "stored_angle": stored["angle"], "stored_fit_method": stored["fit"].get("method", "per-direction-window")}
    if command:
        out["command"] = command
    atomic_write_text(folder / "refit.json", json.dumps(out, indent=2) + "\n")

    class _View:  # what plot_heap reads
        pass

    view = _View()
    view.fit, view.positions, view.radii = fit, x, r
    view.parameters, view.particles = stored["parameters"], len(r)
    plot_heap(view, folder / "heap_refit.png")
    return fit
