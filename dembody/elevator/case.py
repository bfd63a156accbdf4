"""Elevator design case files (YAML): `elevator:` (the machine) and `design:` (design inputs).

    elevator:                 # ElevatorDescription fields; omitted = the test elevator
      axis_distance_m: 5.5
      bucket: {designation: 125x106-C}
    design:                   # DesignInputs fields
      fill_grade: 0.79
      scooping:
        wss_curve: wss.csv    # paths relative to the case file
    simulated_wss: sim.json   # optional: a scooping study's result (see simulated.py)

Errors name the field (with its section), the value given and what is allowed (one `CaseError` and
one formatter for all input files: `dembody.io.schema`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pydantic import ValidationError

from dembody.elevator.description import ElevatorDescription
from dembody.elevator.design_inputs import DesignInputs
from dembody.elevator.simulated import SimulatedScoopingWork, load_simulated_wss
from dembody.io.schema import CaseError, format_validation_error, read_document

_SECTIONS = {"elevator", "design", "simulated_wss", "title"}


@dataclass
class DesignCase:
    """A loaded case: machine, design inputs, optional simulated W_SS, and where it came from."""

    description: ElevatorDescription
    inputs: DesignInputs
    simulated_wss: SimulatedScoopingWork | None
    base_dir: Path
    title: str = ""


def parse_case(data: dict, base_dir: Path | str = ".") -> DesignCase:
    """Validate a case given as a dict (as read from YAML)."""
    base = Path(base_dir)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise CaseError(f"a case must be a mapping with sections {sorted(_SECTIONS)}, got "
                        f"{type(data).__name__}")
    unknown = set(data) - _SECTIONS
    if unknown:
        raise CaseError(f"unknown case section(s) {sorted(unknown)}; allowed: {sorted(_SECTIONS)}")
    problems = []  # collect both sections so one run shows every bad field
    desc = inputs = None
    try:
        desc = ElevatorDescription.model_validate(data.get("elevator") or {})
    except ValidationError as exc:
        problems.append(format_validation_error(exc, "elevator"))
    try:
        inputs = DesignInputs.model_validate(data.get("design") or {})
    except ValidationError as exc:
        problems.append(format_validation_error(exc, "design"))
    if problems:
        raise CaseError("\n".join(problems))
    sim = None
    if data.get("simulated_wss"):
        p = Path(data["simulated_wss"])
        sim = load_simulated_wss(p if p.is_absolute() else base / p)
    return DesignCase(description=desc, inputs=inputs, simulated_wss=sim, base_dir=base,
                      title=str(data.get("title", "")))


def load_case(path: str | Path) -> DesignCase:
    """Read an elevator design case file (YAML, or TOML for .toml); paths in it are relative to it."""
    p = Path(path)
    return parse_case(read_document(p, "case file"), base_dir=p.parent)


__all__ = ["CaseError", "DesignCase", "load_case", "parse_case"]
