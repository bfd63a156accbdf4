"""User-given design curves: specific scooping work W_SS(v) and reduction factor K(t_F).

The handbook curves (Beumer-Wehmeier / VDI 2324: W_SS over belt speed, Fig. 2-14; Wehmeier's
K over the relative bucket sequence time, Fig. 2-15; Dilefeld's W_SS, Figs. 2-17/2-18) are figures
in the source, not tables, so dembody does not ship them: the user reads them off the figure and
gives them as CSV files.

CSV format (comment lines start with '#'; a '# source: ...' line is carried into the report):

    # source: read from Fig. 2-14, PVC granulate, by <who>, <date>
    belt_speed_m_per_s,specific_scooping_work_J_per_kg
    0.5,10.0
    1.0,14.0

    relative_bucket_sequence_time_s,reduction_factor
    0.05,0.8

The header names carry the units and must be exactly these. x must increase strictly; values are
interpolated linearly and never extrapolated (a query outside the range is an error).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

WSS_COLUMNS = ("belt_speed_m_per_s", "specific_scooping_work_J_per_kg")
K_COLUMNS = ("relative_bucket_sequence_time_s", "reduction_factor")


@dataclass(frozen=True)
class Curve:
    """A piecewise-linear curve y(x) read from a CSV file or given inline."""

    name: str                      # what the curve is, for messages ("W_SS(v)")
    x_name: str                    # column name with unit
    y_name: str
    x: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)
    source: str = ""               # '# source:' line or file name

    def __call__(self, xq: float) -> float:
        """Linear interpolation at xq; outside [x_min, x_max] raises ValueError (no extrapolation)."""
        lo, hi = float(self.x[0]), float(self.x[-1])
        # tiny slack so a query exactly at an end point after unit round-off still passes
        slack = 1e-12 * max(1.0, abs(hi))
        if not (lo - slack <= xq <= hi + slack):
            raise ValueError(f"{self.name}: {self.x_name} = {xq:.6g} is outside the curve's range "
                             f"[{lo:.6g}, {hi:.6g}] ({self.source}); extend the curve, "
                             f"dembody does not extrapolate")
        return float(np.interp(xq, self.x, self.y))

    def to_dict(self) -> dict:
        return {"name": self.name, "source": self.source, "columns": [self.x_name, self.y_name],
                "points": [[float(a), float(b)] for a, b in zip(self.x, self.y)]}


def make_curve(name: str, columns: tuple[str, str], points, source: str = "",
               y_min: float = 0.0) -> Curve:
    """Build and validate a curve from (x, y) points."""
    pts = [(float(a), float(b)) for a, b in points]
    if len(pts) < 2:
        raise ValueError(f"{name}: needs at least 2 points, got {len(pts)} ({source})")
    x = np.array([p[0] for p in pts], dtype=np.float64)
    y = np.array([p[1] for p in pts], dtype=np.float64)
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError(f"{name}: all values must be finite numbers ({source})")
    if np.any(np.diff(x) <= 0):
        i = int(np.argmax(np.diff(x) <= 0))
        raise ValueError(f"{name}: {columns[0]} must increase strictly; row {i + 2} has "
                         f"{x[i + 1]:.6g} after {x[i]:.6g} ({source})")
    if np.any(x < 0):
        raise ValueError(f"{name}: {columns[0]} must be >= 0, got {x.min():.6g} ({source})")
    if np.any(y < y_min):
        raise ValueError(f"{name}: {columns[1]} must be >= {y_min:g}, got {y.min():.6g} ({source})")
    return Curve(name=name, x_name=columns[0], y_name=columns[1], x=x, y=y, source=source)


def parse_curve_csv(text: str, name: str, columns: tuple[str, str], origin: str = "") -> Curve:
    """Parse CSV text (see module docstring) into a Curve."""
    source = ""
    body = []
    for line in text.splitlines():
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            c = s.lstrip("#").strip()
            if c.lower().startswith("source:") and not source:
                source = c.split(":", 1)[1].strip()
            continue
        body.append(s)
    if not body:
        raise ValueError(f"{name}: {origin or 'CSV'} holds no header and no data")
    rows = list(csv.reader(io.StringIO("\n".join(body))))
    header = tuple(h.strip() for h in rows[0])
    if header != columns:
        raise ValueError(f"{name}: {origin or 'CSV'} header is {','.join(header)!r}; "
                         f"expected exactly {','.join(columns)!r} (the names carry the units)")
    pts = []
    for i, r in enumerate(rows[1:], start=2):
        if len(r) != 2:
            raise ValueError(f"{name}: {origin} data row {i} has {len(r)} fields, expected 2")
        try:
            pts.append((float(r[0]), float(r[1])))
        except ValueError:
            raise ValueError(f"{name}: {origin} data row {i} = {r!r} is not two numbers") from None
    src = f"{origin}: {source}" if source and origin else (source or origin)
    return make_curve(name, columns, pts, source=src)


def load_curve_csv(path: str | Path, name: str, columns: tuple[str, str]) -> Curve:
    """Read a curve CSV file."""
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"{name}: curve file {str(p)!r} does not exist")
    return parse_curve_csv(p.read_text(encoding="utf-8"), name, columns, origin=p.name)


def wss_curve_from_csv(path: str | Path) -> Curve:
    """W_SS(v) [J/kg over m/s] from CSV."""
    return load_curve_csv(path, "W_SS(v)", WSS_COLUMNS)


def k_curve_from_csv(path: str | Path) -> Curve:
    """K(t_F) [- over s] from CSV."""
    return load_curve_csv(path, "K(t_F)", K_COLUMNS)
