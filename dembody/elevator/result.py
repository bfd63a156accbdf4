"""The result of an elevator design (`design_elevator`): quantities with symbol, unit and
equation, one `ScoopingVariant` per W_SS source, and `DesignResult` with its dict/JSON output.
Text and figure are rendered by `dembody.elevator.report`."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from dembody.studies.result import StudyResult

# ---------------------------------------------------------------------------------------------
# Result objects
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Quantity:
    """One line of the report: what, symbol, value, unit, equation (and a note)."""

    key: str
    name: str
    symbol: str
    value: float | str
    unit: str
    equation: str = ""
    note: str = ""

    def formatted(self) -> str:
        if isinstance(self.value, str):
            return self.value
        if self.value == 0:
            return "0"
        return f"{self.value:.5g}"

    def to_dict(self) -> dict:
        return {"name": self.name, "symbol": self.symbol, "value": self.value, "unit": self.unit,
                "equation": self.equation, "note": self.note}


@dataclass
class ScoopingVariant:
    """Scooping resistance from one W_SS source, and the belt forces and power that follow."""

    name: str            # "eq28", "eq34", "simulated", "eq26", "none"
    label: str           # column title in the report
    source: str          # where W_SS came from
    short: str = ""      # short label for the figure
    quantities: list[Quantity] = field(default_factory=list)
    profile: dict = field(default_factory=dict)   # strand tensions for the plot

    def value(self, key: str) -> float:
        for q in self.quantities:
            if q.key == key:
                return q.value
        raise KeyError(key)

    def has(self, key: str) -> bool:
        return any(q.key == key for q in self.quantities)


@dataclass
class DesignResult(StudyResult):
    """Everything `design_elevator` computed, with text, JSON and figure output (`save`: result.json
    and design.png)."""

    plot_file = "design.png"

    inputs: list[Quantity]
    results: list[Quantity]
    variants: list[ScoopingVariant]
    design_basis: str
    notes: list[str]
    curves: dict
    simulated: dict | None
    belt_speed: float
    axis_distance: float
    title: str = ""

    # --- access -----------------------------------------------------------------------------
    def value(self, key: str) -> float:
        """A common result (or input) by key, e.g. "mass_flow"."""
        for q in (*self.results, *self.inputs):
            if q.key == key:
                return q.value
        raise KeyError(key)

    def variant(self, name: str) -> ScoopingVariant:
        for v in self.variants:
            if v.name == name:
                return v
        raise KeyError(f"no scooping variant {name!r}; have {[v.name for v in self.variants]}")

    @property
    def primary(self) -> ScoopingVariant:
        """The variant that sizes belt and drive (`design_basis`)."""
        return self.variant(self.design_basis)

    # --- output -----------------------------------------------------------------------------
    def to_dict(self) -> dict:
        from dembody._version import __version__

        return {
            "format": "dembody.elevator-design/1",
            "dembody_version": __version__,
            "title": self.title,
            "design_basis": self.design_basis,
            "inputs": {q.key: q.to_dict() for q in self.inputs},
            "results": {q.key: q.to_dict() for q in self.results},
            "scooping_variants": {v.name: {"label": v.label, "short": v.short, "source": v.source,
                                           "quantities": {q.key: q.to_dict() for q in v.quantities}}
                                  for v in self.variants},
            "curves": self.curves,
            "simulated_wss": self.simulated,
            "notes": self.notes,
        }

    def to_json(self, indent: int = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent, ensure_ascii=False)

    def to_text(self) -> str:
        from dembody.elevator.report import render_text
        return render_text(self)

    def plot(self, path: str | Path) -> Path:
        """One-page figure: strand tensions along the elevator and the power split. Returns path."""
        from dembody.elevator.report import render_figure
        return render_figure(self, Path(path))
