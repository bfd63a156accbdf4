"""Run outputs: particle VTK series with a ParaView collection, the time-series CSV, checkpoints."""

from __future__ import annotations

import csv
import io
import os
from dataclasses import asdict, fields
from pathlib import Path

import meshio
import numpy as np

from dembody.engine.simulation import Diagnostics, Simulation
from dembody.io.files import atomic_write_bytes, atomic_write_text, temporary_sibling

TIMESERIES_COLUMNS = [f.name for f in fields(Diagnostics)]


def _write_vtu(mesh: meshio.Mesh, path: str | Path) -> None:
    """Write a VTK unstructured grid through a temporary file and a rename."""
    path = Path(path)
    tmp = temporary_sibling(path, ".vtu")
    try:
        meshio.write(tmp, mesh, file_format="vtu")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_particles_vtk(sim: Simulation, path: str | Path) -> None:
    """Particles as a VTK unstructured grid of vertices (.vtu) with radius, velocity, ids and loads
    as point data; in ParaView show them with the Point Gaussian representation scaled by radius."""
    p = sim.particles
    n = p.count
    order = np.argsort(p.ids, kind="stable")  # the same particle keeps its row across frames
    mesh = meshio.Mesh(
        points=p.position[order] if n else np.zeros((0, 3)),
        cells=[("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))],
        point_data={
            "radius": p.radius[order], "diameter": 2.0 * p.radius[order], "velocity": p.velocity[order],
            "angular_velocity": p.angular_velocity[order], "force": p.force[order],
            "id": p.ids[order].astype(np.int64), "material": p.material[order].astype(np.int32),
            "speed": np.linalg.norm(p.velocity[order], axis=1) if n else np.zeros(0),
        },
    )
    _write_vtu(mesh, path)


def write_collection(path: str | Path, entries: list[tuple[float, str]]) -> None:
    """ParaView collection (.pvd) listing (time [s], relative file) entries."""
    lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    lines += [f'    <DataSet timestep="{t:.9g}" group="" part="0" file="{f}"/>' for t, f in entries]
    lines += ["  </Collection>", "</VTKFile>", ""]
    atomic_write_text(path, "\n".join(lines))


def read_collection(path: str | Path) -> list[tuple[float, str]]:
    """Entries of a collection written by `write_collection`."""
    import xml.etree.ElementTree as ET

    path = Path(path)
    if not path.exists():
        return []
    root = ET.parse(path).getroot()
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


def write_meshes_vtk(sim: Simulation, path: str | Path) -> None:
    """All body meshes in their current world position as one VTK grid of triangles (.vtu), with the
    body index as cell data."""
    tri = sim.meshes.tri_world
    n = len(tri)
    mesh = meshio.Mesh(points=tri.reshape(-1, 3), cells=[("triangle", np.arange(3 * n, dtype=np.int64).reshape(-1, 3))],
                       cell_data={"body": [sim.meshes.tri_body.astype(np.int32)]})
    _write_vtu(mesh, path)


BODY_COLUMNS = ["time", "step", "body", "fx", "fy", "fz", "tx", "ty", "tz", "mean_fx", "mean_fy", "mean_fz",
                "mean_tx", "mean_ty", "mean_tz", "ref_x", "ref_y", "ref_z"]


def body_rows(sim: Simulation) -> list[dict]:
    """One row per body: loads now and mean since the last output (torques about the reference point)."""
    mean = sim.take_mean_body_loads()
    rows = []
    for k, b in enumerate(sim.bodies):
        ref = b.reference_point_world()
        values = [sim.time, sim.step_count, b.name, *b.force, *b.torque, *mean[k], *ref]
        rows.append(dict(zip(BODY_COLUMNS, values)))
    return rows


class TimeSeries:
    """A run's CSV file (one row per output and item), rewritten atomically on every append so a
    crash never leaves a torn line."""

    def __init__(self, path: str | Path, columns: list[str] | None = None) -> None:
        self.path = Path(path)
        self.columns = columns or TIMESERIES_COLUMNS
        self.rows: list[dict] = []

    def load(self, up_to_step: int | None = None) -> None:
        """Read existing rows (those with step <= up_to_step, when given)."""
        if not self.path.exists():
            return
        with open(self.path, newline="") as f:
            for row in csv.DictReader(f):
                if up_to_step is None or int(row["step"]) <= up_to_step:
                    self.rows.append(row)

    def append(self, d: Diagnostics | list[dict]) -> None:
        """Add a row (diagnostics) or rows (dicts) and rewrite the file."""
        self.rows.extend(d if isinstance(d, list) else [asdict(d)])
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=self.columns, lineterminator="\n")
        writer.writeheader()
        for row in self.rows:
            writer.writerow(row)
        atomic_write_text(self.path, buf.getvalue())


def write_checkpoint(sim: Simulation, path: str | Path) -> None:
    """Complete state for an exact restart, written atomically (.npz)."""
    buf = io.BytesIO()
    np.savez(buf, **sim.state_dict())
    atomic_write_bytes(path, buf.getvalue())


def read_checkpoint(path: str | Path) -> dict[str, np.ndarray]:
    """Arrays of a checkpoint."""
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def latest_checkpoint(folder: str | Path) -> Path | None:
    """The checkpoint with the highest step in `folder`, or None."""
    folder = Path(folder)
    found = sorted(folder.glob("checkpoint_*.npz"))
    return found[-1] if found else None
