"""Shared fixtures and builders for the tests."""

from __future__ import annotations

import numpy as np
import pytest

from dembody.engine.simulation import ContactSettings, Simulation
from dembody.materials import MaterialTable, preset


def table_of(*materials) -> MaterialTable:
    """A material table holding the given (material, preset name) pairs."""
    table = MaterialTable()
    for material, preset_name in materials:
        table.add(material, preset_name)
    return table


def single_material_sim(walls=(), dt=1e-6, gravity=(0.0, 0.0, 0.0), contact=None, **material_changes) -> Simulation:
    """A simulation with one PVC-like material 'm' used by particles and walls."""
    table = table_of((preset("pvc", name="m", **material_changes), "pvc"))
    return Simulation(table, contact or ContactSettings(), dt=dt, gravity=gravity,
                      domain=((-1, -1, -1), (1, 1, 1)), walls=list(walls))


@pytest.fixture
def rng():
    """Seeded generator."""
    return np.random.default_rng(12345)
