"""Shared fixtures and builders for the tests."""

from __future__ import annotations

import zipfile
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from dembody.engine.simulation import ContactSettings, Simulation
from dembody.engine.walls import WallBox, WallCylinder, WallPlane, WallRectangle
from dembody.io.build import build_simulation
from dembody.io.case import Case, parse_case
from dembody.materials import MaterialTable

WALL_TYPES = {WallPlane: "plane", WallRectangle: "rectangle", WallBox: "box", WallCylinder: "cylinder"}


def table_of(*materials) -> MaterialTable:
    """A material table holding the given (material, preset name) pairs."""
    table = MaterialTable()
    for material, preset_name in materials:
        table.add(material, preset_name)
    return table


def wall_entry(wall) -> dict:
    """A wall object (`WallPlane`, `WallRectangle`, `WallBox`, `WallCylinder`) as a case entry."""
    entry = {"type": WALL_TYPES[type(wall)]}
    for key, value in asdict(wall).items():
        key = {"min_corner": "min", "max_corner": "max"}.get(key, key)
        if isinstance(value, dict):  # the motion
            value = {k: np.asarray(v, float).tolist() if k == "velocity" else v for k, v in value.items()}
        elif isinstance(value, (tuple, list, np.ndarray)):
            value = np.asarray(value, float).tolist()
        entry[key] = value
    return entry


def single_material_case(walls=(), dt=1e-6, gravity=(0.0, 0.0, 0.0), contact=None, **material_changes) -> Case:
    """The case of `single_material_sim` (`time.end` nominal: the tests step)."""
    return parse_case({
        "domain": {"min": (-1, -1, -1), "max": (1, 1, 1)},
        "gravity": gravity,
        "materials": {"m": {"preset": "pvc", **material_changes}},
        "contact": (contact or ContactSettings()).model_dump(),
        "walls": [wall_entry(w) for w in walls],
        "time": {"step": dt, "end": 1.0},
    }, "single-material test case")


def single_material_sim(walls=(), dt=1e-6, gravity=(0.0, 0.0, 0.0), contact=None, **material_changes) -> Simulation:
    """A simulation with one PVC-like material 'm' used by particles and walls."""
    return build_simulation(single_material_case(walls, dt, gravity, contact, **material_changes))


def small_bed_case(name: str, count: int, seed: int, step: float, end: float, output: dict) -> dict:
    """The case dict of a small PVC bed for the run, CLI and stop tests: `count` grains of 3-5 mm
    (`seed`) packed in the lower 60 mm of an open steel box of 30 x 30 x 100 mm (also the domain);
    time step `step` [s] up to `end` [s], the `output` section as given."""
    return {
        "name": name,
        "domain": {"min": [0, 0, 0], "max": [0.03, 0.03, 0.1]},
        "materials": {"pvc": {"preset": "pvc"}, "steel": {"preset": "steel"}},
        "particles": [{"material": "pvc", "size": {"distribution": "uniform", "min_diameter": 0.003,
                                                   "max_diameter": 0.005},
                       "region": {"type": "box", "min": [0, 0, 0], "max": [0.03, 0.03, 0.06]}, "count": count,
                       "seed": seed}],
        "walls": [{"type": "box", "material": "steel", "min": [0, 0, 0], "max": [0.03, 0.03, 0.1], "open_top": True}],
        "time": {"step": step, "end": end},
        "output": output,
    }


def without_serialization(fmu: Path, folder: Path) -> Path:
    """A copy of the FMU whose modelDescription.xml does not declare canSerializeFMUstate."""
    target = folder / "no_serialize.fmu"
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(target, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'canSerializeFMUstate="true"', b'canSerializeFMUstate="false"')
            dst.writestr(item, data)
    return target


@pytest.fixture
def rng():
    """Seeded generator."""
    return np.random.default_rng(12345)
