"""Bucket series of Tables 2-4 to 2-7 (Dilefeld) as package data, a lookup by size and the table check.

The data file ``data/bucket_series.json`` keeps every value as the printed string, so the check can
use the rounding of the print itself: a printed ``0.610`` stands for any value in [0.6095, 0.6105].

Units: sizes (width b, projection e1) in mm in the designation, everything returned in SI
(m, m^3); r_T/r_a and theta are dimensionless (theta in rad).
"""

from __future__ import annotations

import json
import re
from dataclasses import asdict, dataclass
from functools import lru_cache
from importlib import resources

DATA_FILE = "bucket_series.json"
TEST_ELEVATOR_FILE = "test_elevator_tables.json"

# "125x106", "125 x 106", "125×106", optionally followed by "- C" (series or alias)
_DESIGNATION = re.compile(r"^\s*(\d+)\s*[x×X*]\s*(\d+)\s*(?:-\s*([A-Za-z0-9_.\-]+))?\s*$")


@dataclass(frozen=True)
class BucketRow:
    """One printed row of Tables 2-4 to 2-7 (SI values plus the printed strings)."""

    table: str              # "2-4" ... "2-7"
    series: str             # "T2-4" ... "T2-7"
    row: int                # 1-based row number in the printed table
    designation: str        # "125x106"
    width: float            # b [m]
    projection: float       # e1 [m]
    volume: float           # V_b [m^3]
    drum_diameter: float    # D_T [m]
    pitch: float            # l_T [m]
    printed: dict           # the printed strings of all columns

    @property
    def printed_rT_over_ra(self) -> float:
        return float(self.printed["rT_over_ra"])

    @property
    def printed_theta(self) -> float:
        return float(self.printed["theta"])


@dataclass(frozen=True)
class BucketTable:
    table: str
    series: str
    aliases: tuple[str, ...]
    maker: str
    standard: str
    discharge_range: str
    title_de: str
    rows: tuple[BucketRow, ...]


def _read_data(name: str) -> dict:
    text = resources.files("dembody.elevator").joinpath("data", name).read_text(encoding="utf-8")
    return json.loads(text)


@lru_cache(maxsize=1)
def bucket_tables() -> tuple[BucketTable, ...]:
    """All four bucket series, in print order."""
    data = _read_data(DATA_FILE)
    columns = data["columns"]
    tables = []
    for t in data["tables"]:
        rows = []
        for i, raw in enumerate(t["rows"], start=1):
            printed = dict(zip(columns, raw, strict=True))
            b_mm, e1_mm, _ = parse_designation(printed["designation"])
            rows.append(BucketRow(
                table=t["table"], series=t["series"], row=i, designation=f"{b_mm}x{e1_mm}",
                width=b_mm * 1e-3, projection=e1_mm * 1e-3,
                volume=float(printed["volume_dm3"]) * 1e-3,
                drum_diameter=float(printed["drum_diameter_m"]), pitch=float(printed["pitch_m"]),
                printed=printed))
        tables.append(BucketTable(
            table=t["table"], series=t["series"], aliases=tuple(t["aliases"]), maker=t["maker"],
            standard=t["standard"], discharge_range=t["discharge_range"], title_de=t["title_de"],
            rows=tuple(rows)))
    return tuple(tables)


def series_names() -> dict[str, str]:
    """Map of every accepted series name or alias (lower case) to its series id ("T2-4" ...)."""
    names = {}
    for t in bucket_tables():
        for n in (t.series, t.table, f"table {t.table}", *t.aliases):
            names[n.lower()] = t.series
    return names


def parse_designation(text: str) -> tuple[int, int, str | None]:
    """Split a bucket designation "b x e1 [- series]" into (b [mm], e1 [mm], series or None)."""
    m = _DESIGNATION.match(str(text))
    if not m:
        raise ValueError(f"bucket designation {text!r} is not of the form 'b x e1' or "
                         f"'b x e1 - SERIES' with b and e1 in mm, e.g. '125x106-C'")
    return int(m.group(1)), int(m.group(2)), m.group(3)


def known_sizes() -> list[str]:
    """Sorted unique sizes "b x e1" found in the tables."""
    sizes = {r.designation for t in bucket_tables() for r in t.rows}
    return sorted(sizes, key=lambda s: tuple(int(v) for v in s.split("x")))


def lookup_bucket(designation: str, series: str | None = None) -> list[BucketRow]:
    """Rows of Tables 2-4 to 2-7 for a bucket size.

    `designation` is "b x e1" in mm, optionally with "- SERIES" (for example "125x106-C": C is
    Wutra's Werksnorm C, Table 2-6). `series` (id "T2-6", table "2-6" or an alias) narrows the
    search; a series in the designation and a different `series` argument is an error. Returns all
    matching rows (exact duplicates printed in one table are returned once); an empty list when the
    size is not in the tables.
    """
    b_mm, e1_mm, suffix = parse_designation(designation)
    names = series_names()
    wanted = None
    for given in (suffix, series):
        if given is None:
            continue
        sid = names.get(given.lower())
        if sid is None:
            raise ValueError(f"bucket series {given!r} is unknown; allowed: "
                             f"{sorted({t.series for t in bucket_tables()})} or aliases "
                             f"{sorted(a for t in bucket_tables() for a in t.aliases)}")
        if wanted is not None and sid != wanted:
            raise ValueError(f"bucket designation {designation!r} names series {wanted} but "
                             f"series={series!r} names {sid}")
        wanted = sid
    size = f"{b_mm}x{e1_mm}"
    found: list[BucketRow] = []
    for t in bucket_tables():
        if wanted is not None and t.series != wanted:
            continue
        seen = set()
        for r in t.rows:
            key = tuple(r.printed.values())
            if r.designation == size and key not in seen:
                seen.add(key)
                found.append(r)
    return found


# ---------------------------------------------------------------------------------------------
# Table check: recompute r_T/r_a (Eq. 32) and theta (Eq. 33) of every row from its own D_T, l_T, e1
# ---------------------------------------------------------------------------------------------

def _half_unit(printed: str) -> float:
    """Half a unit of the last printed digit: the rounding interval of a printed number."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0 ** (-decimals)


@dataclass(frozen=True)
class RowCheck:
    table: str
    row: int
    designation: str
    drum_diameter_m: float
    pitch_m: float
    projection_m: float
    rT_over_ra_printed: str
    rT_over_ra_computed: float
    rT_over_ra_ok: bool
    theta_printed: str
    theta_computed: float
    theta_ok: bool
    duplicate_of_row: int | None

    @property
    def ok(self) -> bool:
        return self.rT_over_ra_ok and self.theta_ok


@dataclass(frozen=True)
class TableCheck:
    """Result of `check_bucket_tables`: one RowCheck per printed row."""

    rows: tuple[RowCheck, ...]
    tolerance_note: str

    @property
    def mismatches(self) -> list[RowCheck]:
        return [r for r in self.rows if not r.ok]

    @property
    def duplicates(self) -> list[RowCheck]:
        return [r for r in self.rows if r.duplicate_of_row is not None]

    def to_dict(self) -> dict:
        return {"tolerance": self.tolerance_note,
                "rows_checked": len(self.rows),
                "mismatches": [asdict(r) for r in self.mismatches],
                "duplicates": [asdict(r) for r in self.duplicates],
                "spread": {t: {"rT_over_ra": list(a), "theta": list(b)}
                           for t, (a, b) in self.spread().items()},
                "rows": [asdict(r) for r in self.rows]}

    def to_text(self) -> str:
        head = (f"{'table':<6}{'row':>4}  {'b x e1':<9}{'D_T [m]':>8}{'l_T [m]':>8}"
                f"{'rT/ra print':>12}{'computed':>10}{'':>3}{'theta print':>12}{'computed':>10}{'':>3}")
        lines = ["Table check: r_T/r_a = r_T/(r_T + e1) (Eq. 32) and theta = l_T/r_T (Eq. 33), "
                 "r_T = D_T/2, recomputed from each row's own D_T, l_T and e1",
                 f"Tolerance: {self.tolerance_note}", "", head, "-" * len(head)]
        for r in self.rows:
            note = "" if r.duplicate_of_row is None else f"  (repeats row {r.duplicate_of_row})"
            lines.append(
                f"{r.table:<6}{r.row:>4}  {r.designation:<9}{r.drum_diameter_m:>8.3f}{r.pitch_m:>8.3f}"
                f"{r.rT_over_ra_printed:>12}{r.rT_over_ra_computed:>10.5f}{'' if r.rT_over_ra_ok else ' !!':>3}"
                f"{r.theta_printed:>12}{r.theta_computed:>10.5f}{'' if r.theta_ok else ' !!':>3}{note}")
        lines.append("")
        if self.mismatches:
            lines.append(f"{len(self.mismatches)} of {len(self.rows)} rows do NOT match their print:")
            for r in self.mismatches:
                what = [n for n, ok in (("r_T/r_a", r.rT_over_ra_ok), ("theta", r.theta_ok)) if not ok]
                lines.append(f"  Table {r.table} row {r.row} ({r.designation}): {', '.join(what)}")
        else:
            lines.append(f"All {len(self.rows)} rows match their printed r_T/r_a and theta "
                         f"within the rounding of the print.")
        for r in self.duplicates:
            lines.append(f"Note: Table {r.table} row {r.row} ({r.designation}) repeats row "
                         f"{r.duplicate_of_row} of the same table exactly (kept as printed).")
        lines.append("")
        lines.append("Spread per table (Dilefeld: 'annaehernd konstant'):")
        for table, (rat, th) in self.spread().items():
            lines.append(f"  Table {table}: r_T/r_a {rat[0]:.3f} ... {rat[1]:.3f}, "
                         f"theta {th[0]:.3f} ... {th[1]:.3f} rad")
        return "\n".join(lines)

    def spread(self) -> dict[str, tuple[tuple[float, float], tuple[float, float]]]:
        """Per table: (min, max) of the computed r_T/r_a and of the computed theta."""
        out: dict[str, tuple[tuple[float, float], tuple[float, float]]] = {}
        for table in dict.fromkeys(r.table for r in self.rows):
            rows = [r for r in self.rows if r.table == table]
            rat = [r.rT_over_ra_computed for r in rows]
            th = [r.theta_computed for r in rows]
            out[table] = ((min(rat), max(rat)), (min(th), max(th)))
        return out


def check_bucket_tables(extra_tolerance: float = 1e-9,
                        tables: tuple[BucketTable, ...] | None = None) -> TableCheck:
    """Recompute r_T/r_a (Eq. 32) and theta (Eq. 33) of every row of Tables 2-4 to 2-7.

    r_T = D_T/2 [m] (the tables give the drum diameter only, no belt thickness),
    r_a = r_T + e1 [m]. A row matches when the computed value lies within half a unit of the last
    printed digit of the printed value (plus `extra_tolerance` for float round-off at exact
    halves such as 0.475/0.4 = 1.1875 printed 1.188). Mismatches are reported, never hidden.
    `tables` defaults to the package data (other tables: for testing the check itself).
    """
    out = []
    for t in (bucket_tables() if tables is None else tables):
        first_seen: dict[tuple, int] = {}
        for r in t.rows:
            r_T = r.drum_diameter / 2.0
            ratio = r_T / (r_T + r.projection)
            theta = r.pitch / r_T
            p_ratio, p_theta = r.printed["rT_over_ra"], r.printed["theta"]
            key = tuple(r.printed.values())
            dup = first_seen.get(key)
            first_seen.setdefault(key, r.row)
            out.append(RowCheck(
                table=t.table, row=r.row, designation=r.designation,
                drum_diameter_m=r.drum_diameter, pitch_m=r.pitch, projection_m=r.projection,
                rT_over_ra_printed=p_ratio, rT_over_ra_computed=ratio,
                rT_over_ra_ok=abs(ratio - float(p_ratio)) <= _half_unit(p_ratio) + extra_tolerance,
                theta_printed=p_theta, theta_computed=theta,
                theta_ok=abs(theta - float(p_theta)) <= _half_unit(p_theta) + extra_tolerance,
                duplicate_of_row=dup))
    return TableCheck(rows=tuple(out),
                      tolerance_note="half a unit of the last printed digit (0.0005 for 3 decimals)")


def tables_text() -> str:
    """The four bucket tables as printed, as plain text."""
    lines = []
    for t in bucket_tables():
        lines.append(f"Table {t.table} ({t.series}; aliases: {', '.join(t.aliases)}): {t.maker}, "
                     f"{t.standard}, {t.discharge_range}")
        lines.append(f"  {'b x e1 [mm]':<12}{'V_b [dm^3]':>11}{'D_T [m]':>9}{'l_T [m]':>9}"
                     f"{'r_T/r_a':>9}{'theta':>8}")
        for r in t.rows:
            p = r.printed
            lines.append(f"  {r.designation:<12}{p['volume_dm3']:>11}{p['drum_diameter_m']:>9}"
                         f"{p['pitch_m']:>9}{p['rT_over_ra']:>9}{p['theta']:>8}")
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def tables_dict() -> list[dict]:
    """The four bucket tables as plain data (for JSON output)."""
    return [{"table": t.table, "series": t.series, "aliases": list(t.aliases), "maker": t.maker,
             "standard": t.standard, "discharge_range": t.discharge_range,
             "rows": [dict(r.printed, row=r.row) for r in t.rows]} for t in bucket_tables()]


def printed_test_elevator_tables() -> dict:
    """Printed Tables 5-1, 5-2 and 5-3 of the test elevator (strings as printed)."""
    return _read_data(TEST_ELEVATOR_FILE)
