"""Command-line group `dembody elevator ...`."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer

app = typer.Typer(help="Bucket-elevator tools.", no_args_is_help=True)


def _fail(msg: str) -> None:
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(code=2)


@app.command()
def design(
    case: Path = typer.Argument(..., help="case file (YAML) with 'elevator:' and 'design:' sections"),
    as_json: bool = typer.Option(False, "--json", help="print the report as JSON instead of text"),
    plot: Optional[Path] = typer.Option(None, "--plot", help="write the one-page figure (PNG/PDF/SVG)"),
    simulated_wss: Optional[Path] = typer.Option(
        None, "--simulated-wss",
        help="JSON result of a scooping study (specific_scooping_work_J_per_kg, belt_speed_m_per_s); "
             "put into Eq. 34 and reported beside the handbook values"),
    output: Optional[Path] = typer.Option(None, "--output", "-o", help="write the report to this file"),
) -> None:
    """Design numbers by VDI 2324 / Beumer-Wehmeier / Dilefeld (Eq. 8-34) for CASE."""
    from dembody.elevator.case import CaseError, load_case
    from dembody.elevator.design import design_elevator
    from dembody.elevator.simulated import load_simulated_wss

    try:
        c = load_case(case)
        sim = load_simulated_wss(simulated_wss) if simulated_wss is not None else c.simulated_wss
        result = design_elevator(c.description, c.inputs, simulated_wss=sim, base_dir=c.base_dir,
                                 title=c.title)
    except (CaseError, ValueError) as exc:
        _fail(str(exc))
        return
    text = result.to_json() if as_json else result.to_text()
    if output is not None:
        output.parent.mkdir(parents=True, exist_ok=True)
        output.write_text(text if text.endswith("\n") else text + "\n", encoding="utf-8")
    else:
        typer.echo(text.rstrip("\n"))
    if plot is not None:
        result.plot(plot)
        typer.echo(f"figure written to {plot}", err=True)


@app.command()
def buckets(
    check: bool = typer.Option(False, "--check", help="recompute r_T/r_a and theta of every row "
                                                      "(Eq. 32-33) and report rows that do not match"),
    size: Optional[str] = typer.Option(None, "--size", help="look up one size, e.g. 125x106 or 125x106-C"),
    as_json: bool = typer.Option(False, "--json", help="JSON output"),
) -> None:
    """The bucket series of Tables 2-4 to 2-7 (Dilefeld), a lookup, or the table check."""
    from dataclasses import asdict

    from dembody.elevator import buckets as bk

    if size is not None:
        try:
            rows = bk.lookup_bucket(size)
        except ValueError as exc:
            _fail(str(exc))
            return
        if not rows:
            _fail(f"bucket size {size!r} is not in Tables 2-4 to 2-7; sizes there: "
                  f"{', '.join(bk.known_sizes())}")
        if as_json:
            typer.echo(json.dumps([asdict(r) for r in rows], indent=2))
        else:
            for r in rows:
                p = r.printed
                typer.echo(f"Table {r.table} row {r.row} ({r.series}): {r.designation}  "
                           f"V_b = {p['volume_dm3']} dm^3, D_T = {p['drum_diameter_m']} m, "
                           f"l_T = {p['pitch_m']} m, r_T/r_a = {p['rT_over_ra']}, theta = {p['theta']}")
        return
    if check:
        result = bk.check_bucket_tables()
        typer.echo(json.dumps(result.to_dict(), indent=2) if as_json else result.to_text())
        if result.mismatches:
            raise typer.Exit(code=1)
        return
    typer.echo(json.dumps(bk.tables_dict(), indent=2) if as_json else bk.tables_text().rstrip("\n"))


@app.command()
def speeds(
    as_json: bool = typer.Option(False, "--json", help="JSON output"),
) -> None:
    """Check Table 5-1 (test elevator speed series): Fr^2 by Eq. 9 and the class of Table 2-2."""
    from dembody.elevator.speeds import check_speed_table

    result = check_speed_table()
    typer.echo(json.dumps(result.to_dict(), indent=2) if as_json else result.to_text())
