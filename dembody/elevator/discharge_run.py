"""The coupled discharge run at the head (issue 24; the geometry and measures in `discharge`).

`DischargeSpec` is the case form; `DischargeRun` builds the coupled elevator (89 buckets, the joint
stiffness of the spec), the head housing, the grains packed into `loaded_buckets` buckets on the
loaded strand below the head, and follows every grain to its destination; `run_discharge` runs it
to its end and writes the result.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from dembody.elevator import discharge as dg
from dembody.elevator.boot import outside_convex
from dembody.elevator.bucket_belt import BucketBeltParams, MachineBucketBelt
from dembody.elevator.coupled_belt import COUPLED_BUCKET_GEOMETRY
from dembody.io.schema import Strict
from dembody.particles.coarse_grain import MAX_FACTOR, CoarseGrain
from dembody.studies.common import mesh_entry, pvc_steel_case_part

REAL_GRAIN_DIAMETERS_M = (0.0025, 0.006)      # PVC, as the boot study (Table 4-2)
# kg/m^3: PVC (docs/reference_dissertation.md section 5), wheat (Table 5-5)
BULK_DENSITIES = {"pvc": 675.0, "wheat": 743.0}
SAMPLE_INTERVAL_S = 1e-3                      # release checks and throw samples
SETTLE_S = 0.6                                # settled fill: rain time and rest in a resting bucket [s],
SETTLE_MAX_S = 1.5                            # then on in 0.1 s steps up to this [s] until the kept
SETTLED_SPEED = 0.05                          # grains are all slower than this [m/s]
RAIN_EXCESS = 1.3                             # settled fill: this much of the target rained in
IN_FLIGHT_SHARE = 0.01                        # run on until less than this mass share is in flight,
FLIGHT_EXTRA_S = 1.0                          # for at most this long after the spec's end [s]


class DischargeSpec(Strict):
    """One discharge run (SI)."""

    speed_m_per_s: float = Field(4.22, gt=0, le=10.0, description="belt speed [m/s]")
    stiffness_n_m_per_rad: float = Field(4e5, gt=0, le=1e9, description="bucket-belt joint stiffness [N m/rad]")
    fill: float = Field(0.7, gt=0, le=1.0, description="fill grade of the loaded buckets (of the 0.9 dm^3)")
    material: Literal["pvc", "wheat"] = "pvc"
    loaded_buckets: int = Field(4, ge=1, le=20)
    coarse_grain: float = Field(2.0, ge=1.0, le=MAX_FACTOR)
    time_step_s: float | None = Field(None, gt=0, le=1e-3)
    flight_time_s: float = Field(0.5, gt=0, le=10.0, description="run on after the last bucket leaves the head [s]")
    seed: int = Field(1, ge=0, le=2**31 - 1)
    fill_method: Literal["settled", "packed"] = Field("settled", description=(
        "settled: the fill rained into a resting bucket and settled there first (`SETTLE_S`), the "
        "fill grade's mass kept from the bottom up, copied into every loaded bucket; packed: packed "
        "loosely in the moving buckets, settling on the way up (session 10)"))
    single_sphere: bool = Field(False, description="one sphere of the largest parcel size at the bottom of each "
                                                     "loaded bucket instead of the fill (the closed-form checks)")
    smooth: bool = Field(False, description="grains frictionless on the steel (friction and rolling friction 0): "
                                            "a sphere that slides out as the closed form of a bead on the wall")
    head: dict[str, float] = Field(default_factory=dict, description="head housing dimensions, fields of "
                                                                     "`discharge.HeadParams` (defaults there)")
    housing: bool = Field(True, description="the head housing (hood, chute floor, leg walls); off: an open head, "
                                            "nothing in the way of a throw (the free-flight check)")

    def grain_diameters(self) -> tuple[float, float]:
        """(min, max) parcel diameter [m]: PVC spheres, or the members of the wheat grains."""
        cg = CoarseGrain(self.coarse_grain)
        if self.material == "wheat":
            radii = self.wheat_template().radii
            return 2.0 * float(radii.min()), 2.0 * float(radii.max())
        return cg.diameter(REAL_GRAIN_DIAMETERS_M[0]), cg.diameter(REAL_GRAIN_DIAMETERS_M[1])

    def wheat_template(self):
        """`multisphere.WHEAT` scaled by the coarse-graining factor (offsets and radii x F)."""
        from dembody.particles.multisphere import WHEAT, Template

        f = self.coarse_grain
        return Template(WHEAT.offsets * f, WHEAT.radii * f, f"wheat_F{f:g}")

    def label(self) -> str:
        flags = "".join(f"_{name}" for name, on in (("single", self.single_sphere), ("smooth", self.smooth),
                                                     ("open", not self.housing)) if on)
        return f"v{self.speed_m_per_s:g}_k{self.stiffness_n_m_per_rad:g}_fill{self.fill:g}_{self.material}{flags}"


QUICK = {"coarse_grain": 3.0, "loaded_buckets": 2, "flight_time_s": 0.3}


def spec_from(fields: dict) -> DischargeSpec:
    """A validated `DischargeSpec` (CaseError naming the field, the value and what is allowed)."""
    from pydantic import ValidationError

    from dembody.io.schema import CaseError, format_validation_error
    try:
        return DischargeSpec(**fields)
    except ValidationError as err:
        raise CaseError(format_validation_error(err, "discharge")) from None


def check_spec(spec: DischargeSpec) -> dg.HeadParams:
    """What is refused before a run beyond the field ranges: head dimensions (unknown names, values
    out of range, a chute lip inside the bucket path), as ValueError naming the field. Returns the
    head's parameters."""
    import dataclasses

    known = {f.name for f in dataclasses.fields(dg.HeadParams)}
    unknown = sorted(set(spec.head) - known)
    if unknown:
        raise ValueError(f"discharge.head: {unknown} are not known; allowed: {', '.join(sorted(known))}")
    params = dg.HeadParams(**spec.head)
    dg.Head(params, MachineBucketBelt(BucketBeltParams(belt_speed_m_per_s=spec.speed_m_per_s)))
    return params


@dataclass
class GrainRecord:
    """Per grain (by particle id): its bucket, and once it left it the release time [s], drum angle
    of the bucket [rad], position and velocity (x, z); its destination once known."""

    bucket: np.ndarray
    released: np.ndarray
    release_time: np.ndarray
    release_angle: np.ndarray
    release_state: np.ndarray           # [n, 4] x, z, vx, vz
    destination: list = field(default_factory=list)
    settled: np.ndarray | None = None    # inside its bucket's outline once, or past the settling time
    #                                      (grains packed above the rim fall in first: no release before)


class DischargeRun:
    """A discharge run in steps (`advance`), its grain records and throw samples."""

    def __init__(self, spec: DischargeSpec) -> None:
        from dembody.coupling import CoupledSimulation
        from dembody.io.build import build_simulation

        head = check_spec(spec)
        self.spec = spec
        params = BucketBeltParams(belt_speed_m_per_s=spec.speed_m_per_s, stiffness_n_m_per_rad=spec.stiffness_n_m_per_rad)
        self.machine = MachineBucketBelt(params)
        self.head = dg.Head(head, self.machine)
        self.buckets = self._buckets_below_head()
        self.case = self._case()
        self.settled_fill: dict | None = None    # what `_settled_fill` reports (the settled fill only)
        self.sim = build_simulation(self.case)
        for region in self.sim.deletion_regions:
            region.log = []
        self.sim.meshes.cull_far_bodies = True
        self.coupled = CoupledSimulation(self.sim, self.machine)
        self.coupled.initialize()
        n0 = self.sim.particles.count
        self._pack()
        n = self.sim.particles.count - n0
        self.grains = GrainRecord(np.full(n, -1), np.zeros(n, bool), np.full(n, np.nan), np.full(n, np.nan),
                                  np.full((n, 4), np.nan), [""] * n)
        self.grains.bucket[:] = self._owner
        self.grains.settled = np.zeros(n, bool)
        self.mass = self.sim.particles.mass.copy()
        self.initial_kg = float(self.mass.sum())
        self.throw_samples: list[np.ndarray] = []
        self.tracks: dict[int, list] = {}     # single sphere: per grain id the samples of `_track`
        self.wall_seconds = 0.0
        self.sample_steps = max(1, int(round(SAMPLE_INTERVAL_S / self.sim.dt)))
        head_arc_end = self._head_arc_end()
        last = float(self.machine.belt_position()[self.buckets].min())
        self.end_time_s = (head_arc_end - last) / spec.speed_m_per_s + spec.flight_time_s
        # Half the way of the highest bucket to the head drum: grains above the rim have fallen in.
        first = float(self.machine.belt_position()[self.buckets].max())
        self.settle_time_s = 0.5 * (float(self.machine.trajectory.starts[self.machine.trajectory.names.index(
            "head_arc")]) - first) / spec.speed_m_per_s

    # ------------------------------------------------------------------ set-up
    def _head_arc_end(self) -> float:
        tr = self.machine.trajectory
        k = tr.names.index("head_arc")
        return float(tr.starts[k + 1])

    def _buckets_below_head(self) -> list[int]:
        """The `loaded_buckets` buckets on the loaded strand whose joints are 0.3 ... m below the head
        drum centre now (the highest first reaches the head after 0.3 m of settling)."""
        tr = self.machine.trajectory
        start = float(tr.starts[tr.names.index("head_arc")])
        s = self.machine.belt_position()
        gap = start - s
        below = np.flatnonzero((gap > 0.3) & (gap < 3.0))
        order = below[np.argsort(gap[below])]
        return [int(k) for k in order[: self.spec.loaded_buckets]]

    def _case(self):
        from dembody.elevator.scoop import default_time_step_for
        from dembody.io.case import parse_case

        spec, head = self.spec, self.head
        d_min, d_max = spec.grain_diameters()
        h = head.centre[1]
        bodies = [{"name": b.name, "material": b.material, "meshes": [mesh_entry(m) for m in b.meshes],
                   "position": b.position.tolist(), "quaternion": b.quaternion.tolist(),
                   "velocity": b.velocity.tolist(), "angular_velocity": b.angular_velocity.tolist()}
                  for b in self.machine.bucket_bodies(COUPLED_BUCKET_GEOMETRY)]
        if spec.housing:
            bodies.append({"name": "head_housing", "material": "steel", "meshes": [mesh_entry(self.housing_mesh())]})
        w = head.inner_half_width_m
        v, r = spec.speed_m_per_s, head.r_t
        walls = [{"type": "plane", "name": "side_plus_y", "material": "steel", "point": [0, w, 0], "normal": [0, -1, 0]},
                 {"type": "plane", "name": "side_minus_y", "material": "steel", "point": [0, -w, 0], "normal": [0, 1, 0]}]
        depth = head.params.leg_depth_m
        for x, up, name in ((-r, 1.0, "belt_loaded_strand"), (r, -1.0, "belt_return_strand")):
            walls.append({"type": "rectangle", "name": name, "material": "steel", "center": [x, 0.0, h - 0.5 * depth],
                          "normal": [math.copysign(1.0, x), 0, 0], "u_axis": [0, 0, 1], "size_u": depth, "size_v": 2 * w,
                          "motion": {"surface_velocity": [0.0, 0.0, up * v]}})
        walls.append({"type": "cylinder", "name": "belt_drum", "material": "steel", "point": [0.0, 0.0, h],
                      "axis": [0, 1, 0], "radius": r, "side": "outer", "axial_min": -w, "axial_max": w,
                      "motion": {"angular_velocity": v / r}})
        lo = [head.x_loaded_wall - 0.1, -w - 0.05, head.bottom_z - 0.1]
        hi = [head.x_outer + 0.1, w + 0.05, head.top_z + 0.1]
        deletion = [{"name": "chute", "remove_at": "rebuild",
                     "region": {"type": "box", "min": [head.x_lip, -1.0, head.bottom_z - 1.0],
                                "max": [hi[0] + 1.0, 1.0, head.z_lip - 0.02]}},
                    {"name": "legs", "remove_at": "rebuild",
                     "region": {"type": "box", "min": [lo[0] - 1.0, -1.0, lo[2] - 1.0],
                                "max": [head.x_lip, 1.0, head.bottom_z + 0.05]}}]
        dt = spec.time_step_s or default_time_step_for(d_min, d_max, v + 2.0)
        return parse_case({
            "name": f"discharge_{spec.label()}",
            "description": f"discharge at the head: {v} m/s, k = {spec.stiffness_n_m_per_rad:g} N m/rad, fill {spec.fill}",
            "domain": {"min": lo, "max": hi}, **_materials_part(spec.material, spec.smooth), "bodies": bodies, "walls": walls,
            "deletion": deletion, "neighbour": {"skin": 0.7 * 0.5 * d_max},
            "time": {"step": dt, "end": 10.0, "max_impact_speed": v + 2.0}}, "discharge case")

    def housing_mesh(self):
        """The head housing (hood, walls, chute floor) as one mesh, normals towards the grains."""
        from dembody.elevator.boot import extrude_polyline
        from dembody.geometry.mesh import merge

        w, e = self.head.inner_half_width_m, self.head.params.element_size_m
        parts = []
        for name, line in self.head.polylines().items():
            m = extrude_polyline(line, -w, w, e, name, flip=False)
            parts.append(m)
        return merge(parts, "head_housing")

    def _pack(self) -> None:
        """Grains in each loaded bucket up to the fill grade's mass (eta V_B rho_bulk), packed loosely
        from the bucket's bottom up inside its outline (they settle on the way up)."""
        from dembody.geometry.bucket import water_fill_volume
        from dembody.particles.distributions import SizeUniform
        from dembody.particles.insertion import RegionBox, pack_region

        spec, sim = self.spec, self.sim
        d_min, d_max = spec.grain_diameters()
        rho = sim.materials.materials[sim.materials.index(spec.material)].density
        target = spec.fill * water_fill_volume(COUPLED_BUCKET_GEOMETRY) * BULK_DENSITIES[spec.material]
        if spec.single_sphere:
            self._pack_single(d_max)
            return
        if spec.fill_method == "settled":
            self._place_settled(self._settled_fill(rho, target), target)
            return
        if spec.material == "wheat":
            self._pack_grains(rho, target)
            return
        half_w = 0.5 * COUPLED_BUCKET_GEOMETRY.width_m - COUPLED_BUCKET_GEOMETRY.wall_thickness_m
        rng = np.random.default_rng([spec.seed, 11])
        owner = []
        self.fill_placed_kg: list[float] = []
        outlines = self.head.bucket_outlines(self.machine, self.buckets)
        for k, poly in zip(self.buckets, outlines):
            lo, hi = poly.min(axis=0), poly.max(axis=0)
            placed, z, seed = 0.0, lo[1], 0
            while placed < target and z < hi[1] + 0.3:
                z_top = z + 1.5 * d_max
                region = RegionBox((lo[0], -half_w, z), (hi[0], half_w, z_top))
                volume = (hi[0] - lo[0]) * 2 * half_w * (z_top - z)
                d = SizeUniform(d_min, d_max).sample(rng, int(0.4 * volume / (math.pi / 6 * d_max ** 3)) + 32)
                seed += 1
                x, ok = pack_region(region, d, seed + 1000 * k, sim.particles.position, sim.particles.radius,
                                    max_attempts=2000, allow_partial=True)
                d = d[ok]                    # x holds the placed ones only
                if z > hi[1] - 1e-9:          # above the rim: over the bucket's plan only
                    keep = (x[:, 0] > lo[0] + d_max) & (x[:, 0] < hi[0] - d_max)
                else:
                    keep = ~outside_convex(x[:, [0, 2]], poly, -0.5 * d - COUPLED_BUCKET_GEOMETRY.wall_thickness_m)
                mass = rho * math.pi / 6 * d[keep] ** 3
                take = int(np.searchsorted(np.cumsum(mass), target - placed)) + 1
                idx = np.flatnonzero(keep)[:take]
                if len(idx):
                    v = self.machine.body_state_arrays()[2][k]
                    sim.insert_spheres(x[idx], d[idx], "pvc", velocity=np.broadcast_to(v, (len(idx), 3)))
                    placed += float(mass[:take].sum())
                    owner += [k] * len(idx)
                z = z_top
            self.fill_placed_kg.append(placed)
        self._owner = np.array(owner, int)
        self.fill_target_kg = target

    def _settled_fill(self, rho: float, target: float) -> dict:
        """The fill of one bucket settled at rest: the first loaded bucket's mesh alone (at its pose
        now, not moving), four planes around its plan above it (the belt's, the lip's and the side
        walls' planes), RAIN_EXCESS x the target's mass rained in from above the rim (PVC parcels or
        wheat grains packed loosely, at random), SETTLE_S [s] of gravity and on until the kept grains
        are at rest (SETTLED_SPEED, at most SETTLE_MAX_S); the grains kept from the bottom up (by centre
        of mass) while the kept mass stays below the target. Returns the kept grains relative to the
        bucket's joint: {"offsets" [n, 3] m, "diameters" or "quaternions" (template frame), "mass_kg",
        "settle_time_s", "max_speed_m_per_s", "heap_top_m" (highest kept centre above the joint)}."""
        from dembody.io.build import build_simulation
        from dembody.io.case import parse_case
        from dembody.particles.distributions import SizeUniform
        from dembody.particles.insertion import RegionBox

        spec = self.spec
        k0 = self.buckets[0]
        body = next(b for b in self.machine.bucket_bodies(COUPLED_BUCKET_GEOMETRY) if b.name == self.machine.body_names()[k0])
        joint = self.machine.body_state_arrays()[0][k0].copy()
        poly = self.head.bucket_outlines(self.machine, [k0])[0]
        lo, hi = poly.min(axis=0), poly.max(axis=0)
        half_w = 0.5 * COUPLED_BUCKET_GEOMETRY.width_m - COUPLED_BUCKET_GEOMETRY.wall_thickness_m
        d_min, d_max = spec.grain_diameters()
        material_mass = target * RAIN_EXCESS
        if spec.material == "wheat":
            from dembody.particles.multisphere import mass_properties
            grain = spec.wheat_template()
            props = mass_properties(grain, rho)
            count = int(math.ceil(material_mass / props.mass))
            packed_volume = count * 4.0 / 3.0 * math.pi * grain.bounding_radius() ** 3   # their bounding spheres
        else:
            packed_volume = material_mass / rho
        # a loose rain: a fifth of the column's volume (random packing reaches about 0.3)
        top = hi[1] + 0.01 + packed_volume / (0.2 * (hi[0] - lo[0] - 2e-3) * (2 * half_w - 2e-3))
        walls = [{"type": "plane", "name": n, "material": "steel", "point": pt, "normal": nv} for n, pt, nv in (
            ("plane_low_x", [lo[0], 0, 0], [1, 0, 0]), ("plane_high_x", [hi[0], 0, 0], [-1, 0, 0]),
            ("plane_minus_y", [0, -half_w, 0], [0, 1, 0]), ("plane_plus_y", [0, half_w, 0], [0, -1, 0]))]
        case = parse_case({
            "name": "settled_fill", "domain": {"min": [lo[0] - 0.05, -half_w - 0.05, lo[1] - 0.05],
                                               "max": [hi[0] + 0.05, half_w + 0.05, top + 0.05]},
            **_materials_part(spec.material, spec.smooth),
            "bodies": [{"name": "bucket", "material": "steel", "meshes": [mesh_entry(m) for m in body.meshes],
                        "position": body.position.tolist(), "quaternion": body.quaternion.tolist()}],
            "walls": walls, "neighbour": {"skin": 0.7 * 0.5 * d_max},
            "time": {"step": self.sim.dt, "end": SETTLE_S}}, "settled fill")
        sim = build_simulation(case)
        region = RegionBox((lo[0] + 1e-3, -half_w + 1e-3, hi[1] + 0.01), (hi[0] - 1e-3, half_w - 1e-3, top))
        if spec.material == "wheat":
            sim.insert_packed_clumps(region, grain, spec.material, count, seed=spec.seed)
        else:
            sim.insert_packed(region, SizeUniform(d_min, d_max), spec.material, seed=spec.seed, mass=material_mass)
        p, c = sim.particles, sim.state.clumps
        wheat = spec.material == "wheat"

        def kept() -> np.ndarray:
            z, m = (c.position[:, 2], c.mass) if wheat else (p.position[:, 2], p.mass)
            order = np.argsort(z)
            return order[np.cumsum(m[order]) <= target]

        def fastest() -> float:
            v = c.velocity[kept()] if wheat else p.velocity[kept()]
            return float(np.linalg.norm(v, axis=1).max()) if len(v) else 0.0
        sim.step(int(round(SETTLE_S / sim.dt)))
        while fastest() > SETTLED_SPEED and sim.time < SETTLE_MAX_S:      # on until the kept fill is at rest
            sim.step(int(round(0.1 / sim.dt)))
        speed = fastest()
        if wheat:
            keep = kept()
            from scipy.spatial.transform import Rotation
            frame = Rotation.from_matrix(props.principal_axes)
            turn = Rotation.from_quat(c.quaternion[keep][:, [1, 2, 3, 0]]) * frame.inv()
            return {"offsets": c.position[keep] - joint, "quaternions": turn.as_quat()[:, [3, 0, 1, 2]],
                    "mass_kg": float(c.mass[keep].sum()), "settle_time_s": sim.time, "max_speed_m_per_s": speed,
                    "heap_top_m": float(c.position[keep, 2].max() - joint[2]) if len(keep) else None}
        keep = kept()
        return {"offsets": p.position[keep] - joint, "diameters": 2.0 * p.radius[keep],
                "mass_kg": float(p.mass[keep].sum()), "settle_time_s": sim.time, "max_speed_m_per_s": speed,
                "heap_top_m": float(p.position[keep, 2].max() - joint[2]) if len(keep) else None}

    def _place_settled(self, fill: dict, target: float) -> None:
        """The settled fill (`_settled_fill`) into every loaded bucket: the same offsets from each
        joint (the buckets on the straight loaded strand differ by a shift), moving with the bucket."""
        spec, sim = self.spec, self.sim
        positions, velocities = self.machine.body_state_arrays()[0], self.machine.body_state_arrays()[2]
        owner: list[int] = []
        self.fill_placed_kg = []
        self.settled_fill = {k: v for k, v in fill.items()
                             if k in ("mass_kg", "settle_time_s", "max_speed_m_per_s", "heap_top_m")}
        for k in self.buckets:
            x = fill["offsets"] + positions[k]
            if spec.material == "wheat":
                grain = spec.wheat_template()
                sim.insert_clumps(grain, x, spec.material, fill["quaternions"], velocities[k])
                owner += [k] * (len(x) * grain.count)
            else:
                sim.insert_spheres(x, fill["diameters"], spec.material, velocity=np.broadcast_to(velocities[k], x.shape))
                owner += [k] * len(x)
            self.fill_placed_kg.append(fill["mass_kg"])
        self._owner = np.array(owner, int)
        self.fill_target_kg = target

    def _pack_single(self, d: float) -> None:
        """One sphere of diameter d [m] in each loaded bucket, at the lowest place inside its outline
        (1 mm clear of the wall), in the middle of its width, moving with the bucket."""
        wall = COUPLED_BUCKET_GEOMETRY.wall_thickness_m
        owner, self.fill_placed_kg = [], []
        rho = self.sim.materials.materials[self.sim.materials.index(self.spec.material)].density
        for k, poly in zip(self.buckets, self.head.bucket_outlines(self.machine, self.buckets)):
            lo, hi = poly.min(axis=0), poly.max(axis=0)
            gx, gz = np.meshgrid(np.linspace(lo[0], hi[0], 81), np.linspace(lo[1], hi[1], 81))
            pts = np.c_[gx.ravel(), gz.ravel()]
            inside = ~outside_convex(pts, poly, np.full(len(pts), -(0.5 * d + wall + 1e-3)))
            if not inside.any():
                raise ValueError(f"single_sphere: a sphere of {d * 1e3:.1f} mm does not fit into bucket {k}")
            x, z = pts[inside][np.argmin(pts[inside][:, 1])]
            v = self.machine.body_state_arrays()[2][k]
            self.sim.insert_spheres([[x, 0.0, z]], [d], self.spec.material, velocity=[v])
            owner.append(k)
            self.fill_placed_kg.append(rho * math.pi / 6 * d ** 3)
        self._owner = np.array(owner, int)
        self.fill_target_kg = float(self.fill_placed_kg[0])

    def _pack_grains(self, rho: float, target: float) -> None:
        """Wheat grains (`spec.wheat_template`) in each loaded bucket up to the fill grade's mass, on a
        lattice inside the bucket's outline from its bottom up: their long axes across the belt (y),
        5 % apart, hexagonal in the x-z plane (random bounding-sphere packing would fill a bucket to a
        tenth); they settle on the way up. Above the rim only over the bucket's plan."""
        from scipy.spatial.transform import Rotation

        from dembody.particles.multisphere import mass_properties

        spec, sim = self.spec, self.sim
        grain = spec.wheat_template()
        props = mass_properties(grain, rho)
        length = grain.extent(0)
        thick = 2.0 * float(grain.radii.max())
        wall = COUPLED_BUCKET_GEOMETRY.wall_thickness_m
        half_w = 0.5 * COUPLED_BUCKET_GEOMETRY.width_m - wall
        across = np.arange(-half_w + 0.525 * length, half_w - 0.5 * length + 1e-12, 1.05 * length)
        turn = Rotation.from_euler("z", 90.0, degrees=True)      # template x (the long axis) -> world y
        quaternion = np.tile(turn.as_quat()[[3, 0, 1, 2]], (len(across), 1))
        owner: list[int] = []
        self.fill_placed_kg = []
        for k, poly in zip(self.buckets, self.head.bucket_outlines(self.machine, self.buckets)):
            lo, hi = poly.min(axis=0), poly.max(axis=0)
            v = self.machine.body_state_arrays()[2][k]
            placed = 0.0
            step = 1.05 * thick
            # hexagonal in x-z (rows sqrt(3)/2 apart, every other one shifted by half a step): 15 %
            # denser than a square lattice, so less of the fill stands above the rim
            for row, z in enumerate(np.arange(lo[1] + 0.5 * step, hi[1] + 0.3, 0.5 * math.sqrt(3.0) * step)):
                if placed >= target:
                    break
                xs = np.arange(lo[0] + (0.5 + 0.5 * (row % 2)) * step, hi[0], step)
                pts = np.c_[xs, np.full(len(xs), z)]
                if z > hi[1]:
                    keep = (xs > lo[0] + length) & (xs < hi[0] - length)
                else:
                    keep = ~outside_convex(pts, poly, np.full(len(xs), -0.5 * thick - wall))
                for xk in xs[keep]:
                    if placed >= target:
                        break
                    centres = np.c_[np.full(len(across), xk), across, np.full(len(across), z)]
                    com = centres + turn.apply(props.centre_of_mass)
                    sim.insert_clumps(grain, com, spec.material, quaternion, v)
                    placed += props.mass * len(across)
                    owner += [k] * (len(across) * grain.count)
            self.fill_placed_kg.append(placed)
        self._owner = np.array(owner, int)
        self.fill_target_kg = target

    # ------------------------------------------------------------------ stepping
    @property
    def time(self) -> float:
        return self.sim.time

    def _rows(self) -> np.ndarray:
        return self.sim.particles.ids.astype(np.int64)

    def _drain(self) -> None:
        """Destinations of the grains the deletion regions removed."""
        outlines = None     # all buckets' outlines, computed once if grains reached the legs' bottom
        for region in self.sim.deletion_regions:
            for ids, pos, _mass in region.log:
                xz = pos[:, [0, 2]]
                inside = np.zeros(len(ids), bool)
                if region.name == "legs":
                    if outlines is None:
                        outlines = self.head.bucket_outlines(self.machine, range(self.machine.n))
                    for poly in outlines:
                        inside |= ~outside_convex(xz, poly, np.full(len(ids), 0.5 * self.spec.grain_diameters()[1]))
                for i, dest in zip(ids, self.head.destination_of(xz, inside, region.name)):
                    self.grains.destination[int(i)] = dest
            region.log.clear()

    def _sample(self) -> None:
        p = self.sim.particles
        ids = self._rows()
        g = self.grains
        pending = ~g.released[ids]
        if pending.any():
            rows = np.flatnonzero(pending)
            outlines = self.head.bucket_outlines(self.machine, self.buckets)
            joints = self.machine.body_state_arrays()[0][self.buckets][:, [0, 2]]
            for j, (k, poly) in enumerate(zip(self.buckets, outlines)):
                mine = rows[g.bucket[ids[rows]] == k]
                if not len(mine):
                    continue
                xz = p.position[mine][:, [0, 2]]
                out = outside_convex(xz, poly, p.radius[mine] + 0.5 * self.spec.grain_diameters()[1])
                g.settled[ids[mine[~out]]] = True
                if self.sim.time >= self.settle_time_s:
                    g.settled[ids[mine]] = True
                out &= g.settled[ids[mine]]
                if out.any():
                    r = mine[out]
                    gid = ids[r]
                    g.released[gid] = True
                    g.release_time[gid] = self.sim.time
                    g.release_angle[gid] = float(self.head.drum_angle(joints[j]))
                    g.release_state[gid] = np.c_[p.position[r][:, [0, 2]], p.velocity[r][:, [0, 2]]]
        if self.spec.single_sphere:
            self._track(ids)
        flying = g.released[ids]
        if flying.any() and len(self.throw_samples) < 4000:
            self.throw_samples.append(p.position[flying][::max(1, int(flying.sum()) // 200)][:, [0, 2]].copy())
        self._drain()

    def _track(self, ids: np.ndarray) -> None:
        """Single spheres: a sample (t, x, z, vx, vz, drum angle of the bucket [rad], its lip x, z) each."""
        p = self.sim.particles
        outlines = self.head.bucket_outlines(self.machine, self.buckets)
        joints = self.machine.body_state_arrays()[0][self.buckets][:, [0, 2]]
        # the lip: the outline's point farthest from the joint (the front wall's top edge)
        lips = [poly[np.argmax(np.linalg.norm(poly - joint, axis=1))] for poly, joint in zip(outlines, joints)]
        which = {k: j for j, k in enumerate(self.buckets)}
        for row, i in enumerate(ids):
            j = which[int(self.grains.bucket[i])]
            self.tracks.setdefault(int(i), []).append(np.r_[self.sim.time, p.position[row, [0, 2]], p.velocity[row, [0, 2]],
                                                            float(self.head.drum_angle(joints[j])), lips[j]])

    def advance(self, seconds: float) -> None:
        """Step for `seconds` [s] (whole sample intervals), following the grains."""
        for _ in range(max(1, int(round(seconds / (self.sample_steps * self.sim.dt))))):
            w0 = time.perf_counter()
            self.coupled.step(self.sample_steps)
            self._sample()
            self.wall_seconds += time.perf_counter() - w0

    def run_to_end(self, progress=None) -> None:
        """Step to `end_time_s`, then on (at most FLIGHT_EXTRA_S [s]) until less than IN_FLIGHT_SHARE
        of the mass is in flight: grains bounce about the hood for a while, and the destinations
        are final only once they have landed. Ends early once every grain has its destination. `progress(run)` after every 0.05 s."""
        limit = self.end_time_s + FLIGHT_EXTRA_S
        while self.sim.particles.count and (self.time < self.end_time_s or (
                self.in_flight_share() > IN_FLIGHT_SHARE and self.time < limit - 1e-12)):
            end = self.end_time_s if self.time < self.end_time_s else limit
            self.advance(min(0.05, end - self.time))
            if progress is not None:
                progress(self)

    # ------------------------------------------------------------------ result
    def in_flight_share(self) -> float:
        """Mass share of the grains released and not yet at a destination [-]."""
        dest = self.finish_destinations()
        flying = np.array([d == "in flight" for d in dest])
        return float(self.mass[flying].sum() / self.initial_kg) if len(dest) else 0.0

    def finish_destinations(self) -> list[str]:
        """Destinations of all grains now: the removed ones as found, the others in bucket / in flight."""
        g = self.grains
        out = list(g.destination)
        present = set(int(i) for i in self._rows())
        for i in range(len(out)):
            if not out[i]:
                out[i] = ("in flight" if g.released[i] else "in bucket") if i in present else "escaped"
        return out

    def result(self) -> dict:
        """The measures now (SI): destinations, per-bucket discharge angles, throw envelope, pole
        height class, mass balance, run facts."""
        spec, g = self.spec, self.grains
        dest = self.finish_destinations()
        counts = dg.count_destinations(dest, self.mass)
        per_bucket = []
        for k in self.buckets:
            mine = (g.bucket == k) & g.released
            # Grains that left before the bucket reached the head drum (-90 deg) spilled on the way up
            # (an overfilled heap settling): counted apart, not part of the discharge angles.
            early = mine & (g.release_angle < -0.5 * math.pi)
            start, end = dg.release_angles(g.release_angle[mine & ~early])
            per_bucket.append({"bucket": k, "grains": int((g.bucket == k).sum()), "released": int(mine.sum()),
                               "spilled_before_head": int(early.sum()),
                               "spilled_before_head_kg": float(self.mass[early].sum()),
                               "start_angle_deg": None if start is None else math.degrees(start),
                               "end_angle_deg": None if end is None else math.degrees(end)})
        starts = [b["start_angle_deg"] for b in per_bucket if b["start_angle_deg"] is not None]
        edges = [-180.0, 0.0, 30.0, 60.0, 90.0, 120.0, 180.0]
        angle = np.degrees(g.release_angle)
        by_angle = []
        for lo, hi in zip(edges[:-1], edges[1:]):
            sel = g.released & (angle >= lo) & (angle < hi)
            names = [dest[i] for i in np.flatnonzero(sel)]
            by_angle.append({"release_angle_deg": [lo, hi], "mass_kg": float(self.mass[sel].sum()),
                             "destinations": {d: names.count(d) for d in dg.DESTINATIONS if names.count(d)}})
        geo = COUPLED_BUCKET_GEOMETRY
        r_t = self.head.r_t
        pts = np.concatenate(self.throw_samples) if self.throw_samples else np.zeros((0, 2))
        accounted = sum(v["mass_kg"] for v in counts.values())
        return {"label": spec.label(), "spec": spec.model_dump(mode="json"), "head": self.head.to_dict(),
                "coarse_grain": CoarseGrain(spec.coarse_grain).to_dict() | {"diameters_m": list(spec.grain_diameters())},
                "time_step_s": self.sim.dt, "simulated_time_s": self.sim.time, "end_time_s": self.end_time_s,
                "wall_seconds": self.wall_seconds, "grains": len(dest), "loaded_buckets": self.buckets,
                "initial_kg": self.initial_kg, "destinations": counts,
                "fill": {"method": spec.fill_method, "settled": self.settled_fill,
                         "target_kg_per_bucket": self.fill_target_kg, "placed_kg": self.fill_placed_kg,
                         "bucket_volume_m3": float(self.fill_target_kg / (spec.fill * BULK_DENSITIES[spec.material])),
                         "bulk_density_kg_per_m3": BULK_DENSITIES[spec.material]},
                "mass_balance": {"initial_kg": self.initial_kg, "accounted_kg": accounted,
                                 "relative_error": abs(accounted - self.initial_kg) / self.initial_kg},
                "buckets": per_bucket, "discharge_start_deg_mean": float(np.mean(starts)) if starts else None,
                "by_release_angle": by_angle,
                "pole_height": dg.pole_height_class(spec.speed_m_per_s, r_t, r_t, r_t + geo.projection_m),
                "throw_envelope": envelope(pts)} | ({"single_sphere": self.single_sphere_result()}
                                                    if spec.single_sphere else {})

    def single_sphere_result(self) -> list[dict]:
        """Per single sphere: the drum angle [deg] at its release (the outline test); its track
        against the free-flight parabola from the release state over 0.3 m of path
        (`discharge.flight_check`); its last contact: the time [s], its bucket's drum angle [deg] and
        the sphere's distance [m] from the bucket's lip at the first sample of the free flight that
        contains the release."""
        g, out = self.grains, []
        for i in range(len(g.bucket)):
            track = np.array(self.tracks.get(i, np.zeros((0, 8))))
            entry = {"bucket": int(g.bucket[i]), "released": bool(g.released[i]),
                     "release_angle_deg": math.degrees(g.release_angle[i]) if g.released[i] else None}
            if g.released[i] and len(track) > 1:
                start = int(np.searchsorted(track[:, 0], g.release_time[i] - 1e-12))
                entry["flight"] = dg.flight_check(track[:, :5], start)
                first = dg.last_contact(track[:, :5], start)
                entry["last_contact"] = {"time_s": float(track[first, 0]), "drum_angle_deg": math.degrees(track[first, 5]),
                                         "distance_from_lip_m": float(np.hypot(*(track[first, 1:3] - track[first, 6:8]))),
                                         "speed_m_per_s": float(np.hypot(*track[first, 3:5]))}
            out.append(entry)
        return out


def _materials_part(material: str, smooth: bool = False) -> dict:
    """The case's materials: the calibrated PVC on steel, or the `wheat` preset (Table 5-5) on steel
    (wall friction 0.47) with the same contact model; `smooth`: friction and rolling friction 0 on
    the steel."""
    off = {"friction": 0.0, "rolling_friction": 0.0} if smooth else {}
    if material == "pvc":
        return pvc_steel_case_part(pair=off or None)
    return {"materials": {"wheat": {"preset": "wheat"}, "steel": {"preset": "steel"}},
            "interactions": [{"materials": ["wheat", "steel"], "friction": 0.47} | off],
            "contact": {"rolling": "epsd2"}}


def envelope(points_xz: np.ndarray, bins: int = 40) -> dict:
    """The band of throw samples (x, z) [m]: per x bin the lowest and highest z [m]."""
    if not len(points_xz):
        return {"x_m": [], "z_min_m": [], "z_max_m": []}
    edges = np.linspace(points_xz[:, 0].min(), points_xz[:, 0].max() + 1e-9, bins + 1)
    which = np.digitize(points_xz[:, 0], edges) - 1
    xs, lo, hi = [], [], []
    for b in range(bins):
        z = points_xz[which == b, 1]
        if len(z):
            xs.append(0.5 * (edges[b] + edges[b + 1]))
            lo.append(float(z.min()))
            hi.append(float(z.max()))
    return {"x_m": xs, "z_min_m": lo, "z_max_m": hi}


def plot_discharge(run: DischargeRun, result: dict, path: str | Path) -> Path:
    """Side view of the head: housing, grains coloured by speed, the throw envelope, the parabola of
    the first released grain."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 7))
    for line in run.head.polylines().values():
        ax.plot(line[:, 0], line[:, 1], "k-", lw=1.5)
    for poly in run.head.bucket_outlines(run.machine, range(run.machine.n)):
        if poly[:, 1].max() > run.head.bottom_z - 0.2:
            ax.plot(*np.r_[poly, poly[:1]].T, color="0.6", lw=0.8)
    p = run.sim.particles
    if p.count:
        sc = ax.scatter(p.position[:, 0], p.position[:, 2], s=4, c=np.linalg.norm(p.velocity, axis=1), cmap="jet")
        fig.colorbar(sc, ax=ax, label="grain speed [m/s]", shrink=0.7)
    env = result["throw_envelope"]
    if env["x_m"]:
        ax.fill_between(env["x_m"], env["z_min_m"], env["z_max_m"], color="tab:orange", alpha=0.2, label="throw band")
    g = run.grains
    on_drum = g.released & (g.release_angle >= -0.5 * math.pi)      # not the spill on the way up
    if on_drum.any():
        first = int(np.nanargmin(np.where(on_drum, g.release_time, np.inf)))
        x0, z0, vx, vz = g.release_state[first]
        track = dg.free_flight((x0, z0), (vx, vz), np.linspace(0.0, 0.4, 60))
        ax.plot(track[:, 0], track[:, 1], "r--", lw=1, label="free flight of the first grain released on the drum")
    lines = np.concatenate(list(run.head.polylines().values()))
    ax.set_xlim(lines[:, 0].min() - 0.1, lines[:, 0].max() + 0.1)     # the housing, not a stray grain's path
    ax.set_ylim(lines[:, 1].min() - 0.1, lines[:, 1].max() + 0.1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    d = result["destinations"]
    ax.set_title(f"{result['label']} at t = {run.time:.2f} s: chute {100 * d['chute']['fraction']:.0f} %, "
                 f"return {100 * d['return strand']['fraction']:.0f} %", fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def run_discharge(spec: DischargeSpec, out: str | Path | None = None, command: str | None = None,
                  progress=None) -> dict:
    """Run one discharge case to its end and return the result dict; with `out` also result.json,
    discharge.png, case.yaml and VTK of the end state."""
    run = DischargeRun(spec)
    run.run_to_end(progress)
    result = run.result() | {"command": command}
    if out is not None:
        from dembody.io.files import atomic_write_text, ensure_writable_folder
        from dembody.io.output import write_meshes_vtk, write_particles_vtk
        from dembody.studies.common import write_case_yaml

        folder = ensure_writable_folder(out)
        atomic_write_text(folder / "result.json", json.dumps(result, indent=2) + "\n")
        write_case_yaml(run.case, folder)
        plot_discharge(run, result, folder / "discharge.png")
        write_particles_vtk(run.sim, folder / "particles.vtu")
        write_meshes_vtk(run.sim, folder / "meshes.vtu")
        if command:
            atomic_write_text(folder / "command.txt", command + "\n")
    return result


# ---------------------------------------------------------------------- the study (--all)
#: The study of the issue: speeds x joint stiffness x fill x material (REFERENCE.md section 7, 5.2.4).
STUDY = {"speed_m_per_s": (1.0, 2.0, 4.0, 4.22), "stiffness_n_m_per_rad": (5e4, 4e5, 4e6), "fill": (0.5, 0.9),
         "material": ("pvc", "wheat")}


def study_specs(base: DischargeSpec, study: dict | None = None) -> list[DischargeSpec]:
    """The cases of `study` (default `STUDY`: a tuple of values per field) with the other fields of `base`."""
    import itertools

    study = STUDY if study is None else study
    names = list(study)
    return [spec_from(base.model_dump() | dict(zip(names, values)))
            for values in itertools.product(*(study[n] for n in names))]


def summary_of(result: dict) -> dict:
    """One row of the study table from a result dict (`DischargeRun.result`)."""
    spec, d = result["spec"], result["destinations"]
    buckets = result["buckets"]
    ends = [b["end_angle_deg"] for b in buckets if b["end_angle_deg"] is not None]
    spilled = sum(b["spilled_before_head_kg"] for b in buckets)
    return {"case": result["label"], "speed_m_per_s": spec["speed_m_per_s"],
            "stiffness_n_m_per_rad": spec["stiffness_n_m_per_rad"], "fill": spec["fill"], "material": spec["material"],
            "coarse_grain": spec["coarse_grain"], "loaded_buckets": spec["loaded_buckets"],
            "start_deg": result["discharge_start_deg_mean"], "end_deg": float(np.mean(ends)) if ends else None,
            "fractions": {k: v["fraction"] for k, v in d.items()},
            "spilled_before_head_fraction": spilled / result["initial_kg"],
            "class": result["pole_height"]["class"], "froude_squared": result["pole_height"]["froude_squared"],
            "mass_balance_error": result["mass_balance"]["relative_error"], "grains": result["grains"],
            "simulated_time_s": result["simulated_time_s"], "wall_seconds": result["wall_seconds"],
            "time_step_s": result["time_step_s"]}


def _run_case_task(fields: dict, folder: str, command: str | None) -> dict:
    return summary_of(run_discharge(DischargeSpec(**fields), folder, command=command))


def run_all(specs: list[DischargeSpec], folder: Path, scheduler: str | None = None, workers: int = 2,
            fresh: bool = False, progress: bool = True, command: str | None = None, timeout: float = 10.0) -> dict:
    """Run `specs` as independent Dask tasks, each into folder/<label>/ (resumable by case: one with a
    result.json of the same spec is skipped; a case runs minutes, so it restarts whole); writes
    folder/table.md and folder/study.json (rows, the findings of `study_findings`, the command).
    Returns {"cases": rows, "failed": {label: error}, "skipped": labels, "findings": ...}."""
    from dembody.io.files import atomic_write_text
    from dembody.studies.tasks import run_tasks

    labels = [s.label() for s in specs]
    if len(set(labels)) != len(labels):
        raise ValueError("discharge study: two cases share a label (speed, stiffness, fill, material)")
    todo, done = {}, {}
    for spec in specs:
        res = folder / spec.label() / "result.json"
        if not fresh and res.exists():
            data = json.loads(res.read_text())
            if data.get("spec") == spec.model_dump(mode="json"):
                done[spec.label()] = summary_of(data)
                continue
        todo[spec.label()] = (spec.model_dump(), str(folder / spec.label()), command)
    skipped = list(done)
    ran, failed = run_tasks(todo, _run_case_task, scheduler, workers, timeout, progress, "discharge cases",
                            total=len(specs), key_prefix="discharge")
    done |= ran
    rows = [done[label] for label in labels if label in done]
    findings = study_findings(rows)
    atomic_write_text(folder / "table.md", format_table(rows) + "\n\n" + format_findings(findings) + "\n")
    atomic_write_text(folder / "study.json", json.dumps({"cases": rows, "failed": failed, "findings": findings,
                                                         "command": command}, indent=2) + "\n")
    if rows:
        plot_study(rows, folder / "study.png")
    return {"cases": rows, "failed": failed, "skipped": skipped, "findings": findings}


def _pairs(rows: list[dict], field_name: str, a, b, where=None) -> list[tuple[dict, dict]]:
    """Rows that differ only in `field_name` (value a against value b), optionally filtered by `where(row)`."""
    keys = ("speed_m_per_s", "stiffness_n_m_per_rad", "fill", "material")
    index = {tuple(r[k] for k in keys): r for r in rows}
    out = []
    for r in rows:
        if r[field_name] != a or (where is not None and not where(r)):
            continue
        other = index.get(tuple(b if k == field_name else r[k] for k in keys))
        if other is not None:
            out.append((r, other))
    return out


def study_findings(rows: list[dict]) -> dict:
    """The dissertation's observations (section 5.2.4) tested on the study rows, with the numbers:
    soft joints (5e4) start earlier and spill more into the return strand than stiff ones (4e5,
    4e6); the fill grade has no visible effect at 4 m/s (start within 5 deg, chute share within 5
    points); wheat starts later than PVC; the pole-height class against the start angle (centrifugal:
    emptying starts before the top, gravity: after it)."""
    def diffs(pairs, key):
        return [a[key] - b[key] for a, b in pairs if a[key] is not None and b[key] is not None]

    def frac(pairs, name):
        return [a["fractions"][name] - b["fractions"][name] for a, b in pairs]

    def stats(values):
        return {"n": len(values), "mean": float(np.mean(values)) if values else None,
                "min": float(np.min(values)) if values else None, "max": float(np.max(values)) if values else None}

    out = {}
    for stiff in (4e5, 4e6):
        pairs = _pairs(rows, "stiffness_n_m_per_rad", 5e4, stiff)
        start, ret = diffs(pairs, "start_deg"), frac(pairs, "return strand")
        out[f"soft_vs_{stiff:g}"] = {
            "start_soft_minus_stiff_deg": stats(start), "return_share_soft_minus_stiff": stats(ret),
            "soft_starts_earlier": sum(d < 0 for d in start), "soft_spills_more": sum(d > 0 for d in ret),
            "pairs": len(pairs)}
    at4 = _pairs(rows, "fill", 0.9, 0.5, where=lambda r: r["speed_m_per_s"] == 4.0)
    start, chute = diffs(at4, "start_deg"), frac(at4, "chute")
    out["fill_at_4_m_per_s"] = {"start_0.9_minus_0.5_deg": stats(start), "chute_share_0.9_minus_0.5": stats(chute),
                                "no_visible_effect": bool(start) and max(map(abs, start)) <= 5.0
                                and max(map(abs, chute)) <= 0.05, "pairs": len(at4)}
    pairs = _pairs(rows, "material", "wheat", "pvc")
    start = diffs(pairs, "start_deg")
    out["wheat_vs_pvc"] = {"start_wheat_minus_pvc_deg": stats(start), "wheat_starts_later": sum(d > 0 for d in start),
                           "pairs": len(pairs)}
    classes = []
    for v in sorted({r["speed_m_per_s"] for r in rows}):
        sel = [r for r in rows if r["speed_m_per_s"] == v and r["start_deg"] is not None]
        if not sel:
            continue
        cls = sel[0]["class"]
        starts = [r["start_deg"] for r in sel]
        agree = (all(s < 0 for s in starts) if cls == "centrifugal" else all(s > 0 for s in starts)
                 if cls == "gravity" else None)
        classes.append({"speed_m_per_s": v, "froude_squared": sel[0]["froude_squared"], "class": cls,
                        "start_deg": stats(starts), "agrees_in_kind": agree})
    out["pole_height_rule"] = classes
    return out


def format_findings(f: dict) -> str:
    """The findings as Markdown lines."""
    def s(st, unit="deg", scale=1.0):
        if not st["n"]:
            return "no pairs"
        return (f"mean {scale * st['mean']:+.1f} {unit} ({scale * st['min']:+.1f} ... {scale * st['max']:+.1f}, "
                f"{st['n']} pairs)")
    lines = ["## Findings"]
    for key in ("soft_vs_400000", "soft_vs_4e+06"):
        g = f[key]
        lines.append(f"- soft (5e4) against {key.split('_vs_')[1]}: start {s(g['start_soft_minus_stiff_deg'])}, soft earlier "
                     f"in {g['soft_starts_earlier']} of {g['pairs']}; return-strand share "
                     f"{s(g['return_share_soft_minus_stiff'], 'points', 100)}, more in {g['soft_spills_more']}")
    g = f["fill_at_4_m_per_s"]
    lines.append(f"- fill 0.9 against 0.5 at 4 m/s: start {s(g['start_0.9_minus_0.5_deg'])}; chute share "
                 f"{s(g['chute_share_0.9_minus_0.5'], 'points', 100)}; no visible effect (5 deg, 5 points): "
                 f"{'yes' if g['no_visible_effect'] else 'no'}")
    g = f["wheat_vs_pvc"]
    lines.append(f"- wheat against PVC: start {s(g['start_wheat_minus_pvc_deg'])}, wheat later in "
                 f"{g['wheat_starts_later']} of {g['pairs']}")
    for c in f["pole_height_rule"]:
        agree = {True: "agrees", False: "does not agree", None: "mixed: either"}[c["agrees_in_kind"]]
        lines.append(f"- {c['speed_m_per_s']:g} m/s, Fr^2 {c['froude_squared']:.2f}, {c['class']}: start "
                     f"{c['start_deg']['min']:+.1f} ... {c['start_deg']['max']:+.1f} deg ({agree} in kind: "
                     "centrifugal before the top, gravity after it)")
    return "\n".join(lines)


def plot_study(rows: list[dict], path: str | Path) -> Path:
    """The study at a glance: per material (columns) the discharge start angle [deg] and the share
    thrown back down the return strand against the belt speed, one line per joint stiffness and fill."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    materials = sorted({r["material"] for r in rows})
    fig, axes = plt.subplots(2, len(materials), figsize=(5.5 * len(materials), 7), squeeze=False, sharex=True,
                             sharey="row")
    colours = {5e4: "tab:red", 4e5: "tab:blue", 4e6: "tab:green"}
    for j, material in enumerate(materials):
        for k in sorted({r["stiffness_n_m_per_rad"] for r in rows}):
            for fill, style in zip(sorted({r["fill"] for r in rows}), ("--", "-", ":", "-.") * 4):
                sel = sorted((r for r in rows if r["material"] == material and r["stiffness_n_m_per_rad"] == k
                              and r["fill"] == fill), key=lambda r: r["speed_m_per_s"])
                if not sel:
                    continue
                v = [r["speed_m_per_s"] for r in sel]
                kw = {"color": colours.get(k, "k"), "ls": style, "marker": "o", "ms": 3,
                      "label": f"k {k:g} N m/rad, fill {fill:g}"}
                axes[0, j].plot(v, [np.nan if r["start_deg"] is None else r["start_deg"] for r in sel], **kw)
                axes[1, j].plot(v, [100 * r["fractions"]["return strand"] for r in sel], **kw)
        axes[0, j].axhline(0.0, color="0.5", lw=0.8)
        axes[0, j].set_title(f"{material} (F = {rows[0]['coarse_grain']:g})")
        axes[0, j].set_ylabel("discharge start [deg from the top]")
        axes[1, j].set_ylabel("back down the return strand [% of mass]")
        axes[1, j].set_xlabel("belt speed [m/s]")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def format_table(rows: list[dict]) -> str:
    """Markdown table of the study rows."""
    head = ("| case | v [m/s] | k [N m/rad] | fill | material | F | start [deg] | end [deg] | chute | return | "
            "loaded | carried over | spilled before head | class | grains | t_sim [s] | wall [s] |")
    from dembody.studies.common import or_dash as f
    from dembody.studies.common import table_head
    lines = table_head(head)
    for r in rows:
        fr = r["fractions"]
        lines.append(f"| {r['case']} | {r['speed_m_per_s']:g} | {r['stiffness_n_m_per_rad']:g} | {r['fill']:g} | "
                     f"{r['material']} | {r['coarse_grain']:g} | {f(r['start_deg'], '.1f')} | {f(r['end_deg'], '.1f')} | "
                     f"{fr['chute']:.3f} | {fr['return strand']:.3f} | {fr['loaded strand']:.3f} | "
                     f"{fr['carried over']:.3f} | {r['spilled_before_head_fraction']:.3f} | {r['class']} | "
                     f"{r['grains']} | {r['simulated_time_s']:.2f} | {r['wall_seconds']:.0f} |")
    return "\n".join(lines)
