"""`dembody rig`: the motor-driven test rig (series I, II, III of the thesis, section 4.4.3)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Optional

import typer

from dembody.cli.common import echo_json, fail, output_folder


def rig_command(
    series: Optional[str] = typer.Option(None, "--series", "-s", help="I (no load), II (4 kg eccentric), III (scooping PVC)"),
    frequency: Optional[float] = typer.Option(None, "--frequency", "-f", help="inverter frequency [Hz], 0 < f <= 50"),
    machine: str = typer.Option("builtin", "--machine", help="builtin | fmu (the motor_rotor FMU built from C)"),
    quick: bool = typer.Option(False, "--quick", help="series III: coarse particles, one revolution (a check, not a result)"),
    all_series: bool = typer.Option(False, "--all", help="run the dissertation's series: I 5..50 Hz, II 5..35 Hz, III 5/10/15 Hz "
                                    "(with --series / --frequency: only those; results merge into --out/summary.json)"),
    as_json: bool = typer.Option(False, "--json", help="print the result as JSON"),
    out: Path = typer.Option(Path("runs/rig"), "--out", "-o", help="output folder (JSON, plots)"),
    ratio: float = typer.Option(4.8, "--ratio", help="belt ratio w_motor / w_cross (the text 4.8; Simulink figure 4.48)"),
    breakdown_scaling: str = typer.Option("constant", "--breakdown-scaling",
                                          help="constant (M_k independent of f) | frequency (M_k f / 50 Hz)"),
    particle_scale: Optional[float] = typer.Option(None, "--particle-scale", help="series III: diameter factor on PVC 2.5-6 mm"),
    revolutions: Optional[float] = typer.Option(None, "--revolutions", help="series III: revolutions after the start"),
    fill_height: float = typer.Option(0.115, "--fill-height", help="PVC bed height [m] (bin 0.58 m high)"),
    axis_height: Optional[float] = typer.Option(None, "--axis-height", help="cross axis above the bin floor [m]"),
    allow_above_rated: bool = typer.Option(False, "--allow-above-rated", help="allow f > 50 Hz"),
) -> None:
    """Simulate the test rig: speed, power, bucket torque, fill, section views (docs/rig.md)."""
    from dembody.rig.drive import MACHINE_KINDS, RigDrive, check_frequency
    from dembody.rig.geometry import RigGeometry
    from dembody.rig.scoop import QUICK_SETTINGS, ScoopSettings
    from dembody.rig.series import check_series, drive_summary, run_all, run_drive_series

    try:
        if machine not in MACHINE_KINDS:
            raise ValueError(f"--machine = {machine!r} is unknown; allowed: {', '.join(MACHINE_KINDS)}")
        geometry = RigGeometry(fill_height=fill_height, axis_height=axis_height)
        drive = RigDrive(ratio=ratio, breakdown_scaling=breakdown_scaling)
        settings = QUICK_SETTINGS if quick else ScoopSettings()
        if particle_scale is not None:
            settings = replace(settings, particle_scale=particle_scale)
        if revolutions is not None:
            settings = replace(settings, revolutions=revolutions)
        if all_series or (series is not None and series.strip().upper() == "III"):
            from dembody.io.progress import print_compile_notice_if_cold

            print_compile_notice_if_cold(meshes=True)  # series III runs the DEM scoop
        if all_series:
            from dembody.rig.series import SERIES

            chosen = (check_series(series),) if series is not None else SERIES
            freqs = None
            if frequency is not None:
                f = check_frequency(frequency, allow_above_rated)
                freqs = {s: [f] for s in chosen}
            result = run_all(out, machine, quick, drive, geometry, settings, series=chosen, frequencies=freqs,
                             progress=lambda s: typer.echo(s, err=True))
        else:
            if series is None or frequency is None:
                raise ValueError("give --series (I, II, III) and --frequency F [Hz], or --all")
            s = check_series(series)
            f = check_frequency(frequency, allow_above_rated)
            if s == "III":
                result = run_all(out, machine, quick, drive, geometry, settings, series=("III",),
                                 frequencies={"III": [f]}, progress=lambda m: typer.echo(m, err=True))
            else:
                run = run_drive_series(s, f, drive, machine, allow_above_rated=allow_above_rated)
                result = drive_summary(run, s)
                output_folder(out)
                from dembody.io.files import atomic_write_text

                atomic_write_text(out / f"series_{s}_{f:g}Hz.json", json.dumps(run.to_dict()))
                run.plot(out / f"series_{s}_{f:g}Hz.png", title=f"series {s}, {f:g} Hz ({machine} machine)")
    except ValueError as err:
        fail(str(err))
    if as_json:
        echo_json(result, indent=1)
    else:
        typer.echo(_text(result))
    typer.echo(f"results in {out}", err=True)


def _text(result: dict) -> str:
    if "series" in result:
        r = result
        return (f"series {r['series']} at {r['frequency_Hz']:g} Hz: peak power {r['peak_power_W']:.1f} W, "
                f"{'turns' if r['started'] else 'does NOT start'}; steady {r['steady_speed_rpm']:.2f} rpm, "
                f"{r['steady_power_W']:.1f} W (swing {r['power_swing_W']:.1f} W)")
    lines = []
    for s in result.get("drive_series", []):
        lines.append(f"series {s['series']:>3} {s['frequency_Hz']:>4g} Hz: peak {s['peak_power_W']:7.1f} W, "
                     f"steady {s['steady_speed_rpm']:7.2f} rpm, {'turns' if s['started'] else 'does NOT start'}")
    for s in result.get("series_III", []):
        scoops = ", ".join(f"#{e['scoop']}: {e['peak_power_W']:.0f} W, fill {e['fill_leaving_kg']:.3f} kg"
                           for e in s["scoops"])
        lines.append(f"series III {s['frequency_Hz']:g} Hz ({s['particles']} particles x{s['particle_scale']:g}): "
                     f"no-load peak {s['no_load_peak_power_W']:.0f} W; scoops {scoops or 'none completed'}")
    return "\n".join(lines)
