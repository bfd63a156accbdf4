"""`dembody bucket`: generate the parametric scooping bucket, write its STL, print its numbers."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from dembody.cli.common import echo_json, fail
from dembody.geometry.bucket import STEEL_DENSITY, BucketGeometry


def bucket_command(
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="STL file to write (binary, metres)"),
    width: float = typer.Option(BucketGeometry.width_m, "--width", help="width b along the drum axis [m]"),
    projection: float = typer.Option(BucketGeometry.projection_m, "--projection", help="projection e1 [m]"),
    height: float = typer.Option(BucketGeometry.height_m, "--height", help="height h, bottom to rim [m]"),
    front_angle: float = typer.Option(BucketGeometry.front_angle_deg, "--front-angle",
                                      help="front wall against back wall [deg], 0 = box"),
    bottom_radius: float = typer.Option(BucketGeometry.bottom_radius_m, "--bottom-radius",
                                        help="inner radius of the bottom corners [m]"),
    thickness: float = typer.Option(BucketGeometry.wall_thickness_m, "--thickness", help="sheet thickness [m]"),
    element_size: float = typer.Option(BucketGeometry.element_size_m, "--element-size",
                                       help="triangle edge length on straight walls [m]"),
    arc_segments: int = typer.Option(BucketGeometry.arc_segments, "--arc-segments",
                                     help="segments per bottom-corner arc"),
    mount_height: Optional[float] = typer.Option(None, "--mount-height",
                                                 help="frame origin above the bottom [m] (default: centre of mass)"),
    density: float = typer.Option(STEEL_DENSITY, "--density", help="sheet density [kg/m^3] (steel)"),
    png: Optional[Path] = typer.Option(None, "--png", help="PNG of the section and a 3D view"),
    ascii_stl: bool = typer.Option(False, "--ascii", help="ASCII instead of binary STL"),
    as_json: bool = typer.Option(False, "--json", help="JSON output"),
) -> None:
    """Parametric scooping bucket: dimensions, water-fill volume, sheet mass, centre of mass; STL."""
    from dembody.geometry.bucket import bucket_mesh, bucket_summary, plot_bucket, summary_text

    try:
        g = BucketGeometry(width_m=width, projection_m=projection, height_m=height,
                           front_angle_deg=front_angle, bottom_radius_m=bottom_radius,
                           wall_thickness_m=thickness, element_size_m=element_size,
                           arc_segments=arc_segments, mount_height_m=mount_height)
        summary = bucket_summary(g, density)
    except ValueError as exc:
        fail(str(exc))
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        bucket_mesh(g).save_stl(out, binary=not ascii_stl)
        summary["stl"] = str(out)
    if png is not None:
        png.parent.mkdir(parents=True, exist_ok=True)
        summary["png"] = plot_bucket(g, png)
    if as_json:
        echo_json(summary)
    else:
        typer.echo(summary_text(summary))
