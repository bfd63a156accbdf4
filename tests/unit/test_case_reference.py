"""The committed case-file reference (docs/case_reference.md) covers every key of the schema and
equals a fresh generation, so the schema and the reference cannot disagree."""

import re
import types
import typing
from pathlib import Path

from pydantic import BaseModel

from dembody.io import case_reference
from dembody.io.case import Case

DOC = Path(__file__).resolve().parents[2] / "docs" / "case_reference.md"
REGENERATE = f"regenerate it with: {case_reference.REGENERATE_COMMAND}"


def _models_in(tp):
    """Models a type annotation leads to (independent of the module under test)."""
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        yield tp
        return
    for arg in typing.get_args(tp):
        if isinstance(arg, (type, types.GenericAlias, types.UnionType)) or typing.get_origin(arg) is not None:
            yield from _models_in(arg)


def _reachable_fields():
    """(model class name, key) of every field of every model reachable from Case (the models found
    through `_models_in`, not through the module's own annotation walk)."""
    return {(model.__name__, info.alias or name)
            for model in case_reference.reachable_models(Case, _models_in)
            for name, info in model.model_fields.items()}


def _documented_fields(text: str):
    """(model class name, last key of the path) of every table row, by section."""
    found = set()
    model = None
    for line in text.splitlines():
        m = re.search(r"\(`(\w+)`\)$", line)
        if m:
            model = m.group(1)
        row = re.match(r"\| `([^`]+)` \|", line)
        if row and model:
            found.add((model, re.split(r"[.\]}]", row.group(1))[-1]))
    return found


def test_reference_is_up_to_date():
    committed = DOC.read_text(encoding="utf-8") if DOC.is_file() else ""
    assert committed == case_reference.render(), f"{DOC} differs from the schema; {REGENERATE}"


def test_every_key_path_is_in_the_reference():
    text = DOC.read_text(encoding="utf-8")
    paths = case_reference.key_paths()
    assert len(paths) > 200  # the walk reached the nested sections
    missing = [p for p in paths if f"| `{p}` |" not in text]
    assert not missing, f"keys missing from {DOC.name}: {missing[:10]}; {REGENERATE}"


def test_every_field_of_every_model_is_documented():
    documented = _documented_fields(DOC.read_text(encoding="utf-8"))
    missing = sorted(_reachable_fields() - documented)
    assert not missing, f"fields without a row in {DOC.name}: {missing[:10]}; {REGENERATE}"


def test_walk_sees_variants_lists_and_mappings():
    paths = set(case_reference.key_paths())
    for expected in ("time.step", "materials.<name>.density", "walls[]{type=cylinder}.radius",
                     "particles[].size{distribution=sieve}.classes[].mass_fraction",
                     "machine{type=fmu}.variables.bodies.<name>.inputs.force_x.variable",
                     "bodies[].meshes[]{type=stl}.offset"):
        assert expected in paths, expected


def test_every_key_has_a_unit_and_a_description():
    entries = [e for s in case_reference.walk() for e in s.entries]
    unknown = [e.path for e in entries if e.unit == case_reference.UNKNOWN_UNIT]
    assert not unknown, (f"numeric keys without a unit: {unknown}; add them to FIELD_NOTES in "
                         "dembody/io/case_reference.py")
    undescribed = [e.path for e in entries if not e.description]
    assert not undescribed, (f"keys without a description: {undescribed}; add them to FIELD_NOTES in "
                             "dembody/io/case_reference.py")


def test_unit_table_names_only_fields_of_the_schema():
    stale = case_reference.unused_notes()
    assert not stale, f"FIELD_NOTES entries for fields the schema no longer has (renamed?): {stale}"


def test_constraints_and_defaults_are_rendered():
    rows = {e.path: e for s in case_reference.walk() for e in s.entries}
    packing = rows["particles[].packing_fraction"]
    assert (packing.default, packing.allowed, packing.unit) == ("0.6", "> 0 and < 0.75", "-")
    assert rows["contact.rolling"].allowed == "one of `none`, `cdt`, `epsd`, `epsd2`"
    assert rows["time.step"].default == "required" and rows["time.step"].allowed == "> 0 and <= 0.01"
    assert rows["walls[]{type=cylinder}.axial_max"].default == "inf"
