"""The one home of the input-file schema plumbing: the `Strict` base of every section, the one
`CaseError`, the one formatter of validation errors and the one reader of YAML/TOML documents.

Every validated input (simulation cases, machine sections, elevator design cases, scooping result
files) reports a problem the same way, one line per problem:

    time.stepp = 1e-05: unknown field
    materials.pvc.friction = 12.0: Input should be less than or equal to 10
    machine.type = 'pendulm': unknown machine type; allowed: pendulum, motor_rotor, fmu
    design.scooping: give exactly one of ...

that is the field's dotted path, the value given (left out where the value is a whole section) and
what is allowed; a value outside a numeric field's range also gets the whole range
("; allowed: > 0 and <= 1e+05").

Inputs that hold: every float of a `Strict` section is finite (`allow_inf_nan=False`; a field that
means "never", such as an end time, opts in with `Field(allow_inf_nan=True)` and still refuses NaN
through its range), booleans do not pass as numbers nor numbers as booleans (`Strict`'s field
check), and `read_document` refuses documents nested deeper than `MAX_DOCUMENT_DEPTH` or expanding
(through YAML aliases) to more than `MAX_DOCUMENT_NODES` values, quickly and with a `CaseError`.
"""

from __future__ import annotations

import tomllib
import types
import typing
from collections.abc import Collection
from pathlib import Path

import annotated_types as at
import yaml
from pydantic import BaseModel, ConfigDict, ValidationError, model_validator
from pydantic.fields import FieldInfo

#: Deepest nesting of mappings and lists a case document may have (cases nest about 8 levels).
MAX_DOCUMENT_DEPTH = 64
#: Most values (scalars, mappings, lists) a document may hold once YAML aliases are expanded.
MAX_DOCUMENT_NODES = 5_000_000


class CaseError(ValueError):
    """An input file or section that cannot be used; the message names the field, the value and
    what is allowed."""


def _admits(annotation, kind: type) -> bool:
    """True when a value of type `kind` (bool, or a number) is a valid member of `annotation`."""
    while typing.get_origin(annotation) is typing.Annotated:
        annotation = typing.get_args(annotation)[0]
    if annotation is typing.Any:
        return True
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return any(_admits(a, kind) for a in typing.get_args(annotation))
    if typing.get_origin(annotation) is typing.Literal:
        return any(isinstance(a, kind) and not (kind is not bool and isinstance(a, bool))
                   for a in typing.get_args(annotation))
    if kind is bool:
        return annotation is bool
    return annotation in (int, float)


def _element_types(annotation):
    """Element annotations of a tuple or list annotation (None for anything else)."""
    while typing.get_origin(annotation) is typing.Annotated:
        annotation = typing.get_args(annotation)[0]
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        members = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(members) != 1:
            return None
        return _element_types(members[0])
    origin = typing.get_origin(annotation)
    if origin is tuple:
        args = typing.get_args(annotation)
        return None if Ellipsis in args else args
    if origin is list:
        return typing.get_args(annotation)
    return None


def _kind_mismatch(annotation, value) -> str | None:
    """Why `value` must not pass as `annotation` (a boolean as a number, a number as a boolean), or None."""
    is_bool = isinstance(value, bool) or type(value).__name__ in ("bool_", "bool")  # numpy booleans too
    if is_bool and not _admits(annotation, bool) and (_admits(annotation, int) or _admits(annotation, float)):
        return f"a boolean ({value}) is not a number; give a number"
    if (not is_bool and isinstance(value, (int, float)) and _admits(annotation, bool)
            and not _admits(annotation, int) and not _admits(annotation, float)):
        return f"a number ({value!r}) is not a boolean; give true or false"
    return None


class KindMismatch:
    """Stands in for a boolean given as a number (or a number as a boolean): no type accepts it, so
    validation fails at the value's own path; its repr is the value's and `why` says what is wrong."""

    def __init__(self, value, why: str):
        self.value = value
        self.why = why

    def __repr__(self) -> str:
        return repr(self.value)


def _marked(annotation, value):
    """`value`, or a `KindMismatch` in its place (or in place of list elements) where a boolean is
    given for a number or a number for a boolean."""
    why = _kind_mismatch(annotation, value)
    if why is not None:
        return KindMismatch(value, why)
    elements = _element_types(annotation)
    if elements is not None and isinstance(value, (list, tuple)) and elements:
        marked = [_marked(elements[min(k, len(elements) - 1)], item) for k, item in enumerate(value)]
        if any(m is not item for m, item in zip(marked, value)):
            return marked
    return value


class Strict(BaseModel):
    """Base of all case sections: unknown fields are errors, a validated section is frozen, floats
    are finite (a field opts in to infinity with `Field(allow_inf_nan=True)`), and booleans do not
    pass as numbers nor numbers as booleans."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _booleans_are_not_numbers(cls, data):
        # pydantic's lax mode turns true into 1.0 and 1 into true; a case file meaning either is wrong.
        if not isinstance(data, dict):
            return data
        checked = None
        for key, value in data.items():
            field = cls.model_fields.get(key) if isinstance(key, str) else None
            if field is None:
                continue
            marked = _marked(field.annotation, value)
            if marked is not value:
                checked = checked if checked is not None else dict(data)
                checked[key] = marked
        return data if checked is None else checked


_SHOWN_MAX = 80  # characters of a value's repr shown in a message


def _shown(value) -> str:
    text = repr(value)
    return text if len(text) <= _SHOWN_MAX else text[:_SHOWN_MAX - 3] + "..."


def _unquoted(tags: str) -> str:
    # pydantic lists the expected tags as "'a', 'b'"
    return ", ".join(t.strip().strip("'") for t in tags.split(","))


_RANGE_ERRORS = ("greater_than", "greater_than_equal", "less_than", "less_than_equal", "finite_number")


def _strip_annotated(tp) -> tuple[object, list]:
    """(bare type, constraint metadata) of a possibly `Annotated` type, None removed from an Optional."""
    metadata: list = []
    while True:
        if typing.get_origin(tp) is typing.Annotated:
            args = typing.get_args(tp)
            tp = args[0]
            for extra in args[1:]:
                metadata.extend(extra.metadata if isinstance(extra, FieldInfo) else [extra])
            continue
        if typing.get_origin(tp) in (typing.Union, types.UnionType):
            members = [a for a in typing.get_args(tp) if a is not type(None)]
            if len(members) == 1:
                tp = members[0]
                continue
        return tp, metadata


def _tagged_member(union, tag):
    """The model of a discriminated union whose single Literal field equals `tag`."""
    for member in typing.get_args(union):
        member, _ = _strip_annotated(member)
        if isinstance(member, type) and issubclass(member, BaseModel):
            for info in member.model_fields.values():
                choices = typing.get_args(_strip_annotated(info.annotation)[0])
                if typing.get_origin(_strip_annotated(info.annotation)[0]) is typing.Literal and choices == (tag,):
                    return member
    return None


def _constraints_at(root, loc: tuple) -> list:
    """The constraint metadata (annotated_types Gt, Ge, Lt, Le) of the value at `loc` below `root`
    (a model class or a type annotation); [] where the path cannot be followed."""
    tp, metadata = _strip_annotated(root)
    for part in loc:
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            info = tp.model_fields.get(part) if isinstance(part, str) else None
            if info is None:
                return []
            tp, metadata = _strip_annotated(info.annotation)
            metadata = list(info.metadata) + metadata
            continue
        origin = typing.get_origin(tp)
        if origin in (typing.Union, types.UnionType):
            member = _tagged_member(tp, part)
            if member is None:
                return []
            tp, metadata = member, []
            continue
        if origin is tuple and isinstance(part, int):
            args = typing.get_args(tp)
            if not args:
                return []
            tp, metadata = _strip_annotated(args[-1] if Ellipsis in args or part >= len(args) else args[part])
            continue
        if origin is list and isinstance(part, int):
            tp, metadata = _strip_annotated(typing.get_args(tp)[0])
            continue
        if origin is dict:
            tp, metadata = _strip_annotated(typing.get_args(tp)[1])
            continue
        return []
    return metadata


def _number(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def range_text(metadata) -> str:
    """'> 0 and <= 1e+05' from constraint metadata (annotated_types Gt, Ge, Lt, Le); '' without bounds."""
    lower = upper = None
    for m in metadata:
        if isinstance(m, at.Gt):
            lower = f"> {_number(m.gt)}"
        elif isinstance(m, at.Ge):
            lower = f">= {_number(m.ge)}"
        elif isinstance(m, at.Lt):
            upper = f"< {_number(m.lt)}"
        elif isinstance(m, at.Le):
            upper = f"<= {_number(m.le)}"
        elif type(m).__name__ == "AtLeast":  # dembody.io.limits.AtLeast: a physical minimum above the bound
            lower = f">= {_number(m.minimum)}"
    return " and ".join(b for b in (lower, upper) if b)


def format_validation_error(err: ValidationError, prefix: str = "", skip_tags: Collection[str] = (),
                            indent: str = "", model=None) -> str:
    """The problems of `err`, one line each: 'path = value: what is allowed'.

    `prefix` is put in front of every path (the section the model was validated as, e.g.
    "machine"); a first path element in `skip_tags` is dropped (the discriminator tag pydantic puts
    into the path of a tagged union is not a field). The value is left out where it is a whole
    section (a missing field, a section-level rule); "Value error, " is dropped from messages of
    the project's own validators, which name the value themselves. With `model` (the model class
    or type annotation that was validated) a value out of a numeric field's range, or not finite,
    also gets the field's whole range: "...; allowed: > 0 and <= 1e+05"."""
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
        if isinstance(value, KindMismatch):
            msg = value.why
        elif kind == "extra_forbidden":
            msg = "unknown field"
        elif kind in _RANGE_ERRORS:
            bounds = range_text(_constraints_at(model, tuple(e["loc"]))) if model is not None else ""
            allowed = " ".join(x for x in ("a finite number" if kind == "finite_number" else "", bounds) if x)
            if allowed:
                msg = f"{msg}; allowed: {allowed}"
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


class _LimitedLoader(yaml.SafeLoader):
    """PyYAML's safe loader that refuses nesting deeper than `MAX_DOCUMENT_DEPTH` while composing
    (before the recursion limit) and documents whose aliases expand to more than
    `MAX_DOCUMENT_NODES` values (an alias bomb is a few lines that expand to billions)."""

    def __init__(self, stream, label: str):
        super().__init__(stream)
        self.label = label
        self.depth = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            return super().compose_node(parent, index)
        self.depth += 1
        if self.depth > MAX_DOCUMENT_DEPTH:
            mark = self.peek_event().start_mark
            raise CaseError(f"{self.label}: nested deeper than {MAX_DOCUMENT_DEPTH} levels (line {mark.line + 1}); "
                            f"allowed: at most {MAX_DOCUMENT_DEPTH} levels of mappings and lists")
        try:
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1


def _expanded_size(root) -> int:
    """Number of values a composed YAML node graph holds with every alias expanded (a node reached
    through k aliases counts k times), computed once per node; stops early past the limit."""
    sizes: dict[int, int] = {}
    # Post-order over the graph without recursion; an alias is the same node object reached again.
    stack = [(root, False)]
    while stack:
        node, done = stack.pop()
        if id(node) in sizes:
            continue
        children = []
        if isinstance(node, yaml.SequenceNode):
            children = node.value
        elif isinstance(node, yaml.MappingNode):
            children = [n for pair in node.value for n in pair]
        if not done:
            stack.append((node, True))
            stack.extend((c, False) for c in children if id(c) not in sizes)
            continue
        sizes[id(node)] = min(1 + sum(sizes[id(c)] for c in children), MAX_DOCUMENT_NODES + 1)
    return sizes[id(root)]


def _depth(data) -> int:
    """Nesting depth of dicts and lists (1 for a flat mapping), without recursion."""
    deepest, stack = 0, [(data, 1)]
    while stack:
        item, level = stack.pop()
        if isinstance(item, dict | list):
            deepest = max(deepest, level)
            if level <= MAX_DOCUMENT_DEPTH:
                stack.extend((v, level + 1) for v in (item.values() if isinstance(item, dict) else item))
    return deepest


def _load_yaml(text: str, label: str):
    loader = _LimitedLoader(text, label)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        size = _expanded_size(node)
        if size > MAX_DOCUMENT_NODES:
            raise CaseError(f"{label}: its aliases expand to more than {MAX_DOCUMENT_NODES:,} values; allowed: "
                            f"at most {MAX_DOCUMENT_NODES:,} (is it an alias bomb?)")
        return loader.construct_document(node)
    finally:
        loader.dispose()


def read_document(path: str | Path, what: str = "case file") -> dict:
    """The mapping held by a YAML (.yaml/.yml, or any other suffix) or TOML (.toml) file; an empty
    file gives {}. Raises `CaseError` when the file is missing, not parseable, not a mapping, nested
    deeper than `MAX_DOCUMENT_DEPTH` levels or expanding (YAML aliases) to more than
    `MAX_DOCUMENT_NODES` values."""
    path = Path(path)
    if not path.is_file():
        raise CaseError(f"{what} {str(path)!r} does not exist")
    label = f"{what} {str(path)!r}"
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise CaseError(f"{label} is not UTF-8 text: {err}") from None
    is_toml = path.suffix == ".toml"
    try:
        data = tomllib.loads(text) if is_toml else _load_yaml(text, label)
    except (yaml.YAMLError, tomllib.TOMLDecodeError) as err:
        raise CaseError(f"{label} is not valid {'TOML' if is_toml else 'YAML'}: {err}") from None
    except RecursionError:
        raise CaseError(f"{label}: nested too deeply to read; allowed: at most {MAX_DOCUMENT_DEPTH} levels of "
                        "mappings and lists") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise CaseError(f"{label}: must hold a mapping of sections, got {type(data).__name__}")
    if _depth(data) > MAX_DOCUMENT_DEPTH:
        raise CaseError(f"{label}: nested deeper than {MAX_DOCUMENT_DEPTH} levels; allowed: at most "
                        f"{MAX_DOCUMENT_DEPTH} levels of mappings and lists")
    return data


__all__ = ["MAX_DOCUMENT_DEPTH", "MAX_DOCUMENT_NODES", "CaseError", "Strict", "format_validation_error", "range_text",
           "read_document"]
