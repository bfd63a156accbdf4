"""The bucket belt coupled to the DEM engine: 89 bucket bodies with the parametric bucket mesh,
driven by `MachineBucketBelt` through `CoupledSimulation` (array path), optional PVC spheres.

`belt_simulation` is the set-up shared by the coupling benchmark (benchmarks/elevator_coupling.py)
and the tests; studies with bulk (the boot, the feed) build on it.
"""

from __future__ import annotations

import numpy as np

from dembody.coupling import CoupledSimulation
from dembody.elevator.bucket_belt import BUCKET_TO_BODY, BucketBeltParams, MachineBucketBelt
from dembody.engine.simulation import ContactSettings, Simulation
from dembody.geometry.bucket import BucketGeometry
from dembody.materials import MaterialTable, preset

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


def belt_simulation(params: BucketBeltParams | None = None, geometry: BucketGeometry | None = None,
                    loaded_buckets=(), diameter: float = 0.006, per_bucket: int = 3, dt: float = 5e-5,
                    use_arrays: bool = True) -> tuple[CoupledSimulation, MachineBucketBelt]:
    """A coupled elevator: `MachineBucketBelt(params)`, one steel body per bucket with the mesh of
    `geometry` (default `COUPLED_BUCKET_GEOMETRY`), PVC spheres resting in `loaded_buckets`.
    Returns (coupled simulation, machine); `use_arrays` picks the coupling's array or dict path."""
    machine = MachineBucketBelt(params)
    g = geometry if geometry is not None else COUPLED_BUCKET_GEOMETRY
    table = MaterialTable()
    table.add(preset("pvc"), "pvc")
    table.add(preset("steel"), "steel")
    p, r_t = machine.params, machine.params.pitch_radius_m
    reach = r_t + g.projection_m + 0.05
    domain = ((-reach, -g.width_m, -reach), (reach, g.width_m, p.axis_distance_m + reach))
    sim = Simulation(table, ContactSettings(rolling="epsd2"), dt=dt, domain=domain,
                     bodies=machine.bucket_bodies(g), max_impact_speed=2.0 * p.belt_speed_m_per_s)
    if len(loaded_buckets):
        centres = spheres_in_buckets(machine, g, loaded_buckets, diameter, per_bucket)
        sim.insert_spheres(centres, np.full(len(centres), diameter), "pvc")
    return CoupledSimulation(sim, machine, use_arrays=use_arrays), machine
