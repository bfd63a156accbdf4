"""Pieces shared by the studies' cases (`dembody.io.case.Case`): the PVC-steel materials and contact
model, generated meshes as case data, and the case file written next to a study's results."""

from __future__ import annotations

from pathlib import Path

import yaml

from dembody.geometry.mesh import TriangleMesh


def pvc_steel_case_part(pvc: dict | None = None, pair: dict | None = None, rolling: str = "epsd2",
                        friction_convention: str = "dembody") -> dict:
    """The `materials`, `interactions` and `contact` sections of a case dict for PVC bulk on steel:
    material 'pvc' (the `pvc` preset with the fields of `pvc` changed, SI units) and 'steel' (preset);
    the pvc-steel pair takes the values in `pair` (restitution, friction, rolling_friction,
    cohesion_energy_density), else the presets' pair values (friction 0.377); Hertz-Mindlin with
    `rolling` resistance and `friction_convention` ('dembody' | 'liggghts')."""
    part = {"materials": {"pvc": {"preset": "pvc", **(pvc or {})}, "steel": {"preset": "steel"}},
            "contact": {"rolling": rolling, "friction_convention": friction_convention}}
    if pair:
        part["interactions"] = [{"materials": ["pvc", "steel"], **pair}]
    return part


def mesh_entry(mesh: TriangleMesh) -> dict:
    """A body mesh as a case entry of type 'triangles' (vertices [m] in the body frame, kept exactly)."""
    entry = {"type": "triangles", "name": mesh.name, "vertices": mesh.vertices.tolist(),
             "triangles": mesh.triangles.tolist()}
    if mesh.surface_velocity is not None:
        entry["surface_velocity"] = mesh.surface_velocity.tolist()
    return entry


def write_case_yaml(case, folder: str | Path) -> Path:
    """Write `case` (a `Case`) as `case.yaml` in `folder` (as `dembody run` writes it); returns the path."""
    from dembody.io.files import atomic_write_text

    path = Path(folder) / "case.yaml"
    atomic_write_text(path, yaml.safe_dump(case.model_dump(mode="json"), sort_keys=False))
    return path


def load_study_section(path: str | Path, section: str) -> dict:
    """The `section:` of a study case file (YAML: that section, optionally name and description) as
    plain fields for the study's spec (checked there); CaseError naming the keys found otherwise."""
    from dembody.io.schema import CaseError, read_document

    doc = read_document(path, f"{section} case file")
    if not isinstance(doc, dict) or set(doc) - {section, "name", "description"} or not isinstance(doc.get(section), dict):
        raise CaseError(f"{path}: a {section} case file holds a '{section}:' section (and optionally name, description); "
                        f"found keys: {', '.join(map(str, doc)) if isinstance(doc, dict) else type(doc).__name__}")
    return dict(doc[section])


def table_head(head: str) -> list[str]:
    """The first two lines of a Markdown table: `head` ('| a | b |') and its separator."""
    return [head, "|" + "---|" * (head.count("|") - 1)]


def or_dash(value, fmt: str) -> str:
    """`value` formatted with `fmt`, or '-' when it is None (a measure a case did not reach)."""
    return "-" if value is None else format(value, fmt)
