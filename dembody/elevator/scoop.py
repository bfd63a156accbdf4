"""The coupled boot run: the bucket elevator scooping PVC in the boot (issue 18; dissertation
section 5.2.3, Table 5-2 / 5-3, Fig. 5-24 to 5-30; docs/elevator_scooping.md).

One run = one case of Table 5-2: belt speed, feed mass flow, feed side, cohesion. What runs:
- the bucket-belt machine (`MachineBucketBelt`, all 89 buckets, k = 4e5 N m/rad) coupled every DEM
  step through `CoupledSimulation`; every bucket body carries the bucket mesh;
- the boot housing of `dembody.elevator.boot` as one static mesh body, its side walls as planes, the
  belt's outer face as analytic walls moving at the belt speed (`Boot.belt_band_walls`);
- PVC grains (coarse-grained by `coarse_grain`, `dembody.particles.coarse_grain`) fed from the box
  above the chute at the mass flow, down the chute's direction;
- removal: grains above the removal height on the loaded strand's side are removed and counted to
  the bucket they ride in (`scooping.assign_to_buckets`), grains leaving the housing elsewhere are
  counted as removed elsewhere;
- per bucket pass through the boot: the mean contact force on the bucket over each sample interval
  and its joint velocity, from s = -0.5 to 1.5 m, give `scooping.bucket_measures` once its grains
  are counted; the steady-state test runs over the finished passes in order.
Checkpoints (`checkpoint.npz` in the run folder) hold the coupled simulation and the study's own
bookkeeping, so a stopped run resumes exactly where it stopped.
"""

from __future__ import annotations

import io
import json
import math
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Literal

import numpy as np
from pydantic import Field, model_validator

from dembody.elevator import scooping
from dembody.elevator.boot import Boot, BootParams, build_boot
from dembody.elevator.boot import outside_convex as _outside_convex
from dembody.elevator.bucket_belt import BucketBeltParams, MachineBucketBelt
from dembody.elevator.coupled_belt import COUPLED_BUCKET_GEOMETRY
from dembody.elevator.trajectory import BOOT_SHAPES, Trajectory, boot_trajectory
from dembody.geometry.bucket import BucketGeometry
from dembody.io.schema import Strict
from dembody.particles.coarse_grain import MAX_FACTOR, CoarseGrain
from dembody.studies.common import mesh_entry, pvc_steel_case_part

#: Table 5-2: belt speed [m/s] -> feed mass flow [kg/s] (about 0.3 kg offered per bucket).
TABLE_5_2_MASS_FLOW = {0.53: 1.15, 1.19: 2.59, 2.12: 4.6, 4.22: 9.15}
#: Table 5-3 (4.22 m/s): (feed, cohesion) -> W_S,bucket [J], F_H [N], m0 [kg], W_SS,bucket [J/kg],
#: W_S,mean [J], W_SS,mean [J/kg].
TABLE_5_3 = {
    ("loaded", "none"): {"work_j": 21.24, "lifting_resistance_n": 3.28, "carried_mass_kg": 0.34,
                         "specific_work_j_per_kg": 62.47, "work_mean_j": 22.84, "wss_mean_j_per_kg": 63.16},
    ("return", "none"): {"work_j": 21.62, "lifting_resistance_n": 4.05, "carried_mass_kg": 0.41,
                         "specific_work_j_per_kg": 52.73, "work_mean_j": 18.19, "wss_mean_j_per_kg": 51.96},
    ("loaded", "high"): {"work_j": 13.02, "lifting_resistance_n": 1.35, "carried_mass_kg": 0.14,
                         "specific_work_j_per_kg": 93.00, "work_mean_j": 12.46, "wss_mean_j_per_kg": 97.78},
    ("return", "high"): {"work_j": 10.38, "lifting_resistance_n": 5.33, "carried_mass_kg": 0.57,
                         "specific_work_j_per_kg": 18.21, "work_mean_j": 15.42, "wss_mean_j_per_kg": 19.59},
}
COHESION_ENERGY_DENSITY = {"none": 0.0, "high": 1.5e5}   # J/m^3, SJKR (section 5.2.3)
REAL_GRAIN_DIAMETERS_M = (0.0025, 0.006)                 # PVC, simulated range (Table 4-2)
BUCKET_MESHES = {"coarse": COUPLED_BUCKET_GEOMETRY, "fine": BucketGeometry()}   # 512 / 2372 triangles
FINISH_AFTER_M = 0.35     # a pass is measured once its joint is this far past the range end (grains counted)
CHECKPOINT_FILE = "checkpoint.npz"


def table_mass_flow(speed_m_per_s: float) -> float:
    """The Table 5-2 mass flow [kg/s] of a Table 5-2 speed [m/s]; other speeds: 0.3 kg per bucket
    offered, m = 0.3 kg * v / pitch (what the table's rows follow within 6 %)."""
    for v, m in TABLE_5_2_MASS_FLOW.items():
        if abs(v - speed_m_per_s) < 1e-9:
            return m
    return 0.3 * speed_m_per_s / BucketBeltParams().pitch_m


class ScoopSpec(Strict):
    """One scooping run (the `scoop:` section of a scoop case file; SI units)."""

    speed_m_per_s: float = Field(4.22, gt=0, le=10.0, description="belt speed [m/s]")
    feed: Literal["return", "loaded"] = "return"
    cohesion: Literal["none", "high"] = "none"
    mass_flow_kg_per_s: float | None = Field(None, ge=0, le=100.0, description="None: Table 5-2 at the speed; 0: no feed")
    initial_bed_kg: float = Field(0.0, ge=0, le=200.0, description="grains packed loosely in the boot's floor at t = 0 [kg]")
    coarse_grain: float = Field(2.0, ge=1.0, le=MAX_FACTOR, description="grain scale factor F")
    cohesion_scaling: Literal["stress", "bond"] = Field("stress", description="coarse-grained cohesion: 'stress' "
                                                        "keeps k, 'bond' scales it by F (particles.coarse_grain)")
    time_step_s: float | None = Field(None, gt=0, le=1e-3, description="None: what the engine's check suggests")
    end_time_s: float = Field(6.0, gt=0, le=600.0, description="simulated time at most [s]")
    until_steady: bool = False
    steady_window: int = Field(scooping.STEADY_WINDOW, ge=2, le=200)
    steady_rel_tol: float = Field(scooping.STEADY_REL_TOL, gt=0, lt=1)
    bucket_mesh: Literal["coarse", "fine"] = "coarse"
    friction_convention: Literal["dembody", "liggghts"] = "dembody"
    sample_interval_s: float = Field(5e-4, gt=0, le=0.01, description="force sampling of the buckets [s]")
    checkpoint_every_s: float = Field(0.1, gt=0, le=600.0, description="simulated time between checkpoints [s]")
    seed: int = Field(1, ge=0, le=2**31 - 1)
    threads: int | None = Field(None, ge=1, le=4096)
    allow_unsafe_time_step: bool = False
    boot: dict[str, float] = Field(default_factory=dict, description="BootParams fields to change (SI)")
    boot_shape: Literal[BOOT_SHAPES] = Field("circle", description="belt line at the tail: the drum or a clothoid "
                                                                   "boot of chapter 6")
    tau_deg: float | None = Field(None, description="tangent angle of each clothoid [deg] (boot_shape clothoid)")
    apex_radius_m: float | None = Field(None, description="radius at the apex of a clothoid boot [m] (default r_T)")

    @model_validator(mode="after")
    def _sample_fits_step(self) -> "ScoopSpec":
        if self.time_step_s is not None and self.sample_interval_s < self.time_step_s:
            raise ValueError(f"sample_interval_s = {self.sample_interval_s} s is below the time step "
                             f"{self.time_step_s} s; allowed: >= the time step")
        self.trajectory()   # the boot shape's own checks (tau, radius), before anything runs
        return self

    def trajectory(self) -> Trajectory:
        """The belt line of `boot_shape` (`trajectory.boot_trajectory`), the circle's belt length."""
        p = BucketBeltParams()
        return boot_trajectory(self.boot_shape, p.pitch_radius_m, p.axis_distance_m, self.tau_deg, self.apex_radius_m)

    def max_impact_speed(self) -> float:
        """Largest relative impact speed [m/s] for the time-step check: a bucket meeting a grain that
        comes down the chute head-on, v + 2 m/s (the feed arrives at 1.7 m/s), at least 3 m/s."""
        return max(self.speed_m_per_s + 2.0, 3.0)

    def mass_flow(self) -> float:
        """Feed mass flow [kg/s]."""
        return self.mass_flow_kg_per_s if self.mass_flow_kg_per_s is not None else table_mass_flow(self.speed_m_per_s)

    def time_step(self) -> float:
        """DEM time step [s]: `time_step_s`, or `default_time_step(self)`."""
        return self.time_step_s if self.time_step_s is not None else default_time_step(self)

    def coarse_grain_law(self) -> CoarseGrain:
        """The coarse-graining law of the run (factor and cohesion scaling)."""
        return CoarseGrain(self.coarse_grain, self.cohesion_scaling)

    def grain_diameters(self) -> tuple[float, float]:
        """(min, max) parcel diameter [m]."""
        cg = CoarseGrain(self.coarse_grain)
        return cg.diameter(REAL_GRAIN_DIAMETERS_M[0]), cg.diameter(REAL_GRAIN_DIAMETERS_M[1])

    def label(self) -> str:
        """Short name of the case, e.g. v4.22_return_none."""
        shape = "" if self.boot_shape == "circle" else f"_{self.boot_shape}"
        if self.tau_deg is not None and self.boot_shape == "clothoid":
            shape += f"_tau{self.tau_deg:g}"
        if self.apex_radius_m is not None:
            shape += f"_R{self.apex_radius_m:g}"
        bond = "_bond" if self.cohesion_scaling == "bond" and self.cohesion != "none" else ""
        extra = "" if self.friction_convention == "dembody" else f"_{self.friction_convention}"
        extra += "" if self.coarse_grain == 2.0 else f"_F{self.coarse_grain:g}"
        extra += "" if self.time_step_s is None else f"_dt{self.time_step_s:g}"
        return f"v{self.speed_m_per_s:g}_{self.feed}_{self.cohesion}{bond}{shape}{extra}"


def pvc_fields(spec: ScoopSpec) -> dict | None:
    """The PVC fields a case changes (the cohesion energy density of 'high', coarse-grained by the
    spec's law [J/m^3]), None for the calibrated cohesionless PVC."""
    if spec.cohesion == "none":
        return None
    k = spec.coarse_grain_law().cohesion_energy_density(COHESION_ENERGY_DENSITY[spec.cohesion])
    return {"cohesion_energy_density": k}


def default_time_step(spec: ScoopSpec) -> float:
    """The step [s] the engine's time-step check suggests for the parcels of `spec`
    (`default_time_step_for` at its parcel sizes, cohesion, friction convention and impact speed)."""
    pvc = pvc_fields(spec)
    return default_time_step_for(*spec.grain_diameters(), spec.max_impact_speed(), pvc=pvc,
                                 friction_convention=spec.friction_convention)


def default_time_step_for(d_min: float, d_max: float, max_impact_speed: float, pvc: dict | None = None,
                          friction_convention: str = "dembody") -> float:
    """The step [s] the engine's time-step check suggests (`physics.timestep.suggested_time_step`:
    0.4 x Rayleigh time, 0.2 x the shortest contact, the sticking tangential mode's limit, for grain
    and wall contacts at `max_impact_speed` [m/s]) for PVC parcels of d_min ... d_max [m] (pvc: PVC
    fields changed) on steel, rounded down to two digits: coarse parcels allow a proportionally
    larger step. Found on a probe of two grains and a steel wall."""
    from dembody.io.build import build_simulation
    from dembody.io.case import parse_case
    from dembody.physics.timestep import suggested_time_step

    probe = build_simulation(parse_case({
        "domain": {"min": [-1, -1, -1], "max": [1, 1, 1]},
        **pvc_steel_case_part(pvc=pvc, friction_convention=friction_convention),
        "spheres": [{"material": "pvc", "position": [-0.5, 0, 0], "diameter": d_min},
                    {"material": "pvc", "position": [0.5, 0, 0], "diameter": d_max}],
        "walls": [{"type": "plane", "material": "steel", "point": [0, 0, -0.9], "normal": [0, 0, 1]}],
        "time": {"step": 1e-6, "end": 1.0, "max_impact_speed": max_impact_speed}}, "time-step probe"))
    rayleigh, contact = probe.time_step_estimates()
    suggested = suggested_time_step(rayleigh, contact, probe.sticking_critical_step())
    exponent = math.floor(math.log10(suggested)) - 1
    return math.floor(suggested / 10.0 ** exponent) / 10.0 ** -exponent


#: --quick: coarse parcels (F = 3: 7.5-18 mm), a 4 kg bed in the boot at the start so the first
#: buckets scoop at once, 0.8 s at 4.22 m/s (a few buckets measured): a first look in minutes, not a result.
QUICK = {"coarse_grain": 3.0, "end_time_s": 0.8, "speed_m_per_s": 4.22, "initial_bed_kg": 4.0}
FEED_BOX_LENGTH_M, FEED_BOX_HEIGHT_M = 0.08, 0.15   # holds a 9.15 kg/s batch at 17 % solid fraction
CHUTE_OPENING_M = 0.20    # the default 0.1 m outlet let through about 5 kg/s of F = 2 parcels; the stream piled up


def boot_params_for(spec: ScoopSpec) -> BootParams:
    """The default boot with the feed side of `spec`, a feed box of 80 x 163 x 150 mm and a chute
    opening of 0.2 m (with the default 60 x 60 mm box and 0.1 m opening the feed fell behind to
    4-5 kg/s: the box could not take a 9.15 kg/s batch of coarse parcels and the stream piled up in
    the chute: a slot of 0.1 m passes about 9 kg/s by Beverloo, less through a side wall); clearances
    and gaps raised to keep 5 (walls) and 2 (chute gap) of the largest parcels, as for the real 6 mm
    grains."""
    from dataclasses import fields, replace

    d_max = spec.grain_diameters()[1]
    known = {f.name for f in fields(BootParams)} - {"feed_side", "bucket"}
    unknown = sorted(set(spec.boot) - known)
    if unknown:
        raise ValueError(f"scoop.boot: {', '.join(unknown)} is not a boot dimension; allowed: {', '.join(sorted(known))}")
    base = BootParams(feed_side=spec.feed)
    params = replace(base, wall_clearance_m=max(base.wall_clearance_m, 5 * d_max),
                   floor_clearance_m=max(base.floor_clearance_m, 5 * d_max),
                   min_chute_gap_m=max(base.min_chute_gap_m, 2 * d_max),
                   feed_box_gap_m=max(base.feed_box_gap_m, d_max),
                   feed_box_length_m=max(FEED_BOX_LENGTH_M, 4 * d_max),
                   feed_box_height_m=max(FEED_BOX_HEIGHT_M, 4 * d_max),
                   chute_opening_m=max(base.chute_opening_m, CHUTE_OPENING_M))
    return replace(params, **spec.boot)


@dataclass
class ScoopSetup:
    """What `build_scoop` made: the case, the boot, the machine, the coupled simulation."""

    spec: ScoopSpec
    case: object
    boot: Boot
    machine: MachineBucketBelt
    coupled: object
    bucket_rows: np.ndarray       # simulation body rows of bucket_000 ...


def scoop_case(spec: ScoopSpec, boot: Boot, machine: MachineBucketBelt):
    """The dembody `Case` of one scooping run (bodies posed as the machine is now)."""
    from dembody.io.case import parse_case

    geometry = BUCKET_MESHES[spec.bucket_mesh]
    v = spec.speed_m_per_s
    d_min, d_max = spec.grain_diameters()
    lo, hi = boot.bounds(margin=0.02)
    bodies = [{"name": b.name, "material": b.material, "meshes": [mesh_entry(m) for m in b.meshes],
               "position": b.position.tolist(), "quaternion": b.quaternion.tolist(),
               "velocity": b.velocity.tolist(), "angular_velocity": b.angular_velocity.tolist()}
              for b in machine.bucket_bodies(geometry)]
    bodies.append({"name": "boot_housing", "material": "steel", "meshes": [mesh_entry(boot.housing_mesh())]})
    walls = []
    for w in boot.side_walls("steel"):
        walls.append({"type": "plane", "name": w.name, "material": w.material, "point": list(w.point),
                      "normal": list(w.normal)})
    circular = boot.is_circular()
    if not circular:   # a clothoid boot: the band as a conveyor mesh that follows the belt line
        bodies.append({"name": "belt_band", "material": "steel", "meshes": [mesh_entry(boot.belt_band_mesh(v))]})
    for w in (boot.belt_band_walls(v, "steel") if circular else []):
        if hasattr(w, "size_u"):
            walls.append({"type": "rectangle", "name": w.name, "material": w.material, "center": list(w.center),
                          "normal": list(w.normal), "u_axis": list(w.u_axis), "size_u": w.size_u,
                          "size_v": w.size_v, "motion": {"surface_velocity": list(w.motion.surface_velocity)}})
        else:
            walls.append({"type": "cylinder", "name": w.name, "material": w.material, "point": list(w.point),
                          "axis": list(w.axis), "radius": w.radius, "side": w.side, "axial_min": w.axial_min,
                          "axial_max": w.axial_max, "motion": {"angular_velocity": w.motion.angular_velocity}})
    feed = boot.feed_region(spec.mass_flow(), belt_speed_m_per_s=v)
    lifted_lo = np.array([lo[0] - 1.0, lo[1] - 1.0, boot.removal_height_m])
    lifted_hi = np.array([hi[0] + 1.0, hi[1] + 1.0, hi[2] + 1.0])
    if boot.loaded_sign < 0:
        lifted_hi[0] = 0.0
    else:
        lifted_lo[0] = 0.0
    pvc = pvc_fields(spec)
    return parse_case({
        "name": f"scoop_{spec.label()}",
        "description": f"boot scooping: {spec.speed_m_per_s} m/s, feed {spec.feed}, cohesion {spec.cohesion}, "
                       f"{spec.mass_flow():.4g} kg/s, coarse grain {spec.coarse_grain:g}",
        "domain": {"min": lo.tolist(), "max": hi.tolist()},
        **pvc_steel_case_part(pvc=pvc, friction_convention=spec.friction_convention),
        "bodies": bodies,
        "walls": walls,
        "insertions": [{"name": "feed", "material": "pvc",
                        "size": {"distribution": "uniform", "min_diameter": d_min, "max_diameter": d_max},
                        "region": {"type": "box", "min": list(feed.lower), "max": list(feed.upper)},
                        "mass_flow": feed.mass_flow_kg_per_s, "velocity": list(feed.velocity), "seed": spec.seed}]
                      if feed.mass_flow_kg_per_s > 0 else [],
        # removed at the rebuilds motion triggers: grains cross the removal height nearly every step
        "deletion": [{"name": "lifted", "region": {"type": "box", "min": lifted_lo.tolist(), "max": lifted_hi.tolist()},
                      "remove_at": "rebuild"}],
        "time": {"step": spec.time_step(), "end": spec.end_time_s, "max_impact_speed": spec.max_impact_speed(),
                 "allow_unsafe_step": spec.allow_unsafe_time_step},
        # a wider skin than the engine's 0.4 r_max: fewer rebuilds of the stirred bed (-9 % wall time at
        # 31,600 grains, measured side by side; 1.0 r_max gains nothing more)
        "neighbour": {"skin": 0.7 * 0.5 * d_max},
        "threads": spec.threads,
    }, "scoop case")


def build_scoop(spec: ScoopSpec, cull_far_bodies: bool = True) -> ScoopSetup:
    """Boot, machine, case and coupled simulation of `spec` (checked before anything runs);
    `cull_far_bodies`: buckets out of the particles' reach are neither posed nor binned each step
    (`BodyMeshes.cull_far_bodies`; the same results, bit for bit)."""
    from dembody.coupling import CoupledSimulation
    from dembody.io.build import build_simulation

    trajectory = spec.trajectory()
    boot = build_boot(boot_params_for(spec), trajectory)
    machine = MachineBucketBelt(BucketBeltParams(belt_speed_m_per_s=spec.speed_m_per_s), trajectory)
    case = scoop_case(spec, boot, machine)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the feed check warned in scoop_case already
        sim = build_simulation(case)
    for region in sim.deletion_regions:
        region.log = []
    sim.meshes.cull_far_bodies = cull_far_bodies   # most buckets are far from the boot: not posed or binned
    coupled = CoupledSimulation(sim, machine)
    names = [b.name for b in sim.bodies]
    rows = np.array([names.index(n) for n in machine.body_names()], np.int64)
    return ScoopSetup(spec, case, boot, machine, coupled, rows)


# ------------------------------------------------------------------------------ bookkeeping
@dataclass
class PassRecord:
    """Samples of one bucket's pass through the measured range."""

    bucket: int
    start_time_s: float
    s: list = field(default_factory=list)
    force: list = field(default_factory=list)
    velocity: list = field(default_factory=list)
    carried_kg: float = 0.0
    carried_count: int = 0


class ScoopRun:
    """A scooping run in steps: `advance(seconds)`, `state_dict` / `load_state_dict` for
    checkpoints, `measures()` for the finished passes, `timeseries` of the boot's masses."""

    def __init__(self, spec: ScoopSpec, cull_far_bodies: bool = True) -> None:
        self.spec = spec
        self.setup = build_scoop(spec, cull_far_bodies)
        self.coupled = self.setup.coupled
        self.sim = self.coupled.sim
        self.boot = self.setup.boot
        self.machine = self.setup.machine
        dt = self.sim.dt
        self.density = self.sim.materials.materials[self.sim.materials.index("pvc")].density
        self.sample_steps = max(1, int(round(spec.sample_interval_s / dt)))
        self.open_passes: dict[int, PassRecord] = {}
        self.finished: list[scooping.BucketMeasures] = []
        self.measure_inputs: list[dict] = []        # s, force, velocity, bucket, carried mass of each measure
        self.finished_passes: list[dict] = []       # bucket, start time, carried mass/count
        self.carried_out_kg = 0.0
        self.carried_unassigned_kg = 0.0
        self.timeseries: list[tuple] = []           # t, fed, resting, carried, elsewhere, particles
        self.wall_seconds = 0.0
        self.boundaries = scooping.quadrant_boundaries(self.machine.trajectory, self.boot.s0)
        self.coupled.initialize()
        self.initial_kg = place_initial_bed(self) if spec.initial_bed_kg > 0 else 0.0
        self.sim.take_mean_body_loads()
        self.time_step_report = ""

    # -------------------------------------------------------------- stepping
    @property
    def time(self) -> float:
        return self.sim.time

    def bucket_s(self) -> np.ndarray:
        """Boot path coordinate [m] of every bucket joint now."""
        return self.boot.boot_s(self.machine.belt_position())

    def _drain_removed(self) -> None:
        """Count the grains removed above the removal height: to the bucket whose outline (at its
        pose now, grown by the grain's radius and one largest grain for a heap above the rim) holds
        the grain's centre, else as lifted outside the buckets (thrown up along the wall)."""
        region = self.sim.deletion_regions[0]
        if not region.log:
            return
        s_b = self.bucket_s()
        near = np.flatnonzero((s_b > 0.5) & (s_b < scooping.MEASURE_RANGE_M[1] + FINISH_AFTER_M + 0.5))
        outlines = [self.boot.bucket_points(np.array(s_b[k]), deviation=float(self.machine.theta[k])) for k in near]
        d_max = self.spec.grain_diameters()[1]
        for ids, pos, mass in region.log:
            self.carried_out_kg += float(mass.sum())
            owner = np.full(len(mass), -1)
            radius = np.cbrt(mass / (self.density * np.pi / 6.0)) * 0.5
            xz = pos[:, [0, 2]]
            for k, poly in zip(near, outlines):
                inside = ~_outside_convex(xz, poly, radius + d_max) & (owner < 0)
                owner[inside] = k
            for b, m in zip(owner, mass):
                rec = self.open_passes.get(int(b)) if b >= 0 else None
                if rec is None:
                    self.carried_unassigned_kg += float(m)
                else:
                    rec.carried_kg += float(m)
                    rec.carried_count += 1
        region.log.clear()

    def _sample(self) -> None:
        loads = self.sim.take_mean_body_loads()[self.setup.bucket_rows]
        _, _, vel, _ = self.machine.body_state_arrays()
        s_b = self.bucket_s()
        lo, hi = scooping.MEASURE_RANGE_M
        t = self.sim.time
        for b in np.flatnonzero((s_b > lo - 0.05) & (s_b < hi + FINISH_AFTER_M)):
            b = int(b)
            rec = self.open_passes.get(b)
            if rec is None:
                if s_b[b] > lo:
                    continue  # the run began with this bucket inside the range: no whole pass
                rec = self.open_passes[b] = PassRecord(b, t)
            if s_b[b] <= hi + 0.02:
                rec.s.append(float(s_b[b]))
                rec.force.append(loads[b, 0:3].copy())
                rec.velocity.append(vel[b].copy())
        self._drain_removed()
        for b, rec in list(self.open_passes.items()):
            if s_b[b] >= hi + FINISH_AFTER_M or s_b[b] < lo - 0.1:
                self._finish(rec)
                del self.open_passes[b]

    def _finish(self, rec: PassRecord) -> None:
        s = np.asarray(rec.s)
        ok = len(s) > 4 and s[0] <= scooping.MEASURE_RANGE_M[0] and s[-1] >= scooping.MEASURE_RANGE_M[1]
        entry = {"bucket": rec.bucket, "start_time_s": rec.start_time_s, "end_time_s": self.sim.time,
                 "carried_kg": rec.carried_kg, "carried_count": rec.carried_count, "measured": False}
        if ok and rec.carried_kg > 0.0:
            self._add_measures(s, np.asarray(rec.force), np.asarray(rec.velocity), rec.bucket, rec.carried_kg)
            entry["measured"] = True
        elif ok:
            entry["reason"] = "no grain counted in the bucket at removal"
        else:
            entry["reason"] = "pass not covering the measured range"
        self.finished_passes.append(entry)

    def _add_measures(self, s, force, velocity, bucket: int, carried_kg: float) -> None:
        self.finished.append(scooping.bucket_measures(s, force, velocity, bucket=bucket, carried_mass_kg=carried_kg,
                                                      boundaries=self.boundaries))
        self.measure_inputs.append({"s": np.asarray(s).tolist(), "force": np.asarray(force).tolist(),
                                    "velocity": np.asarray(velocity).tolist(), "bucket": int(bucket),
                                    "carried_kg": float(carried_kg)})

    def masses(self) -> dict:
        """Mass bookkeeping now [kg]: fed (the initial bed included), resting in the boot, carried out,
        removed elsewhere."""
        sim = self.sim
        fed = self.initial_kg + sum(i.inserted_mass for i in sim.insertions)
        resting = float(sim.particles.mass.sum())
        carried = self.sim.deletion_regions[0].deleted_mass
        elsewhere = float(sim.lost_mass)
        return {"fed_kg": fed, "resting_kg": resting, "carried_out_kg": carried, "removed_elsewhere_kg": elsewhere}

    def open_pass_resistance(self) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """{bucket: (s [m], F_S [N])} of the passes not finished yet (Eq. 134 on their samples)."""
        out = {}
        for b, rec in self.open_passes.items():
            if rec.s:
                out[b] = (np.asarray(rec.s), scooping.scooping_resistance(np.asarray(rec.force), np.asarray(rec.velocity)))
        return out

    def steady(self) -> scooping.SteadyState:
        """`scooping.steady_state` over the measured passes, and with a feed also the boot in balance:
        the last window's m0,mean v / pitch within `steady_rel_tol` of the feed (an early plateau of
        nearly empty buckets while the bed still fills is not steady)."""
        from dataclasses import replace

        st = scooping.steady_state([m.work_j for m in self.finished], [m.carried_mass_kg for m in self.finished],
                                   self.spec.steady_window, self.spec.steady_rel_tol)
        feed = self.spec.mass_flow()
        if feed <= 0.0 or not self.finished:
            return st
        last = self.finished[-self.spec.steady_window:]
        rate = scooping.carried_rate_check(float(np.mean([m.carried_mass_kg for m in last])), self.spec.speed_m_per_s,
                                           feed, self.machine.params.pitch_m, self.spec.steady_rel_tol)
        return replace(st, steady=bool(st.steady and rate["ok"]),
                       criterion=st.criterion + f"; and the boot in balance: the last {len(last)} buckets carry "
                                 f"m0,mean v / pitch within {self.spec.steady_rel_tol:g} of the feed "
                                 f"(now {rate['carried_rate_kg_per_s']:.3g} of {feed:.3g} kg/s)")

    def check_time_step(self) -> str:
        """The engine's time-step check once grains are present (kept as `time_step_report`)."""
        if not self.time_step_report and self.sim.particles.count:
            self.time_step_report = self.sim.check_time_step()
        return self.time_step_report

    def advance(self, seconds: float, on_sample: Callable[["ScoopRun"], None] | None = None,
                should_stop: Callable[[], bool] | None = None) -> None:
        """Step for `seconds` [s] of simulated time (whole sample intervals), sampling the buckets."""
        samples = max(1, int(round(seconds / (self.sample_steps * self.sim.dt))))
        for _ in range(samples):
            w0 = time.perf_counter()
            self.coupled.step(self.sample_steps)
            self._sample()
            if not self.time_step_report:
                self.check_time_step()
            self.wall_seconds += time.perf_counter() - w0
            if len(self.timeseries) == 0 or self.sim.time - self.timeseries[-1][0] >= 0.01 - 1e-12:
                m = self.masses()
                self.timeseries.append((self.sim.time, m["fed_kg"], m["resting_kg"], m["carried_out_kg"],
                                        m["removed_elsewhere_kg"], self.sim.particles.count))
            if on_sample:
                on_sample(self)
            if should_stop and should_stop():
                return

    # -------------------------------------------------------------- checkpoints
    def state_dict(self) -> dict[str, np.ndarray]:
        """The coupled simulation's state plus the study's bookkeeping under `scoop/` (JSON text)."""
        self._drain_removed()
        d = self.coupled.state_dict()
        book = {"spec": self.spec.model_dump(mode="json"),
                "open_passes": {str(b): {"bucket": r.bucket, "start_time_s": r.start_time_s,
                                         "s": r.s, "force": [f.tolist() for f in r.force],
                                         "velocity": [v.tolist() for v in r.velocity],
                                         "carried_kg": r.carried_kg, "carried_count": r.carried_count}
                                for b, r in self.open_passes.items()},
                "finished_passes": self.finished_passes, "carried_out_kg": self.carried_out_kg,
                "carried_unassigned_kg": self.carried_unassigned_kg, "timeseries": self.timeseries,
                "wall_seconds": self.wall_seconds, "measure_inputs": self.measure_inputs, "initial_kg": self.initial_kg,
                "time_step_report": self.time_step_report}
        d["scoop/book"] = np.array(json.dumps(book))
        return d

    def load_state_dict(self, d: dict[str, np.ndarray]) -> None:
        """Restore a `state_dict` of the same spec (refused otherwise, naming what differs)."""
        book = json.loads(str(d["scoop/book"][()]))
        mine = self.spec.model_dump(mode="json")
        saved = ScoopSpec(**book["spec"]).model_dump(mode="json")  # fields added since take their defaults
        differs = [k for k in mine if k not in ("end_time_s", "until_steady", "threads", "checkpoint_every_s")
                   and saved[k] != mine[k]]
        if differs:
            raise ValueError(f"checkpoint: written by another scoop case (differs in {', '.join(differs)}); "
                             "allowed: the same case, or a new --out folder")
        self.coupled.load_state_dict({k: v for k, v in d.items() if not k.startswith("scoop/")})
        for region in self.sim.deletion_regions:
            region.log = []
        self.open_passes = {}
        for b, r in book["open_passes"].items():
            rec = PassRecord(r["bucket"], r["start_time_s"], list(r["s"]), [np.array(f) for f in r["force"]],
                             [np.array(v) for v in r["velocity"]], r["carried_kg"], r["carried_count"])
            self.open_passes[int(b)] = rec
        self.finished_passes = book["finished_passes"]
        self.carried_out_kg = book["carried_out_kg"]
        self.carried_unassigned_kg = book["carried_unassigned_kg"]
        self.timeseries = [tuple(r) for r in book["timeseries"]]
        self.wall_seconds = book["wall_seconds"]
        self.time_step_report = book["time_step_report"]
        self.initial_kg = book.get("initial_kg", 0.0)
        self.finished, self.measure_inputs = [], []
        for entry in book["measure_inputs"]:  # the measures are recomputed from their inputs, bit for bit
            self._add_measures(np.array(entry["s"]), np.array(entry["force"]), np.array(entry["velocity"]),
                               entry["bucket"], entry["carried_kg"])

    def save_checkpoint(self, path: str | Path) -> None:
        """Write `state_dict` atomically (.npz)."""
        from dembody.io.files import atomic_write_bytes
        buf = io.BytesIO()
        np.savez(buf, **self.state_dict())
        atomic_write_bytes(path, buf.getvalue())


def place_initial_bed(run: "ScoopRun") -> float:
    """Pack `spec.initial_bed_kg` of grains loosely (random packing, about 0.3 solid fraction; it
    settles to about 0.6) into the boot's floor, between the belt band and the housing wall, clear
    of the buckets at their current poses; returns the mass placed [kg]. Slabs of 10 mm are filled
    upwards from the floor's lowest point until the mass is reached."""
    from dembody.particles.distributions import SizeUniform
    from dembody.particles.insertion import RegionBox, pack_region

    spec, boot, sim = run.spec, run.boot, run.sim
    d_min, d_max = spec.grain_diameters()
    rho = sim.materials.materials[sim.materials.index("pvc")].density
    lo, hi = boot.bounds(margin=0.0)
    w = boot.inner_half_width_m
    rng = np.random.default_rng([spec.seed, 7])
    s_b = run.bucket_s()
    near = np.flatnonzero((s_b > boot.s_top[0]) & (s_b < boot.s_top[1]))
    outlines = [boot.bucket_points(np.array(s_b[k]), deviation=float(run.machine.theta[k])) for k in near]
    target, placed = spec.initial_bed_kg, 0.0
    z = lo[2]
    seed = 0
    while placed < target and z < boot.params.chute_outlet_height_m:
        z_top = z + max(0.01, 1.5 * d_max)
        region = RegionBox((lo[0], -w, z), (hi[0], w, z_top))
        volume = (hi[0] - lo[0]) * 2 * w * (z_top - z)
        d = SizeUniform(d_min, d_max).sample(rng, int(0.35 * volume / (np.pi / 6 * d_max ** 3)) + 64)
        seed += 1
        x, ok = pack_region(region, d, seed, sim.particles.position, sim.particles.radius, max_attempts=200,
                            allow_partial=True)
        d = d[ok]
        r = 0.5 * d
        s = boot.project(x[:, [0, 2]])
        base = boot.belt_point(s)
        n = boot.trajectory.normal(boot.belt_s(s))
        off = np.sum((x[:, [0, 2]] - base) * n, axis=1)
        keep = (off > r) & (off < boot.wall_offset(s) - r) & (np.abs(x[:, 1]) < w - r)
        for poly in outlines:
            keep &= _outside_convex(x[:, [0, 2]], poly, r) | (np.abs(x[:, 1]) > 0.5 * boot.params.bucket.width_m + r)
        mass = rho * np.pi / 6.0 * d[keep] ** 3
        cum = np.cumsum(mass)
        take = int(np.searchsorted(cum, target - placed)) + 1
        idx = np.flatnonzero(keep)[:take]
        if len(idx):
            sim.insert_spheres(x[idx], d[idx], "pvc")
            placed += float(mass[:take].sum())
        z = z_top
    return placed


# ------------------------------------------------------------------------------ the whole run
class StopRequest:
    """Set by SIGINT / SIGTERM while a run steps: the run checkpoints and stops at the next sample."""

    def __init__(self) -> None:
        self.signal: int | None = None

    def __call__(self, signum, frame) -> None:
        self.signal = signum


def _bucket_outlines(run: ScoopRun) -> np.ndarray:
    s_b = run.bucket_s()
    inside = np.flatnonzero((s_b > run.boot.s_top[0]) & (s_b < run.boot.s_top[1]))
    return np.array([run.boot.bucket_points(np.array(s_b[k]), deviation=float(run.machine.theta[k]))
                     for k in inside]).reshape(len(inside), -1, 2)


RESTING_SPEED_M_PER_S = 0.1    # grains slower than this count as the resting bed


def bed_level(run: ScoopRun) -> dict:
    """The top of the resting bed now: the 95th percentile height [m] of the grains slower than
    RESTING_SPEED_M_PER_S inside the housing (the chute's grains left out), beside the chute
    outlet's height (a bed above it chokes the chute)."""
    p = run.sim.particles
    x, v = p.position, p.velocity
    slow = np.einsum("ij,ij->i", v, v) < RESTING_SPEED_M_PER_S ** 2
    from matplotlib.path import Path as Polygon  # any outline, also a clothoid boot's

    inside = Polygon(run.boot.side_outline()).contains_points(x[:, [0, 2]]) if len(x) else slow
    z = x[slow & inside, 2]
    return {"bed_top_m": float(np.percentile(z, 95)) if len(z) else None, "resting_grains": int(len(z)),
            "chute_outlet_height_m": float(run.boot.params.chute_outlet_height_m),
            "bed_level_rule": f"95th percentile height of the grains slower than {RESTING_SPEED_M_PER_S:g} m/s "
                              "inside the housing"}


def scoop_result(run: ScoopRun, stopped: str, command: str | None = None):
    """The `ScoopResult` of `run` now (`stopped`: why it stopped: 'steady', 'end time', 'signal',
    'checkpoint' for a report of a run still going)."""
    from dembody.elevator.scoop_result import TIMESERIES_COLUMNS, ScoopResult

    spec, sim = run.spec, run.sim
    sc = scooping.scooping_result(run.finished, spec.steady_window, spec.steady_rel_tol) if run.finished else None
    if sc is not None:
        from dataclasses import replace
        st = run.steady()   # with the boot's balance
        sc = replace(sc, steady=st, mean_over=sc.mean_over.replace(" (NOT steady)", "") + ("" if st.steady else " (NOT steady)"))
    m = run.masses()
    balance = scooping.mass_balance(m["fed_kg"], m["resting_kg"], m["carried_out_kg"], m["removed_elsewhere_kg"])
    balance["carried_unassigned_kg"] = run.carried_unassigned_kg
    target = spec.mass_flow()
    carried_rate = (scooping.carried_rate_check(sc.carried_mass_mean_kg, spec.speed_m_per_s, target,
                                                run.machine.params.pitch_m) if sc else None)
    ts = np.array(run.timeseries) if run.timeseries else np.zeros((0, len(TIMESERIES_COLUMNS)))
    timeseries = {c: ts[:, k].tolist() for k, c in enumerate(TIMESERIES_COLUMNS)}
    ref = TABLE_5_3.get((spec.feed, spec.cohesion)) if abs(spec.speed_m_per_s - 4.22) < 1e-9 else None
    table = None
    if ref is not None:
        ours = {"work_j": sc.work_mean_j if sc else None, "lifting_resistance_n": sc.lifting_resistance_mean_n if sc else None,
                "carried_mass_kg": sc.carried_mass_mean_kg if sc else None,
                "specific_work_j_per_kg": sc.wss_mean_of_ratios_j_per_kg if sc else None,
                "work_mean_j": sc.work_mean_j if sc else None,
                "wss_mean_j_per_kg": sc.wss_mean_of_means_j_per_kg if sc else None}
        table = {"dissertation": ref, "dembody": ours,
                 "ratio": {k: (ours[k] / ref[k] if ours[k] is not None else None) for k in ref},
                 "note": "W_S,bucket / W_SS,bucket of the dissertation are one bucket's; ours are the means "
                         "over the steady buckets (W_SS as the mean of the ratios)"}
    curves = [(mm.s_m, mm.resistance_n, mm.work_curve_s_m, mm.work_curve_j) for mm in run.finished]
    offsets = np.cumsum([0] + [len(c[0]) for c in curves]).astype(np.int64)
    w_offsets = np.cumsum([0] + [len(c[2]) for c in curves]).astype(np.int64)
    cat = (lambda i: np.concatenate([c[i] for c in curves]) if curves else np.zeros(0))
    steps = sim.step_count
    peak = int(max([r[5] for r in run.timeseries], default=sim.particles.count))
    mean_particles = float(np.mean([r[5] for r in run.timeseries])) if run.timeseries else 0.0
    fed_rate = (m["fed_kg"] - run.initial_kg) / sim.time if sim.time > 0 else 0.0
    return ScoopResult(
        label=spec.label(), spec=spec.model_dump(mode="json"), boot=run.boot.to_dict(),
        coarse_grain=spec.coarse_grain_law().to_dict() | {"diameters_m": list(spec.grain_diameters())},
        time_step_s=sim.dt, time_step_check=run.time_step_report, simulated_time_s=sim.time,
        wall_seconds=run.wall_seconds, steps=steps, particles_final=sim.particles.count, particles_peak=peak,
        particle_steps_per_s=(mean_particles * steps / run.wall_seconds) if run.wall_seconds > 0 else 0.0,
        stopped=stopped, completed=stopped in ("steady", "end time"),
        scooping=sc.to_dict() if sc else None, passes=run.finished_passes, mass_balance=balance,
        carried_rate=carried_rate,
        feed={"target_kg_per_s": target, "fed_kg": m["fed_kg"] - run.initial_kg, "initial_bed_kg": run.initial_kg,
              "achieved_kg_per_s": fed_rate,
              "region": run.boot.feed_region(target).to_dict()},
        table_5_3=table, timeseries=timeseries, boundaries_m=list(run.boundaries), case=run.setup.case,
        boot_fill=scooping.boot_fill_trend(ts[:, 0], ts[:, 2], target, fed_kg=ts[:, 1]) | bed_level(run),
        curve_offsets=offsets, curve_s_m=cat(0), curve_resistance_n=cat(1), work_offsets=w_offsets,
        curve_work_s_m=cat(2), curve_work_j=cat(3))


def write_scene(run: ScoopRun, folder: Path) -> list[str]:
    """The boot now: section.png (grains coloured by speed), particles.vtu, meshes.vtu and walls for
    ParaView; returns the file names."""
    from dembody.elevator.scoop_result import plot_boot_section
    from dembody.io.output import write_meshes_vtk, write_particles_vtk, write_walls_vtk

    p = run.sim.particles
    plot_boot_section(run.boot, p.position, p.velocity, p.radius, _bucket_outlines(run), folder / "section.png",
                      title=f"{run.spec.label()} at t = {run.time:.2f} s (all grains, coloured by speed)")
    write_particles_vtk(run.sim, folder / "particles.vtu")
    write_meshes_vtk(run.sim, folder / "meshes.vtu")
    walls = write_walls_vtk(run.sim, folder / "walls.vtu")
    return ["section.png", "particles.vtu", "meshes.vtu", *walls]


def run_scoop(spec: ScoopSpec, out: str | Path | None = None, command: str | None = None,
              progress: Callable[[ScoopRun], None] | None = None, resume: bool = True,
              handle_signals: bool = True, report_only: bool = False):
    """Run one scooping case to its end time, or to steady state with `until_steady`, and return
    its `ScoopResult`. With `out`: checkpoints every `checkpoint_every_s` of simulated time into
    out/checkpoint.npz (a run started again on the folder resumes from it when `resume`), and at the
    end result.json, case.yaml, scooping.png, curves.npz, section.png and VTK files. SIGINT/SIGTERM
    checkpoint and stop with `stopped = 'signal'`. `report_only`: write the result of the folder's
    checkpoint as it stands, without stepping: `stopped = 'checkpoint'` for a run still going (or
    stopped by a signal), 'steady' / 'end time' for one that finished so (the result again, with
    this version's measures)."""
    import signal as signal_module

    from dembody.io.files import ensure_writable_folder
    from dembody.io.output import read_checkpoint

    folder = ensure_writable_folder(out) if out is not None else None
    checkpoint = folder / CHECKPOINT_FILE if folder is not None else None
    if report_only and checkpoint is not None and checkpoint.exists():  # the case as the checkpoint holds it
        saved = read_checkpoint(checkpoint)
        spec = ScoopSpec(**json.loads(str(saved["scoop/book"][()]))["spec"])
    run = ScoopRun(spec)
    if checkpoint is not None and resume and checkpoint.exists():
        run.load_state_dict(read_checkpoint(checkpoint))
    if report_only:
        if checkpoint is None or not checkpoint.exists():
            raise ValueError(f"--report: no {CHECKPOINT_FILE} in {str(folder)!r}; allowed: the folder of a run")
        # a finished run's checkpoint reports why it stopped; one still going, 'checkpoint'
        stopped = ("end time" if run.time >= spec.end_time_s - 0.5 * run.sim.dt else
                   "steady" if spec.until_steady and run.finished and run.steady().steady else "checkpoint")
        previous = folder / "result.json"
        if previous.exists():   # keep the command that made the run
            made_by = json.loads(previous.read_text()).get("command")
            if made_by and made_by != command:
                command = f"{made_by}  (reported again by: {command})"
        result = scoop_result(run, stopped, command)
        write_scene(run, folder)
        result.save(folder, command)
        write_wss_file(result, folder / WSS_FILE)
        result.signal = None
        return result
    stop = StopRequest()
    old = {}
    if handle_signals:
        for sig in (signal_module.SIGINT, signal_module.SIGTERM):
            old[sig] = signal_module.signal(sig, stop)
    stopped = "end time"
    try:
        while run.time < spec.end_time_s - 0.5 * run.sim.dt:
            chunk = min(spec.checkpoint_every_s, spec.end_time_s - run.time)
            n_done = len(run.finished)

            def should_stop() -> bool:
                nonlocal n_done
                if stop.signal is not None:
                    return True
                if spec.until_steady and len(run.finished) != n_done:
                    n_done = len(run.finished)
                    return run.steady().steady
                return False

            run.advance(chunk, on_sample=progress, should_stop=should_stop)
            if checkpoint is not None:
                run.save_checkpoint(checkpoint)
            if stop.signal is not None:
                stopped = "signal"
                break
            if spec.until_steady and run.finished and run.steady().steady:
                stopped = "steady"
                break
    finally:
        for sig, handler in old.items():
            signal_module.signal(sig, handler)
    result = scoop_result(run, stopped, command)
    if folder is not None:
        write_scene(run, folder)
        result.save(folder, command)
        write_wss_file(result, folder / WSS_FILE)
    result.signal = stop.signal
    return result


WSS_FILE = "wss.json"


def write_wss_file(result, path: Path) -> Path | None:
    """The run's W_SS,mean as a `dembody.elevator.simulated` file for `dembody elevator design
    --simulated-wss` (None and nothing written when no bucket was measured)."""
    from dembody.elevator.simulated import SimulatedScoopingWork
    from dembody.io.files import atomic_write_text

    sc = result.scooping
    if not sc or not sc["buckets"]:
        return None
    steady = sc["steady_state"]["steady"]
    wss = SimulatedScoopingWork(specific_scooping_work_J_per_kg=max(sc["wss_mean_of_means_j_per_kg"], 0.0),
                                belt_speed_m_per_s=result.spec["speed_m_per_s"], scooping_work_J=max(sc["work_mean_j"], 0.0),
                                fill_mass_kg=sc["carried_mass_mean_kg"], fill_grade=min(sc["fill_grade_mean"], 1.5),
                                feed=result.spec["feed"], cohesion=result.spec["cohesion"],
                                source=f"dembody elevator scoop, {result.label}, {sc['mean_over']}",
                                metadata={"steady": steady, "coarse_grain": result.coarse_grain["factor"],
                                          "simulated_time_s": result.simulated_time_s})
    atomic_write_text(path, wss.to_json() + "\n")
    return path


# ------------------------------------------------------------------------------ front door
def spec_from(fields: dict) -> ScoopSpec:
    """A `ScoopSpec` from plain fields; a bad one raises CaseError naming the field, value and range."""
    from pydantic import ValidationError

    from dembody.io.schema import CaseError, format_validation_error
    try:
        return ScoopSpec(**fields)
    except ValidationError as err:
        raise CaseError(format_validation_error(err, "scoop.")) from None


def load_scoop_case(path: str | Path) -> dict:
    """The `scoop:` section of a scoop case file (YAML) as plain fields (checked by `spec_from`)."""
    from dembody.studies.common import load_study_section
    return load_study_section(path, "scoop")


def check_spec(spec: ScoopSpec) -> Boot:
    """Everything that can be checked before a run: the boot with its chute clear of the bucket path,
    the feed against the buckets' capacity (warns above it with the numbers), the bucket fit.
    Returns the boot; raises ValueError naming the field otherwise."""
    boot = build_boot(boot_params_for(spec), spec.trajectory())
    boot.feed_region(spec.mass_flow(), belt_speed_m_per_s=spec.speed_m_per_s)
    return boot


def table_5_2_specs(base: ScoopSpec) -> list[ScoopSpec]:
    """The 16 cases of Table 5-2 (speeds x mass flows, feed sides, cohesion) with the other fields of `base`."""
    fields = base.model_dump()
    out = []
    for v in TABLE_5_2_MASS_FLOW:
        for feed in ("return", "loaded"):
            for cohesion in ("none", "high"):
                out.append(ScoopSpec(**{**fields, "speed_m_per_s": v, "mass_flow_kg_per_s": None, "feed": feed,
                                        "cohesion": cohesion}))
    return out


class ProgressReport:
    """Progress lines on stderr for one run: simulated time, grains, measured buckets, ETA."""

    def __init__(self, spec: ScoopSpec, every_s: float = 5.0) -> None:
        from dembody.io.progress import RateWindow
        self.spec, self.every_s = spec, every_s
        self.window = RateWindow(60.0)
        self.last = -math.inf

    def __call__(self, run: ScoopRun) -> None:
        import sys

        from dembody.io.progress import format_eta
        now = time.perf_counter()
        self.window.add(run.time, now)
        if now - self.last < self.every_s:
            return
        self.last = now
        st = run.steady() if run.finished else None
        print(f"  {self.spec.label()}: t = {run.time:.3f} / {self.spec.end_time_s:g} s, {run.sim.particles.count} "
              f"grains, {len(run.finished)} buckets measured"
              + (f", steady {'yes' if st.steady else 'no'}" if st else "")
              + f", {format_eta(self.window.eta(self.spec.end_time_s - run.time))}", file=sys.stderr, flush=True)


def _run_case_task(spec_fields: dict, folder: str, command: str, fresh: bool) -> dict:
    spec = ScoopSpec(**spec_fields)
    result = run_scoop(spec, folder, command=command, resume=not fresh, handle_signals=False)
    return result.summary()


def run_all(specs: list[ScoopSpec], folder: Path, scheduler: str | None = None, workers: int = 2,
            fresh: bool = False, progress: bool = True, command: str | None = None, timeout: float = 10.0) -> dict:
    """Run `specs` as independent Dask tasks, each into folder/<label>/ (resumable: a case with a
    completed result.json is skipped, one with a checkpoint resumes); writes folder/table.md and
    folder/table.json. Returns {"cases": summaries, "failed": {label: error}, "skipped": labels}."""
    from dembody.io.files import atomic_write_text
    from dembody.studies.tasks import run_tasks

    todo, done = {}, {}
    for spec in specs:
        sub = folder / spec.label()
        res = sub / "result.json"
        if not fresh and res.exists():
            data = json.loads(res.read_text())
            if data.get("completed") and data.get("spec", {}).get("end_time_s") == spec.end_time_s:
                done[spec.label()] = _summary_of(data)
                continue
        todo[spec.label()] = (spec.model_dump(), str(sub), command, fresh)
    skipped = list(done)
    ran, failed = run_tasks(todo, _run_case_task, scheduler, workers, timeout, progress, "scoop cases",
                            total=len(specs), key_prefix="scoop")
    done |= ran
    cases = [done[s.label()] for s in specs if s.label() in done]
    atomic_write_text(folder / "table.md", format_table(cases) + "\n")
    atomic_write_text(folder / "table.json", json.dumps({"cases": cases, "failed": failed, "command": command},
                                                        indent=2) + "\n")
    return {"cases": cases, "failed": failed, "skipped": skipped}


def _summary_of(data: dict) -> dict:
    """The summary row of a stored result.json (as `ScoopResult.summary`)."""
    from dembody.elevator.scoop_result import summary_of_dict
    return summary_of_dict(data)


def format_table(rows: list[dict]) -> str:
    """Markdown table of case summaries (the columns of the issue's table of all cases)."""
    head = ("| case | m_dot [kg/s] | W_S [J] | F_H [N] | m0 [kg] | eta | W_SS [J/kg] | buckets | steady | "
            "t_sim [s] | wall [s] | grains (peak) | F | dt [s] | stopped | boot |")
    from dembody.studies.common import or_dash as f
    from dembody.studies.common import table_head
    lines = table_head(head)
    for r in rows:
        lines.append(f"| {r['case']} | {r['mass_flow_kg_per_s']:.3g} | {f(r['work_mean_j'], '.2f')} | "
                     f"{f(r['lifting_resistance_mean_n'], '.2f')} | {f(r['carried_mass_mean_kg'], '.3f')} | "
                     f"{f(r['fill_grade_mean'], '.2f')} | {f(r['wss_mean_of_means_j_per_kg'], '.1f')} | "
                     f"{r['buckets_measured']} | {'yes' if r['steady'] else 'no'} | {r['simulated_time_s']:.2f} | "
                     f"{r['wall_seconds']:.0f} | {r['particles_peak']} | {r['coarse_grain']:g} | "
                     f"{r['time_step_s']:.3g} | {r['stopped']} | {r.get('boot_fill') or '-'} |")
    return "\n".join(lines)
