"""The bucket belt coupled to the DEM engine: 89 bucket bodies with the parametric bucket mesh,
driven by `MachineBucketBelt` through `CoupledSimulation` (array path), optional PVC spheres.

`belt_simulation` is the set-up shared by the coupling benchmark (benchmarks/elevator_coupling.py)
and the tests; studies with bulk (the boot, the feed) build on it.
"""

from __future__ import annotations

import numpy as np

from dembody.coupling import CoupledSimulation
from dembody.elevator.bucket_belt import BUCKET_TO_BODY, BucketBeltParams, MachineBucketBelt
from dembody.geometry.bucket import BucketGeometry
from dembody.io.build import build_simulation
from dembody.io.case import Case, parse_case
from dembody.studies.common import mesh_entry, pvc_steel_case_part

#: Coarse default bucket for coupled runs: 512 triangles instead of 2372 (sheet mass within 0.3 %).
COUPLED_BUCKET_GEOMETRY = BucketGeometry(element_size_m=0.03, arc_segments=4)


def spheres_in_buckets(machine: MachineBucketBelt, geometry: BucketGeometry, buckets, diameter: float,
                       per_bucket: int = 3) -> np.ndarray:
    """Centres [m] of `per_bucket` spheres of `diameter` [m] side by side (along the width) just above
    the flat inner bottom of each bucket in `buckets` (indices), at the machine's current poses."""
    t, r = geometry.wall_thickness_m, 0.5 * diameter
    z_bottom = -geometry.resolved_mount_height() + t
    x_mid = t + geometry.bottom_radius_m + 0.5 * max(geometry.inner_bottom_length() - geometry.bottom_radius_m, 0.0)
    ys = (np.arange(per_bucket) - 0.5 * (per_bucket - 1)) * 1.2 * diameter
    local_bucket = np.c_[np.full(per_bucket, x_mid), ys, np.full(per_bucket, z_bottom + r + 0.2 * r)]
    local_body = local_bucket @ BUCKET_TO_BODY.T
    world = machine.posed_vertices(local_body)          # [n, per_bucket, 3]
    return world[np.asarray(buckets, int)].reshape(-1, 3)


def belt_case(machine: MachineBucketBelt, geometry: BucketGeometry | None = None, loaded_buckets=(),
              diameter: float = 0.006, per_bucket: int = 3, dt: float = 5e-5) -> Case:
    """The case of a coupled elevator: one steel body per bucket of `machine` (its body names, posed
    and moving as the machine is now) with the mesh of `geometry` (default `COUPLED_BUCKET_GEOMETRY`),
    PVC spheres resting in `loaded_buckets`; `time.end` is nominal (1 s): the caller steps."""
    g = geometry if geometry is not None else COUPLED_BUCKET_GEOMETRY
    p, r_t = machine.params, machine.params.pitch_radius_m
    reach = r_t + g.projection_m + 0.05
    bodies = []
    for b in machine.bucket_bodies(g):
        bodies.append({"name": b.name, "material": b.material, "meshes": [mesh_entry(m) for m in b.meshes],
                       "position": b.position.tolist(), "quaternion": b.quaternion.tolist(),
                       "velocity": b.velocity.tolist(), "angular_velocity": b.angular_velocity.tolist()})
    centres = spheres_in_buckets(machine, g, loaded_buckets, diameter, per_bucket) if len(loaded_buckets) else []
    return parse_case({
        "name": "coupled_belt",
        "description": "bucket belt coupled to the DEM engine",
        "domain": {"min": (-reach, -g.width_m, -reach), "max": (reach, g.width_m, p.axis_distance_m + reach)},
        **pvc_steel_case_part(),
        "bodies": bodies,
        "spheres": [{"material": "pvc", "position": c.tolist(), "diameter": diameter} for c in centres],
        "time": {"step": dt, "end": 1.0, "max_impact_speed": 2.0 * p.belt_speed_m_per_s},
    }, "coupled belt")


def belt_simulation(params: BucketBeltParams | None = None, geometry: BucketGeometry | None = None,
                    loaded_buckets=(), diameter: float = 0.006, per_bucket: int = 3, dt: float = 5e-5,
                    use_arrays: bool = True) -> tuple[CoupledSimulation, MachineBucketBelt]:
    """A coupled elevator: `MachineBucketBelt(params)` and the simulation of `belt_case` (one steel
    body per bucket, PVC spheres resting in `loaded_buckets`). Returns (coupled simulation,
    machine); `use_arrays` picks the coupling's array or dict path."""
    machine = MachineBucketBelt(params)
    sim = build_simulation(belt_case(machine, geometry, loaded_buckets, diameter, per_bucket, dt))
    return CoupledSimulation(sim, machine, use_arrays=use_arrays), machine
