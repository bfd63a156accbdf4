"""The static model of a simulation: everything fixed once it is built.

`ContactSettings` is the contact-model choice (also the `contact` section of a case file: one
definition). `SimulationModel` is frozen: the material and pair tables, the contact-model codes the
kernels take, gravity, domain, time step, the walls as specified, and the bodies' triangles in their
body frames with the bodies' materials and reference points. What changes during a run lives in
`SimulationState` (dembody/engine/state.py) and `BodyMeshes` (dembody/engine/body_meshes.py).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from dembody.bodies import RigidBody
from dembody.engine.walls import Wall
from dembody.materials import MaterialTable
from dembody.physics import contact as laws


def _settings_error(err: ValidationError) -> str:
    """One line per problem of a `ContactSettings` call, naming the field, the value and what is allowed."""
    lines = []
    for e in err.errors():
        field = ".".join(str(p) for p in e["loc"])
        if e["type"] == "literal_error":
            lines.append(f"contact.{field} = {e['input']!r} is unknown; allowed: {e['ctx']['expected'].replace(' or ', ', ').replace(chr(39), '')}")
        elif e["type"] == "extra_forbidden":
            lines.append(f"contact.{field} is unknown; allowed: {', '.join(ContactSettings.model_fields)}")
        elif "error" in e.get("ctx", {}):
            lines.append(str(e["ctx"]["error"]))
        else:
            lines.append(f"contact.{field} = {e['input']!r} is invalid; allowed: {e['msg'].lower()}")
    return "; ".join(lines)


class ContactSettings(BaseModel):
    """Contact model choice: `normal` 'hertz' | 'hooke'; `rolling` 'none' | 'cdt' | 'epsd' | 'epsd2';
    `limit_normal_force` clamps the damped normal force at zero (off by default: the restitution then
    equals e); `friction_convention` 'dembody' (the Coulomb limit caps spring plus damping at
    mu max(F_n, 0)) | 'liggghts' (LIGGGHTS 3.8: the spring alone against mu |F_n|, damping added while
    sticking, rolling limit with |F_n|, rolling at walls on the particle's own spin; for side-by-side
    runs, docs/performance.md); `epsd_damping_ratio` viscous part of EPSD [-]; Hooke stiffnesses [N/m]
    (tangential default 2/7 of normal). Cohesion (SJKR) acts where a material pair has a cohesion
    energy density > 0. Frozen: the choice is fixed per simulation. Also the case file's `contact`
    section (unknown fields are errors)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    normal: Literal[tuple(laws.NORMAL_MODELS)] = "hertz"
    rolling: Literal[tuple(laws.ROLLING_MODELS)] = "epsd2"
    limit_normal_force: bool = False
    friction_convention: Literal[tuple(laws.FRICTION_CONVENTIONS)] = "dembody"
    epsd_damping_ratio: float = Field(0.3, ge=0, le=100.0)
    hooke_normal_stiffness: float = Field(0.0, ge=0, le=1.0e15, description="N/m")
    hooke_tangential_stiffness: float | None = Field(None, ge=0, le=1.0e15, description="N/m")

    def __init__(self, **values) -> None:
        # Called directly (not as a case section): a ValueError naming field, value and what is allowed.
        try:
            super().__init__(**values)
        except ValidationError as err:
            raise ValueError(_settings_error(err)) from None

    @model_validator(mode="after")
    def _hooke_stiffness(self) -> "ContactSettings":
        if self.normal == "hooke" and not self.hooke_normal_stiffness > 0:
            raise ValueError(f"contact.hooke_normal_stiffness = {self.hooke_normal_stiffness} is invalid; "
                             "allowed: > 0 N/m when contact.normal is 'hooke'")
        return self

    @property
    def tangential_stiffness(self) -> float:
        """Hooke tangential stiffness [N/m]: the given one, else 2/7 of the normal stiffness."""
        if self.hooke_tangential_stiffness is None:
            return 2.0 / 7.0 * self.hooke_normal_stiffness
        return self.hooke_tangential_stiffness


@dataclass(frozen=True)
class BodyTriangles:
    """The bodies' meshes as flat arrays, body frames: triangles [T, 3, 3] (m), the body of each
    triangle [T], edge and vertex indices of each triangle [T, 3] and the vertices of each edge
    [E, 2] (indices global over all meshes), the contiguous triangle rows of each body, the material
    row of each body [B], each body's reference point in its frame [B, 3] (m) and each triangle's
    surface velocity [T, 3] (m/s, `TriangleMesh.surface_velocity`)."""

    local: np.ndarray
    body: np.ndarray
    edges: np.ndarray
    vertices: np.ndarray
    edge_vertices: np.ndarray
    body_rows: tuple[slice, ...]
    body_material: np.ndarray
    reference_local: np.ndarray
    surface_velocity: np.ndarray    # [T, 3] m/s, world frame: the surface's own motion (conveyor), zeros at rest

    @classmethod
    def of(cls, bodies: list[RigidBody], materials: MaterialTable) -> "BodyTriangles":
        """The arrays of `bodies` (material names looked up in `materials`)."""
        names = [b.name for b in bodies]
        if len(set(names)) != len(names):
            raise ValueError(f"bodies: names must be unique, got {names}")
        local, tri_body, tri_edges, tri_vertices, edge_vertices, surface = [], [], [], [], [], []
        v_off = e_off = 0
        for b_index, body in enumerate(bodies):
            for m in body.meshes:
                local.append(m.vertices[m.triangles])
                tri_body.append(np.full(m.triangle_count, b_index, np.int64))
                tri_edges.append(m.triangle_edges + e_off)
                tri_vertices.append(m.triangles + v_off)
                edge_vertices.append(m.edges + v_off)
                surface.append(m.surface_velocities())
                v_off += len(m.vertices)
                e_off += len(m.edges)
        material = np.array([materials.index(b.material) for b in bodies], np.int32)
        reference = np.array([b.reference_point for b in bodies]).reshape(-1, 3) if bodies else np.zeros((0, 3))
        if local:
            arrays = [np.ascontiguousarray(np.concatenate(a)) for a in (local, tri_body, tri_edges, tri_vertices,
                                                                         edge_vertices)]
        else:
            arrays = [np.zeros((0, 3, 3)), np.zeros(0, np.int64), np.zeros((0, 3), np.int64),
                      np.zeros((0, 3), np.int64), np.zeros((0, 2), np.int64)]
        counts = np.bincount(arrays[1], minlength=len(bodies)) if bodies else np.zeros(0, np.int64)
        ends = np.cumsum(counts)
        rows = tuple(slice(int(e - c), int(e)) for c, e in zip(counts, ends))
        moving = np.ascontiguousarray(np.concatenate(surface)) if surface else np.zeros((0, 3))
        return cls(*arrays, rows, material, reference, moving)


@dataclass(frozen=True)
class SimulationModel:
    """What a simulation is made of, fixed once built (frozen; see the module docstring).

    materials: the material table; table: pair table [M, M, columns] (`laws.pair_table`); contact:
    the settings and their kernel codes `normal_model`, `rolling_model`, `friction_convention`;
    gravity [m/s^2] (3,); domain (lower, upper) [m]; dt [s]; walls: the wall specifications;
    triangles: the bodies' meshes in their frames (`BodyTriangles`)."""

    materials: MaterialTable
    contact: ContactSettings
    table: np.ndarray
    normal_model: int
    rolling_model: int
    friction_convention: int
    gravity: np.ndarray
    domain: tuple[np.ndarray, np.ndarray]
    dt: float
    walls: tuple[Wall, ...]
    triangles: BodyTriangles

    @classmethod
    def build(cls, materials: MaterialTable, contact: ContactSettings, dt: float, gravity, domain,
              walls: list[Wall], bodies: list[RigidBody]) -> "SimulationModel":
        """Check the values and derive the tables; errors name the field, the value and what is allowed."""
        if not (dt > 0 and np.isfinite(dt)):
            raise ValueError(f"time.step = {dt!r} is invalid; allowed: a finite value > 0 s")
        lo, hi = (np.asarray(c, dtype=float).reshape(3) for c in domain)
        if np.any(hi <= lo):
            raise ValueError(f"domain.max = {hi.tolist()} is invalid; allowed: every coordinate > domain.min {lo.tolist()}")
        table = laws.pair_table(materials, contact.hooke_normal_stiffness, contact.tangential_stiffness)
        return cls(materials, contact, table, laws.NORMAL_MODELS[contact.normal], laws.ROLLING_MODELS[contact.rolling],
                   laws.FRICTION_CONVENTIONS[contact.friction_convention], np.asarray(gravity, dtype=float).reshape(3),
                   (lo, hi), float(dt), tuple(walls), BodyTriangles.of(bodies, materials))

    @functools.cached_property
    def contact_model(self) -> tuple:
        """The contact-model bundle every kernel takes (`physics.contact.contact_model_of`)."""
        return laws.contact_model_of(self.contact)

    def replace(self, **changes) -> "SimulationModel":
        """A copy with `changes` (walls or triangles; the contact codes follow a new `contact`)."""
        if "contact" in changes:
            c = changes["contact"]
            changes.update(table=laws.pair_table(self.materials, c.hooke_normal_stiffness, c.tangential_stiffness),
                           normal_model=laws.NORMAL_MODELS[c.normal], rolling_model=laws.ROLLING_MODELS[c.rolling],
                           friction_convention=laws.FRICTION_CONVENTIONS[c.friction_convention])
        return dataclasses.replace(self, **changes)
