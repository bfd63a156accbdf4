"""The one home of the input-file schema plumbing: the `Strict` base of every section, the one
`CaseError`, the one formatter of validation errors and the one reader of YAML/TOML documents.

Every validated input (simulation cases, machine sections, elevator design cases, scooping result
files) reports a problem the same way, one line per problem:

    time.stepp = 1e-05: unknown field
    materials.pvc.friction = 12.0: Input should be less than or equal to 10
    machine.type = 'pendulm': unknown machine type; allowed: pendulum, motor_rotor, fmu
    design.scooping: give exactly one of ...

that is the field's dotted path, the value given (left out where the value is a whole section) and
what is allowed.
"""

from __future__ import annotations

import tomllib
from collections.abc import Collection
from pathlib import Path

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError


class CaseError(ValueError):
    """An input file or section that cannot be used; the message names the field, the value and
    what is allowed."""


class Strict(BaseModel):
    """Base of all case sections: unknown fields are errors and a validated section is frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True)


_SHOWN_MAX = 80  # characters of a value's repr shown in a message


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= _SHOWN_MAX else text[:_SHOWN_MAX - 3] + "..."


def _unquoted(tags: str) -> str:
    # pydantic lists the expected tags as "'a', 'b'"
    return ", ".join(t.strip().strip("'") for t in tags.split(","))


def format_validation_error(err: ValidationError, prefix: str = "", skip_tags: Collection[str] = (),
                            indent: str = "") -> str:
    """The problems of `err`, one line each: 'path = value: what is allowed'.

    `prefix` is put in front of every path (the section the model was validated as, e.g.
    "machine"); a first path element in `skip_tags` is dropped (the discriminator tag pydantic puts
    into the path of a tagged union is not a field). The value is left out where it is a whole
    section (a missing field, a section-level rule); "Value error, " is dropped from messages of
    the project's own validators, which name the value themselves."""
    lines = []
    for e in err.errors(include_url=False):
        parts = list(e["loc"])
        kind = e["type"]
        if parts and not kind.startswith("union_tag") and parts[0] in skip_tags:
            parts = parts[1:]
        path = ".".join(str(p) for p in (prefix, *parts) if p != "")
        value = e.get("input")
        msg = e["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, "):]
        if kind == "extra_forbidden":
            msg = "unknown field"
        elif kind in ("union_tag_invalid", "union_tag_not_found"):
            ctx = e.get("ctx", {})
            key = ctx.get("discriminator", "'type'").strip("'")
            # "machine type", "motion type", "size distribution"; a list item's tag is just its "type"
            last = ([prefix] if prefix else []) + parts
            what = f"{last[-1]} {key}" if last and isinstance(last[-1], str) else key
            if kind == "union_tag_invalid":
                lines.append(f"{indent}{path}.{key} = {ctx.get('tag')!r}: unknown {what}; allowed: "
                             f"{_unquoted(ctx.get('expected_tags', ''))}")
            else:
                lines.append(f"{indent}{path or '(top level)'}: missing {key!r}")
            continue
        where = path or "(top level)"
        if isinstance(value, dict):
            lines.append(f"{indent}{where}: {msg}")
        else:
            lines.append(f"{indent}{where} = {_shown(value)}: {msg}")
    return "\n".join(lines)


def read_document(path: str | Path, what: str = "case file") -> dict:
    """The mapping held by a YAML (.yaml/.yml, or any other suffix) or TOML (.toml) file; an empty
    file gives {}. Raises `CaseError` when the file is missing, not parseable or not a mapping."""
    path = Path(path)
    if not path.is_file():
        raise CaseError(f"{what} {str(path)!r} does not exist")
    text = path.read_text(encoding="utf-8")
    is_toml = path.suffix == ".toml"
    try:
        data = tomllib.loads(text) if is_toml else yaml.safe_load(text)
    except (yaml.YAMLError, tomllib.TOMLDecodeError) as err:
        raise CaseError(f"{what} {str(path)!r} is not valid {'TOML' if is_toml else 'YAML'}: {err}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise CaseError(f"{what} {str(path)!r}: must hold a mapping of sections, got {type(data).__name__}")
    return data


__all__ = ["CaseError", "Strict", "format_validation_error", "read_document"]
