"""Virtual draw-down test (docs/reference_dissertation.md section 5, Table 4-3): two stacked boxes, an orifice with a
shutter between them; the upper box is weighed while it drains.

The dissertation does not give the rig's dimensions, so this geometry is our choice
(docs/calibration.md, "Draw-down geometry"): both boxes have the same depth D (y) between steel
front and back walls; the upper box (width W_u in x, fill height H) has a slot orifice of width `a`
across its full depth in the middle of its floor, closed by a steel shutter plate that slides out in
+y at 1 m/s after the fill has settled; the lower box (width W_l) stands below with its floor a gap
G below the upper floor. Measured:
- shear angle: the slope of the two wedges left in the upper box (surface = top of the highest
  particle per bin of one mean diameter, fitted between 15 % and 85 % of the wedge height, as for
  the heap, `heap.fit_profile`), mean of the two sides;
- angle of repose in the lower box: the two flanks of the heap there, same fit;
- mass flow [kg/s]: slope of the upper box's mass over time between 20 % and 80 % of the drained mass;
- mass in the lower box [kg] at the end.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from dembody.calibration.common import (
    DT_HALVINGS,
    BulkParameters,
    check_diameters,
    check_stable,
    max_speed,
    mode_config,
    run_with_time_step_fallback,
)
from dembody.calibration.heap import fit_profile
from dembody.engine.simulation import Simulation
from dembody.engine.walls import WallMotion
from dembody.io.build import build_simulation
from dembody.io.case import Case, parse_case
from dembody.studies.result import StudyResult


@dataclass(frozen=True)
class DrawdownConfig:
    """Geometry [m] and run control of the draw-down test (module doc)."""

    upper_width: float = 0.16
    depth: float = 0.06
    fill_height: float = 0.08
    orifice: float = 0.04
    lower_width: float = 0.40
    gap: float = 0.12
    min_diameter: float = 0.0025
    max_diameter: float = 0.006
    packing_fraction: float = 0.6
    insertion_fraction: float = 0.28
    shutter_speed: float = 1.0
    dt: float = 5e-5
    settle_min: float = 0.3
    settle_max: float = 1.0
    rest_speed: float = 0.02
    flow_max: float = 6.0
    sample_interval: float = 0.01
    seed: int = 1

    def __post_init__(self) -> None:
        check_diameters(self.min_diameter, self.max_diameter)
        for name in ("upper_width", "depth", "fill_height", "orifice", "lower_width", "gap"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} = {getattr(self, name)} is invalid; allowed: > 0 m")
        for name in ("dt", "shutter_speed", "settle_max", "rest_speed", "flow_max", "sample_interval"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} = {getattr(self, name)} is invalid; allowed: > 0")
        if not self.orifice >= 3 * self.max_diameter:
            raise ValueError(f"orifice = {self.orifice} m is invalid; allowed: >= 3 particle diameters "
                             f"({3 * self.max_diameter:.4g} m), smaller ones jam")
        if not self.orifice < self.upper_width - 4 * self.max_diameter:
            raise ValueError(f"orifice = {self.orifice} m is invalid; allowed: < upper_width - 4 diameters "
                             f"({self.upper_width - 4 * self.max_diameter:.4g} m)")
        if not self.depth >= 6 * self.max_diameter:
            raise ValueError(f"depth = {self.depth} m is invalid; allowed: >= 6 particle diameters "
                             f"({6 * self.max_diameter:.4g} m)")
        if not self.lower_width >= self.upper_width:
            raise ValueError(f"lower_width = {self.lower_width} m is invalid; allowed: >= upper_width "
                             f"{self.upper_width} m")


MODES: dict[str, DrawdownConfig] = {
    "full": DrawdownConfig(),
    "quick": DrawdownConfig(upper_width=0.08, depth=0.032, fill_height=0.05, orifice=0.024, lower_width=0.2,
                            gap=0.07, min_diameter=0.004, max_diameter=0.004, settle_min=0.15, settle_max=0.4,
                            flow_max=2.0, rest_speed=0.03),
}


def config_for(mode: str, **changes) -> DrawdownConfig:
    """The preset of `mode` ('quick', 'full') with fields changed."""
    return mode_config(MODES, mode, changes)


@dataclass
class DrawdownResult(StudyResult):
    """Draw-down outcome: shear angle in the upper box [deg] (per side), angle of repose in the lower
    box [deg] (per flank), mass flow [kg/s], masses [kg], the upper box's mass history, run facts.
    `save` writes result.json, state.npz (final positions and radii) and drawdown.png."""

    plot_file = "drawdown.png"
    array_file = "state.npz"
    array_fields = ("positions", "radii")

    shear_angle: float
    shear_angles: list[float]
    lower_angle: float
    lower_angles: list[float]
    mass_flow: float
    mass_lower: float
    mass_initial: float
    mass_left_upper: float
    particles: int
    particles_lost: int
    simulated_time: float
    wall_seconds: float
    parameters: dict
    config: dict
    mode: str
    history: list[tuple[float, float]] = field(repr=False)
    positions: np.ndarray = field(repr=False)
    radii: np.ndarray = field(repr=False)
    dt_attempts: list = field(default_factory=list)  # [{"dt": s, "unstable": reason or None}], the last one ran
    case: Case | None = field(default=None, repr=False)  # the case of the run (the last attempt)

    def plot(self, path: str | Path) -> Path:
        """Side view of the final state (x-z) and the upper box's mass over time."""
        from dembody.calibration.plots import plot_drawdown

        return plot_drawdown(self, path)


def drawdown_case(params: BulkParameters, config: DrawdownConfig) -> Case:
    """The case of the filled, unsettled rig (module doc). The shutter's motion starts at infinity
    (the study opens it when the fill has settled); `time.end` is an upper bound: the longest
    settling and the longest flow."""
    c = config
    z_u = c.gap
    region_h = c.fill_height * c.packing_fraction / c.insertion_fraction
    top = z_u + region_h + 2 * c.max_diameter
    hw, hd, hl = 0.5 * c.upper_width, 0.5 * c.depth, 0.5 * c.lower_width
    ex, ey, ez = (1, 0, 0), (0, 1, 0), (0, 0, 1)
    plate_floor = 0.5 * (c.upper_width - c.orifice)

    def plate(name, center, normal, u_axis, size_u, size_v, motion=None):
        wall = {"type": "rectangle", "name": name, "material": "steel", "center": center, "normal": normal,
                "u_axis": u_axis, "size_u": size_u, "size_v": size_v}
        return {**wall, "motion": motion} if motion else wall

    walls = [
        # Upper box: side walls, front/back, floor either side of the slot, the shutter in the slot.
        plate("upper_left", (-hw, 0, z_u + 0.5 * (top - z_u)), ex, ey, c.depth, top - z_u),
        plate("upper_right", (hw, 0, z_u + 0.5 * (top - z_u)), ex, ey, c.depth, top - z_u),
        plate("upper_front", (0, -hd, z_u + 0.5 * (top - z_u)), ey, ez, top - z_u, c.upper_width),
        plate("upper_back", (0, hd, z_u + 0.5 * (top - z_u)), ey, ez, top - z_u, c.upper_width),
        plate("upper_floor_l", (-hw + 0.5 * plate_floor, 0, z_u), ez, ex, plate_floor, c.depth),
        plate("upper_floor_r", (hw - 0.5 * plate_floor, 0, z_u), ez, ex, plate_floor, c.depth),
        plate("shutter", (0, 0, z_u), ez, ex, c.orifice, c.depth,
              motion={"velocity": (0.0, c.shutter_speed, 0.0), "start": math.inf}),
        # Lower box.
        {"type": "plane", "name": "lower_floor", "material": "steel", "point": (0, 0, 0), "normal": ez},
        plate("lower_left", (-hl, 0, 0.5 * z_u), ex, ey, c.depth, z_u),
        plate("lower_right", (hl, 0, 0.5 * z_u), ex, ey, c.depth, z_u),
        plate("lower_front", (0, -hd, 0.5 * z_u), ey, ez, z_u, c.lower_width),
        plate("lower_back", (0, hd, 0.5 * z_u), ey, ez, z_u, c.lower_width),
    ]
    m = 0.02 * c.max_diameter
    area_fill = c.upper_width * c.depth
    return parse_case({
        "name": "drawdown",
        "description": "virtual draw-down test (shear angle, mass flow, angle of repose below)",
        "domain": {"min": (-hl - 0.02, -hd - 0.02, -0.05), "max": (hl + 0.02, hd + 0.02, top + 0.2)},
        **params.case_part(),
        "walls": walls,
        "particles": [{"material": "pvc",
                       "size": {"distribution": "uniform", "min_diameter": c.min_diameter,
                                "max_diameter": c.max_diameter},
                       "region": {"type": "box", "min": (-hw + m, -hd + m, z_u + m), "max": (hw - m, hd - m, z_u + region_h)},
                       "mass": c.packing_fraction * area_fill * c.fill_height * params.density, "seed": c.seed}],
        "time": {"step": c.dt, "end": c.settle_max + c.flow_max, "allow_unsafe_step": True},
    }, "draw-down")


def _simulation_of(case: Case) -> tuple[Simulation, WallMotion, float]:
    sim = build_simulation(case)
    z_u = next(w.center[2] for w in sim.walls_spec if w.name == "shutter")
    return sim, next(w.motion for w in sim.walls_spec if w.name == "shutter"), z_u


def build_drawdown(params: BulkParameters, config: DrawdownConfig) -> tuple[Simulation, WallMotion, float]:
    """The filled, unsettled rig (`drawdown_case`); returns (simulation, shutter motion, upper floor
    height [m])."""
    return _simulation_of(drawdown_case(params, config))


def _upper_mass(sim: Simulation, z_u: float) -> float:
    p = sim.particles
    return float(p.mass[p.position[:, 2] > z_u].sum())


def _two_sided(x: np.ndarray, top: np.ndarray, center: float, half: float, bin_width: float,
               outward_down: bool) -> list[float]:
    """Angles [deg] of the two sides of a profile along x around `center` (half-width `half`).
    outward_down: the surface falls away from the centre (heap); otherwise it rises (wedges)."""
    angles = []
    for side in (-1.0, 1.0):
        s = side * (x - center)
        sel = (s >= 0) & (s <= half)
        if sel.sum() < 3:
            continue
        coord = s[sel] if outward_down else half - s[sel]
        nb = max(1, int(math.ceil(half / bin_width)))
        b = np.minimum((coord / bin_width).astype(int), nb - 1)
        h = np.full(nb, -np.inf)
        np.maximum.at(h, b, top[sel])
        h[~np.isfinite(h)] = np.nan
        if np.all(np.isnan(h)):
            continue
        res = fit_profile((np.arange(nb) + 0.5) * bin_width, h, float(np.nanmax(h)))
        if res is not None:
            angles.append(res[0])
    return angles


def run_drawdown(params: BulkParameters | None = None, mode: str = "quick", config: DrawdownConfig | None = None,
                 progress: Callable[[str, float], None] | None = None,
                 dt_halvings: int = DT_HALVINGS) -> DrawdownResult:
    """Run the draw-down test (module doc) with `params` (default: the calibrated PVC set). A run
    that blows up (loses more than 1 % of its grains) starts again at half the time step, up to
    `dt_halvings` times; `result.dt_attempts` lists the steps tried."""
    params = params or BulkParameters()
    c = config or config_for(mode)
    wall0 = _time.perf_counter()
    result = run_with_time_step_fallback(lambda cfg, _last: _run_drawdown_once(params, mode, cfg, progress), c,
                                         dt_halvings)
    result.wall_seconds = _time.perf_counter() - wall0
    return result


def _run_drawdown_once(params: BulkParameters, mode: str, c: DrawdownConfig,
                       progress: Callable[[str, float], None] | None) -> DrawdownResult:
    wall0 = _time.perf_counter()
    case = drawdown_case(params, c)
    sim, shutter, z_u = _simulation_of(case)
    grains = int(sim.particles.count)
    chunk = max(1, int(round(0.02 / sim.dt)))
    t0 = sim.time
    while sim.time - t0 < c.settle_max:
        sim.step(chunk)
        check_stable(sim, grains)
        if progress:
            progress("settle", sim.time)
        if sim.time - t0 >= c.settle_min and max_speed(sim) < c.rest_speed:
            break
    m0 = _upper_mass(sim, z_u)
    shutter.start = sim.time
    shutter.end = sim.time + (c.depth + 0.01) / c.shutter_speed
    t_open = sim.time
    history = [(0.0, m0)]
    sample = max(1, int(round(c.sample_interval / sim.dt)))
    still = 0.0
    while sim.time - t_open < c.flow_max:
        sim.step(sample)
        check_stable(sim, grains)
        history.append((sim.time - t_open, _upper_mass(sim, z_u)))
        if progress and len(history) % 10 == 0:
            progress("flow", sim.time)
        if sim.time - t_open > 0.2 and max_speed(sim) < c.rest_speed:
            still += c.sample_interval
            if still >= 0.1:
                break
        else:
            still = 0.0
    t = np.array([h[0] for h in history])
    m = np.array([h[1] for h in history])
    drained = m0 - m
    total = drained[-1]
    window = (drained >= 0.2 * total) & (drained <= 0.8 * total)
    mass_flow = float(-np.polyfit(t[window], m[window], 1)[0]) if window.sum() >= 3 else float("nan")
    p = sim.particles
    x, r = p.position[: p.count].copy(), p.radius[: p.count].copy()
    top = x[:, 2] + r
    bin_width = c.min_diameter + c.max_diameter
    up = x[:, 2] > z_u
    shear = _two_sided(x[up, 0], top[up] - z_u, 0.0, 0.5 * c.upper_width, 0.5 * bin_width, outward_down=False)
    low = ~up
    lower = _two_sided(x[low, 0], top[low], 0.0, 0.5 * c.lower_width, bin_width, outward_down=True)
    return DrawdownResult(
        shear_angle=float(np.mean(shear)) if shear else float("nan"), shear_angles=shear,
        lower_angle=float(np.mean(lower)) if lower else float("nan"), lower_angles=lower,
        mass_flow=mass_flow, mass_lower=float(p.mass[: p.count][low].sum()), mass_initial=m0,
        mass_left_upper=float(m[-1]), particles=int(p.count), particles_lost=int(sim.lost_count),
        simulated_time=sim.time, wall_seconds=_time.perf_counter() - wall0, parameters=params.to_dict(),
        config=asdict(c), mode=mode, history=[(float(a), float(b)) for a, b in history], positions=x, radii=r,
        case=case)
