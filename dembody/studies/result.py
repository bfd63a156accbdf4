"""The contract of a study's result: `to_dict()` (JSON-safe), `save(folder, command)`, `plot(path)`.

Every study returns a result object that follows it (`StudyResult` is a base class with the shared
saving; `StudyResultProtocol` states the contract for code that only reads results). `save` writes,
each file atomically (`dembody.io.files`): the arrays a result names (`array_file`), the case it ran
(`case.yaml`, when the result carries a dembody `Case` as `case`), its figure (`plot_file`) and last
`result.json` (the result, the command, the git commit and the wall time when known), so a folder
holding result.json holds the whole result.
"""

from __future__ import annotations

import io
import json
import math
import os
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

__all__ = ["RESULT_FILE", "StudyResult", "StudyResultProtocol", "json_safe"]

RESULT_FILE = "result.json"


@runtime_checkable
class StudyResultProtocol(Protocol):
    """What a study result offers: plain data, a stored folder, a figure."""

    def to_dict(self) -> dict:
        """JSON-safe plain data of the result (no arrays of particle size)."""

    def save(self, folder: str | Path, command: str | None = None) -> Path:
        """Write result.json (and figure, data files) into `folder`; returns the folder."""

    def plot(self, path: str | Path) -> Path:
        """Draw the result's figure into `path` (format from the suffix); returns the path."""


def json_safe(value: Any) -> Any:
    """`value` as plain JSON types: numpy arrays and scalars to lists and Python numbers, tuples to
    lists, paths to strings, dataclasses and objects with `to_dict()` to dicts, dict keys to strings.
    Floats keep their value bit for bit (NaN and infinities stay floats, as `json.dumps` writes them)."""
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if hasattr(value, "to_dict"):
        return json_safe(value.to_dict())
    if is_dataclass(value) and not isinstance(value, type):
        return {f.name: json_safe(getattr(value, f.name)) for f in fields(value)}
    raise TypeError(f"json_safe: a {type(value).__name__} has no JSON form; allowed: numbers, strings, "
                    "lists, tuples, dicts, numpy arrays, paths, dataclasses")


class StudyResult:
    """Base of the study results (mixin for dataclasses): `to_dict`, `save`, `plot`.

    A subclass sets, as class attributes:
    - `plot_file`: name of the figure `save` draws with `plot` (None: no figure);
    - `array_file` and `array_fields`: an .npz of those fields (particle arrays) that `save` writes;
      they are left out of `to_dict`;
    - `dict_excluded`: further fields left out of the default `to_dict`.
    The default `to_dict` takes the dataclass fields in order; results with another layout override it.
    """

    plot_file: ClassVar[str | None] = None
    array_file: ClassVar[str | None] = None
    array_fields: ClassVar[tuple[str, ...]] = ()
    dict_excluded: ClassVar[tuple[str, ...]] = ()

    def to_dict(self) -> dict:
        """JSON-safe dict of the dataclass fields (without `array_fields`, `dict_excluded` and `case`)."""
        if not is_dataclass(self):
            raise NotImplementedError(f"{type(self).__name__}.to_dict: not a dataclass; define to_dict")
        skip = set(self.array_fields) | set(self.dict_excluded) | {"case"}  # the case goes to case.yaml
        return {f.name: json_safe(getattr(self, f.name)) for f in fields(self) if f.name not in skip}

    def _dict_keeping(self, name: str, keep: bool) -> dict:
        """`StudyResult.to_dict()` with the bulky field `name` (a time series, snapshots) only when `keep`."""
        d = StudyResult.to_dict(self)
        if not keep:
            d.pop(name)
        return d

    def plot(self, path: str | Path) -> Path:
        """The result's figure; results without one raise NotImplementedError."""
        raise NotImplementedError(f"{type(self).__name__} has no figure")

    def save(self, folder: str | Path, command: str | None = None, *, wall_seconds: float | None = None) -> Path:
        """Write the result into `folder` (created if needed) and return the folder: the arrays
        (`array_file`), `case.yaml` when the result carries a case, the figure (`plot_file`) and last
        result.json = `to_dict()` plus "command" (when given), "commit" (git, None outside a checkout)
        and "wall_seconds" [s] (the result's own, else the argument, when known)."""
        from dembody.io.files import atomic_write_bytes, atomic_write_text, ensure_writable_folder
        from dembody.io.provenance import git_commit

        folder = ensure_writable_folder(folder)
        data = self.to_dict()
        if self.array_file is not None:
            buf = io.BytesIO()
            np.savez_compressed(buf, **{name: np.asarray(getattr(self, name)) for name in self.array_fields})
            atomic_write_bytes(folder / self.array_file, buf.getvalue())
        case = getattr(self, "case", None)
        if case is not None:
            import yaml

            atomic_write_text(folder / "case.yaml",
                              yaml.safe_dump(case.model_dump(mode="json"), sort_keys=False, allow_unicode=True))
        if self.plot_file is not None:
            _atomic_plot(self, folder / self.plot_file)
        if command:
            data["command"] = command
        data["commit"] = git_commit()
        if wall_seconds is not None and not _finite(data.get("wall_seconds")):
            data["wall_seconds"] = float(wall_seconds)
        atomic_write_text(folder / RESULT_FILE, json.dumps(data, indent=2) + "\n")
        return folder


def _finite(value) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value)


def _atomic_plot(result: StudyResult, path: Path) -> None:
    """Draw `result.plot` into a temporary sibling of `path` and rename it into place."""
    from dembody.io.files import give_default_permissions, temporary_sibling

    tmp = temporary_sibling(path, path.suffix)
    try:
        result.plot(tmp)
        give_default_permissions(tmp)
        os.replace(tmp, path)
    except BaseException:
        if tmp.exists():
            tmp.unlink()
        raise
