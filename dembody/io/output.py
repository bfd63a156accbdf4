"""Run outputs: particle, mesh and wall VTK series with ParaView collections, a pvpython script that
opens them, the time-series CSVs (column names end in their unit: `time_s`, `fx_N`, `tx_N_m`), checkpoints."""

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
from dembody.io.wall_surfaces import wall_surfaces


def _column(name: str, unit: str) -> str:
    """CSV column of a quantity: its name with the unit as suffix (`time_s`, `tx_N_m`); none for counts."""
    return f"{name}_{unit.replace(' ', '_')}" if unit else name


DIAGNOSTIC_COLUMNS = {f.name: _column(f.name, f.metadata["unit"]) for f in fields(Diagnostics)}
MACHINE_ENERGY_COLUMN = "machine_energy_J"  # the machine's own energy signal `energy_J`, coupled runs only
TIMESERIES_COLUMNS = list(DIAGNOSTIC_COLUMNS.values())
# Columns of files written before the unit suffixes, as they are read back on a restart.
LEGACY_COLUMNS = {"time": "time_s", "kinetic_energy": "kinetic_energy_J", "deleted_mass": "deleted_mass_kg",
                  "inserted_mass": "inserted_mass_kg", **{c: c + "_N" for c in ("fx", "fy", "fz")},
                  **{c: c + "_N_m" for c in ("tx", "ty", "tz")},
                  **{f"mean_{c}": f"mean_{c}_N" for c in ("fx", "fy", "fz")},
                  **{f"mean_{c}": f"mean_{c}_N_m" for c in ("tx", "ty", "tz")},
                  **{f"ref_{c}": f"ref_{c}_m" for c in "xyz"}}


def timeseries_columns(machine_energy: bool = False) -> list[str]:
    """Columns of timeseries.csv; with `machine_energy`, the machine's energy [J] last."""
    return TIMESERIES_COLUMNS + ([MACHINE_ENERGY_COLUMN] if machine_energy else [])


def diagnostics_row(d: Diagnostics, machine_energy: float | None = None) -> dict:
    """A row of timeseries.csv: the diagnostics under their column names (plus the machine's energy [J])."""
    row = {DIAGNOSTIC_COLUMNS[k]: v for k, v in asdict(d).items()}
    if machine_energy is not None:
        row[MACHINE_ENERGY_COLUMN] = machine_energy
    return row


MACHINE_ENERGY_SIGNALS = ("energy_J", "energy")  # built-in machines; FMU outputs are named by the FMU


def machine_energy(machine) -> float | None:
    """The energy [J] a machine model reports as its signal `energy_J` (FMUs: the output `energy`):
    its mechanical energy as the model defines it (the pendulum's kinetic + potential), or None when
    it reports none (the motor-rotor model, FMUs without such an output)."""
    signals = getattr(machine, "signals", None)
    if signals is None:
        return None
    try:
        values = signals()
    except Exception:  # a machine whose signals cannot be read now reports no energy
        return None
    for name in MACHINE_ENERGY_SIGNALS:
        if name in values:
            return float(values[name])
    return None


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
    as point data (members of multisphere grains also with their `grain` id, -1 for free spheres,
    and the grain's `grain_orientation` quaternion); in ParaView show them with the Point Gaussian
    representation scaled by radius."""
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
            "grain": p.clump[order].astype(np.int64),
            "grain_orientation": _grain_orientations(sim)[order],
        },
    )
    _write_vtu(mesh, path)


def _grain_orientations(sim: Simulation) -> np.ndarray:
    """Per particle row the quaternion (w, x, y, z) of its multisphere grain's principal frame
    (1, 0, 0, 0 for free spheres) [n, 4]."""
    p = sim.particles
    q = np.tile([1.0, 0.0, 0.0, 0.0], (p.count, 1))
    clumps = sim.state.clumps
    if clumps.count:
        rows, grain = clumps.member_rows(p)
        q[rows] = clumps.quaternion[grain]
    return q


def write_collection(path: str | Path, entries: list[tuple[float, str]], comment: str | None = None) -> None:
    """ParaView collection (.pvd) listing (time [s], relative file) entries; `comment` goes in an XML comment."""
    lines = ['<?xml version="1.0"?>']
    if comment:
        lines.append(f"<!-- {comment.replace('--', '- -')} -->")
    lines += ['<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">', "  <Collection>"]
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
    sim.meshes.pose_all()  # bodies far from the particles may not be posed yet (cull_far_bodies)
    tri = sim.meshes.tri_world
    n = len(tri)
    mesh = meshio.Mesh(points=tri.reshape(-1, 3), cells=[("triangle", np.arange(3 * n, dtype=np.int64).reshape(-1, 3))],
                       cell_data={"body": [sim.meshes.tri_body.astype(np.int32)]})
    _write_vtu(mesh, path)


def write_walls_vtk(sim: Simulation, path: str | Path) -> list[str]:
    """The analytic walls at the simulation's time as one VTK grid of triangles (.vtu): planes clipped
    to the domain, box faces, rectangles, cylinders (translated and turned by their motion), with the
    cell arrays `wall_id` (index in the case's walls; see the returned names) and `material` (index).
    Returns the walls' names by wall_id."""
    surfaces = wall_surfaces(list(sim.model.walls), sim.materials.index, sim.domain, sim.time)
    mesh = meshio.Mesh(points=surfaces.points, cells=[("triangle", surfaces.triangles)],
                       cell_data={"wall_id": [surfaces.wall_id], "material": [surfaces.material]})
    _write_vtu(mesh, path)
    return surfaces.names


def wall_legend(names: list[str]) -> str:
    """`wall_id` legend for the walls' collection: "wall_id 0 = bin, 1 = lid"."""
    return "wall_id " + ", ".join(f"{k} = {n}" for k, n in enumerate(names))


PARAVIEW_SCRIPT = '''"""Open this run's scene in ParaView (written by dembody).

    pvpython paraview_scene.py                          interactive window
    pvpython paraview_scene.py --screenshot scene.png   save an image of the last frame and exit
    paraview --script=paraview_scene.py                 in the ParaView GUI (or View > Python Shell > Run Script)

Particles as Point Gaussian spheres scaled by `radius` [m] and coloured by `speed` [m/s]; walls
(walls.pvd{walls_note}) and body meshes (meshes.pvd) as semi-transparent surfaces. Use the time
controls to play the series.
"""
import os
import sys

from paraview.simple import (ColorBy, GetActiveCamera, GetActiveViewOrCreate, GetAnimationScene, PVDReader,
                             Render, ResetCamera, SaveScreenshot, Show)

HERE = os.path.dirname(os.path.abspath(__file__)) if "__file__" in globals() else os.getcwd()
view = GetActiveViewOrCreate("RenderView")


def surface(name, color, opacity):
    """Show a surface series of this folder (if it is there) in one colour, semi-transparent."""
    path = os.path.join(HERE, name)
    if not os.path.exists(path):
        return None
    display = Show(PVDReader(registrationName=name, FileName=path), view)
    display.SetRepresentationType("Surface")
    ColorBy(display, None)
    display.AmbientColor = display.DiffuseColor = color
    display.Opacity = opacity
    return display


particles_path = os.path.join(HERE, "particles.pvd")
if os.path.exists(particles_path):
    particles = Show(PVDReader(registrationName="particles.pvd", FileName=particles_path), view)
    particles.SetRepresentationType("Point Gaussian")
    particles.ShaderPreset = "Sphere"
    particles.ScaleByArray = 1
    particles.SetScaleArray = ["POINTS", "radius"]
    particles.UseScaleFunction = 0  # the radius [m] itself is the glyph radius
    particles.GaussianRadius = 1.0
    ColorBy(particles, ("POINTS", "speed"))
    particles.RescaleTransferFunctionToDataRange(True, False)
    particles.SetScalarBarVisibility(view, True)
surface("walls.pvd", [0.75, 0.75, 0.8], 0.3)
surface("meshes.pvd", [0.8, 0.6, 0.4], 0.5)

scene = GetAnimationScene()
scene.UpdateAnimationUsingDataTimeSteps()
view.CameraPosition = {camera_position}
view.CameraFocalPoint = {camera_focus}
view.CameraViewUp = {camera_up}
ResetCamera(view)
GetActiveCamera().Dolly(1.1)
Render(view)

if "--screenshot" in sys.argv:
    scene.AnimationTime = scene.EndTime
    SaveScreenshot(sys.argv[sys.argv.index("--screenshot") + 1], view, ImageResolution=[1280, 960])
elif sys.argv and os.path.basename(sys.argv[0]) == "paraview_scene.py":  # pvpython: keep the window open
    from paraview.simple import Interact

    Interact(view)
'''


def write_paraview_script(path: str | Path, domain, gravity, wall_names: list[str] | None = None) -> None:
    """A pvpython script that opens the run's particles.pvd, walls.pvd and meshes.pvd (those present):
    particles as Point Gaussian scaled by radius, coloured by speed; walls and meshes semi-transparent.
    The camera looks at the domain (lower, upper) [m] from the side, a little from above, up against
    `gravity` [m/s^2]; without gravity it looks along the domain's thinnest axis."""
    lo, hi = np.asarray(domain[0], float), np.asarray(domain[1], float)
    centre = 0.5 * (lo + hi)
    size = float(np.linalg.norm(hi - lo)) + 1e-3
    g = np.asarray(gravity, float)
    if np.linalg.norm(g) > 0:
        up = -g / np.linalg.norm(g)
        # look along a horizontal diagonal, a little from above
        side = np.array([1.0, -1.0, 0.0]) if abs(up[2]) > 0.5 else np.array([0.0, -1.0, 1.0])
        side = side - np.dot(side, up) * up
        side /= np.linalg.norm(side)
        eye = centre + 2.0 * size * (side + 0.35 * up)
    else:
        extent = hi - lo
        thin = int(np.argmin(extent))
        others = [k for k in range(3) if k != thin]
        up = np.eye(3)[max(others, key=lambda k: (extent[k], k))]  # the longer of the others (the later on a tie)
        eye = centre + 2.0 * size * np.eye(3)[thin]

    def fmt(v):
        return "[" + ", ".join(f"{float(x) + 0.0:.6g}" for x in v) + "]"  # + 0.0: no "-0"

    note = f"; {wall_legend(wall_names)}" if wall_names else ""
    text = PARAVIEW_SCRIPT.format(walls_note=note, camera_position=fmt(eye), camera_focus=fmt(centre),
                                  camera_up=fmt(up))
    atomic_write_text(path, text)


BODY_COLUMNS = ["time_s", "step", "body", "fx_N", "fy_N", "fz_N", "tx_N_m", "ty_N_m", "tz_N_m",
                "mean_fx_N", "mean_fy_N", "mean_fz_N", "mean_tx_N_m", "mean_ty_N_m", "mean_tz_N_m",
                "ref_x_m", "ref_y_m", "ref_z_m"]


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
                    self.rows.append({LEGACY_COLUMNS.get(k, k): v for k, v in row.items()})

    def append(self, d: Diagnostics | dict | list[dict]) -> None:
        """Add a row (diagnostics or a dict by column) or rows (dicts) and rewrite the file."""
        if isinstance(d, Diagnostics):
            d = diagnostics_row(d)
        self.rows.extend(d if isinstance(d, list) else [d])
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=self.columns, lineterminator="\n")
        writer.writeheader()
        for row in self.rows:
            writer.writerow(row)
        atomic_write_text(self.path, buf.getvalue())


def write_checkpoint(sim, path: str | Path) -> None:
    """Complete state for an exact restart, written atomically (.npz): `sim.state_dict()` of a
    `Simulation`, or of a `CoupledSimulation` (then with the `machine/...` and `coupling/...` keys)."""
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
