"""Virtual rotating trough with a fixed blade (docs/reference_dissertation.md section 5, Fig. 4-18).

An annular steel trough of outer diameter 1000 mm (channel width `width`, inner radius
0.5 m - width) turns about the vertical axis and carries the bulk on a circle against a fixed steel
blade spanning the channel at azimuth 0 (1 mm above the floor). The trough floor is a rotating
plane spinning about the vertical axis (a turntable: an analytic plane with a spin about its
normal), its inner and outer walls are analytic cylinders spinning with it; the blade is a fixed mesh body, so the force on it is its body load.
Turning sense: the floor moves towards the blade from the positive-azimuth side, so the bulk piles
up there. For each speed [rpm] the run goes on for `run_time` [s]; over the second half we record
- the blade force [N] (mean body load; its component normal to the blade and its magnitude),
- the dynamic angle of repose [deg]: the pile's surface height along the arc length s = r theta
  from the blade (top of the highest particle per bin of one mean diameter, fitted between 15 % and
  85 % of the pile height as for the heap, `heap.fit_profile`), mean over the samples.
The dissertation measured up to 20 rpm and simulated 25 and 30 rpm; both grow linearly with speed.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from dembody.calibration.common import BulkParameters, check_diameters, mode_config
from dembody.calibration.heap import fit_profile
from dembody.engine.simulation import Simulation
from dembody.geometry.mesh import plate
from dembody.io.build import build_simulation
from dembody.io.case import Case, parse_case
from dembody.studies.common import mesh_entry
from dembody.studies.result import StudyResult, json_safe

OUTER_RADIUS = 0.5  # m, the 1000 mm trough


@dataclass(frozen=True)
class TroughConfig:
    """Geometry [m], bulk and run control of the trough test (module doc). `speeds` [rpm]."""

    width: float = 0.1
    wall_height: float = 0.12
    fill_length: float = 0.16
    count: int = 5000
    min_diameter: float = 0.0025
    max_diameter: float = 0.006
    speeds: tuple[float, ...] = (5.0, 10.0, 15.0, 20.0, 25.0, 30.0)
    run_time: float = 2.0
    sample_interval: float = 0.05
    dt: float = 5e-5
    seed: int = 1

    def __post_init__(self) -> None:
        check_diameters(self.min_diameter, self.max_diameter)
        if not (6 * self.max_diameter <= self.width < OUTER_RADIUS):
            raise ValueError(f"width = {self.width} m is invalid; allowed: {6 * self.max_diameter:.4g} ... "
                             f"{OUTER_RADIUS} m (at least 6 particle diameters)")
        if not self.speeds or any(not (0 < s <= 60) for s in self.speeds):
            raise ValueError(f"speeds = {list(self.speeds)} rpm are invalid; allowed: one or more in (0, 60] rpm")
        for name in ("wall_height", "fill_length", "run_time", "sample_interval", "dt"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} = {getattr(self, name)} is invalid; allowed: > 0")
        if self.count < 1:
            raise ValueError(f"count = {self.count} is invalid; allowed: >= 1")


MODES: dict[str, TroughConfig] = {
    "full": TroughConfig(),
    "quick": TroughConfig(width=0.04, wall_height=0.08, fill_length=0.1, count=900, min_diameter=0.004,
                          max_diameter=0.004, speeds=(10.0, 20.0, 30.0), run_time=0.8),
}


def config_for(mode: str, **changes) -> TroughConfig:
    """The preset of `mode` ('quick', 'full') with fields changed."""
    return mode_config(MODES, mode, changes)


@dataclass
class TroughSpeedResult:
    """One speed: rpm, blade force normal to the blade [N] and its magnitude [N], dynamic angle [deg]
    (mean and spread over the samples), pile height [m], samples used."""

    rpm: float
    blade_force: float
    blade_force_magnitude: float
    angle: float
    angle_std: float
    pile_height: float
    samples: int
    particles_lost: int
    wall_seconds: float


@dataclass
class TroughResult(StudyResult):
    """All speeds, linear fits (slope per rpm, intercept) of force and angle, parameters, config.
    `save` writes result.json and trough.png."""

    plot_file = "trough.png"

    speeds: list[TroughSpeedResult]
    force_fit: tuple[float, float]
    angle_fit: tuple[float, float]
    parameters: dict
    config: dict
    mode: str
    positions: np.ndarray = field(repr=False, default=None)
    radii: np.ndarray = field(repr=False, default=None)
    cases: list[Case] = field(repr=False, default_factory=list)  # the case of each speed, in `speeds` order

    @property
    def case(self) -> Case | None:
        """The case of the last speed (the one `positions` come from)."""
        return self.cases[-1] if self.cases else None

    def to_dict(self) -> dict:
        """JSON-ready result (per speed, the fits, parameters, config, mode; no particle arrays)."""
        return json_safe({"speeds": self.speeds, "force_fit_N_per_rpm": list(self.force_fit),
                          "angle_fit_deg_per_rpm": list(self.angle_fit), "parameters": self.parameters,
                          "config": self.config, "mode": self.mode})

    def plot(self, path: str | Path) -> Path:
        """Blade force and dynamic angle over speed."""
        from dembody.calibration.plots import plot_trough

        return plot_trough(self, path)


def trough_case(params: BulkParameters, config: TroughConfig, rpm: float) -> Case:
    """The case of the trough turning at `rpm` with the bulk packed in front of the blade (module
    doc); `time.end` is `run_time`."""
    c = config
    r_in = OUTER_RADIUS - c.width
    omega = -2.0 * math.pi * rpm / 60.0  # clockwise seen from above: the floor runs towards the blade
    gap = 0.001
    blade_mesh = plate(c.width, c.wall_height - gap, (1, 1), name="blade").transformed(
        np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], float), (OUTER_RADIUS - 0.5 * c.width, 0.0,
                                                              gap + 0.5 * (c.wall_height - gap)))
    spin = {"angular_velocity": omega}
    span = OUTER_RADIUS + 0.05
    m = 0.5 * c.max_diameter
    y_hi = c.fill_length
    x_hi = math.sqrt(OUTER_RADIUS ** 2 - y_hi ** 2) - m
    return parse_case({
        "name": "trough",
        "description": f"virtual rotating trough at {rpm:g} rpm with a fixed blade",
        "domain": {"min": (-span, -span, -0.05), "max": (span, span, c.wall_height + 0.3)},
        **params.case_part(),
        "walls": [{"type": "plane", "name": "floor", "material": "steel", "point": (0, 0, 0), "normal": (0, 0, 1),
                   "motion": spin},
                  {"type": "cylinder", "name": "outer_wall", "material": "steel", "point": (0, 0, 0),
                   "axis": (0, 0, 1), "radius": OUTER_RADIUS, "side": "inner", "axial_min": 0.0,
                   "axial_max": c.wall_height, "motion": spin},
                  {"type": "cylinder", "name": "inner_wall", "material": "steel", "point": (0, 0, 0),
                   "axis": (0, 0, 1), "radius": r_in, "side": "outer", "axial_min": 0.0,
                   "axial_max": c.wall_height, "motion": spin}],
        "bodies": [{"name": "blade", "material": "steel", "meshes": [mesh_entry(blade_mesh)],
                    "reference_point": (OUTER_RADIUS - 0.5 * c.width, 0.0, 0.0)}],
        "particles": [{"material": "pvc",
                       "size": {"distribution": "uniform", "min_diameter": c.min_diameter,
                                "max_diameter": c.max_diameter},
                       "region": {"type": "box", "min": (r_in + m, m + gap, m), "max": (x_hi, y_hi, c.wall_height - m)},
                       "count": c.count, "seed": c.seed}],
        "time": {"step": c.dt, "end": c.run_time, "allow_unsafe_step": True},
    }, "trough")


def build_trough(params: BulkParameters, config: TroughConfig, rpm: float) -> Simulation:
    """The trough turning at `rpm` with the bulk packed in front of the blade (`trough_case`)."""
    return build_simulation(trough_case(params, config, rpm))


def pile_angle(positions: np.ndarray, radii: np.ndarray, r_in: float, bin_width: float,
               s_max: float = 0.5) -> tuple[float, float] | None:
    """Angle [deg] and height [m] of the pile in front of the blade (module doc), or None."""
    x = positions
    theta = np.arctan2(x[:, 1], x[:, 0])
    rho = np.hypot(x[:, 0], x[:, 1])
    sel = (theta > 0) & (rho > r_in) & (x[:, 2] > -0.01)
    if sel.sum() < 10:
        return None
    s = rho[sel] * theta[sel]
    nb = max(1, int(math.ceil(s_max / bin_width)))
    b = np.minimum((s / bin_width).astype(int), nb - 1)
    h = np.full(nb, -np.inf)
    np.maximum.at(h, b, x[sel, 2] + radii[sel])
    h[~np.isfinite(h)] = np.nan
    height = float(np.nanmax(h))
    res = fit_profile((np.arange(nb) + 0.5) * bin_width, h, height)
    return (res[0], height) if res is not None else None


def run_trough_speed(params: BulkParameters, config: TroughConfig, rpm: float,
                     progress: Callable[[str, float], None] | None = None
                     ) -> tuple[TroughSpeedResult, Simulation, Case]:
    """One speed (module doc): its result, the simulation at the end and its case."""
    c = config
    wall0 = _time.perf_counter()
    case = trough_case(params, c, rpm)
    sim = build_simulation(case)
    blade_index = [b.name for b in sim.bodies].index("blade")
    sample = max(1, int(round(c.sample_interval / sim.dt)))
    forces, angles, heights = [], [], []
    r_in = OUTER_RADIUS - c.width
    while sim.time < c.run_time - 1e-12:
        sim.step(sample)
        loads = sim.take_mean_body_loads()
        if progress:
            progress(f"{rpm:g} rpm", sim.time)
        if sim.time >= 0.5 * c.run_time:
            forces.append(loads[blade_index, :3].copy())
            p = sim.particles
            res = pile_angle(p.position[: p.count], p.radius[: p.count], r_in, c.min_diameter + c.max_diameter)
            if res is not None:
                angles.append(res[0])
                heights.append(res[1])
    f = np.mean(forces, axis=0) if forces else np.zeros(3)
    return TroughSpeedResult(
        rpm=rpm, blade_force=float(f[1]), blade_force_magnitude=float(np.linalg.norm(f)),
        angle=float(np.mean(angles)) if angles else float("nan"),
        angle_std=float(np.std(angles)) if angles else float("nan"),
        pile_height=float(np.mean(heights)) if heights else float("nan"), samples=len(angles),
        particles_lost=int(sim.lost_count), wall_seconds=_time.perf_counter() - wall0), sim, case


def run_trough(params: BulkParameters | None = None, mode: str = "quick", config: TroughConfig | None = None,
               progress: Callable[[str, float], None] | None = None) -> TroughResult:
    """All speeds of the trough test; linear fits of blade force and dynamic angle over rpm."""
    params = params or BulkParameters()
    c = config or config_for(mode)
    results, cases = [], []
    sim = None
    for rpm in c.speeds:
        res, sim, case = run_trough_speed(params, c, rpm, progress)
        results.append(res)
        cases.append(case)
    rpm = np.array([r.rpm for r in results])

    def fit(values):
        v = np.array(values, float)
        ok = np.isfinite(v)
        if ok.sum() < 2:
            return (float("nan"), float("nan"))
        k, b = np.polyfit(rpm[ok], v[ok], 1)
        return (float(k), float(b))

    p = sim.particles
    return TroughResult(speeds=results, force_fit=fit([r.blade_force for r in results]),
                        angle_fit=fit([r.angle for r in results]), parameters=params.to_dict(),
                        config={k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(c).items()},
                        mode=mode, positions=p.position[: p.count].copy(), radii=p.radius[: p.count].copy(),
                        cases=cases)
