"""The result file a scooping study writes, so its W_SS can go into Eq. 34.

Format (JSON object; documented in docs/elevator_design.md):

    {
      "format": "dembody.scooping-wss/1",
      "specific_scooping_work_J_per_kg": 63.16,   # W_SS = W_S / m0 [J/kg], required
      "belt_speed_m_per_s": 4.22,                 # speed of the run [m/s], required
      "scooping_work_J": 22.84,                   # W_S of one bucket [J], optional
      "fill_mass_kg": 0.34,                       # m0 carried per bucket in the run [kg], optional
      "fill_grade": 0.55,                         # eta_F reached in the run [-], optional
      "feed": "loaded",                           # "loaded" | "return" (strand), optional
      "cohesion": "none",                         # free text, optional
      "source": "what made this file",            # optional
      "metadata": {}                              # anything else, optional
    }

W_SS is the work one bucket does along its scooping path, per kg it carries away (Table 5-3
definition). Used in Eq. 34 it gives F_WS = W_SS * m0 / l_T, i.e. scooping power = W_SS * m_dot.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from dembody.io.schema import CaseError, format_validation_error

FORMAT_ID = "dembody.scooping-wss/1"


class SimulatedScoopingWork(BaseModel):
    """A simulated specific scooping work (see module docstring for the file format)."""

    model_config = ConfigDict(extra="forbid")

    format: Literal["dembody.scooping-wss/1"] = FORMAT_ID
    specific_scooping_work_J_per_kg: float = Field(..., ge=0.0, le=1e6, allow_inf_nan=False)
    belt_speed_m_per_s: float = Field(..., gt=0.0, le=50.0, allow_inf_nan=False)
    scooping_work_J: float | None = Field(None, ge=0.0)
    fill_mass_kg: float | None = Field(None, gt=0.0)
    fill_grade: float | None = Field(None, gt=0.0, le=1.5)
    feed: Literal["loaded", "return"] | None = None
    cohesion: str | None = None
    source: str = ""
    metadata: dict[str, Any] = Field(default_factory=dict)

    def to_json(self) -> str:
        return self.model_dump_json(indent=2, exclude_none=True)


def load_simulated_wss(path: str | Path) -> SimulatedScoopingWork:
    """Read and validate a simulated-W_SS result file; errors (`CaseError`) name the file and the field."""
    p = Path(path)
    if not p.is_file():
        raise CaseError(f"simulated W_SS file {str(p)!r} does not exist")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise CaseError(f"simulated W_SS file {str(p)!r} is not valid JSON: {exc}") from None
    try:
        out = SimulatedScoopingWork.model_validate(data)
    except ValidationError as exc:
        raise CaseError(f"simulated W_SS file {str(p)!r}:\n{format_validation_error(exc)}") from None
    if not out.source:
        out = out.model_copy(update={"source": p.name})
    return out
