"""The elevator as a machine: geometry, buckets, belt speed (shared by design and kinematics).

`ElevatorDescription()` with no arguments is the dissertation's test elevator (chapter 5.1):
axis distance 5.5 m, drive and tail drums d_T = 400 mm, drum radius plus belt thickness
r_T = 0.205 m (so a 5 mm belt), bucket pitch l_T = 0.138 m, 89 buckets 125 x 106 - C
(Table 2-6, Wutra Werksnorm C: b = 125 mm, e1 = 106 mm, V_b = 0.56 dm^3), lever arm from the
bucket's hinge to its centre of mass r_B = 0.053 m, belt speed 4.22 m/s (Table 5-1, series VIII).

Every field name carries its SI unit. Design-only inputs (bulk, fill grade, belt/chain data,
efficiency, W_SS and K curves) live in `dembody.elevator.design_inputs.DesignInputs`.
"""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, model_validator

from dembody.elevator.buckets import known_sizes, lookup_bucket, parse_designation
from dembody.geometry.bucket import BucketGeometry, cached_mass_properties

DEFAULT_BELT_SPEED = 4.22  # m/s, Table 5-1 series VIII, the speed of the scooping study
PositiveLength = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]


def estimate_bucket_mass(width_m: float, projection_m: float, height_m: float,
                         wall_thickness_m: float, material_density_kg_per_m3: float) -> float:
    """Rough bucket mass [kg] as an open sheet box: bottom b*e1, front and back b*h, two sides e1*h.

    Used only when the bucket mass is not given (the dissertation does not state it). It
    overestimates a rounded bucket's sheet area a little and ignores lips and bolts.
    """
    area = width_m * projection_m + 2.0 * width_m * height_m + 2.0 * projection_m * height_m
    return area * wall_thickness_m * material_density_kg_per_m3


class BucketSpec(BaseModel):
    """A bucket: by designation from Tables 2-4 to 2-7, or by explicit dimensions.

    `designation` "b x e1 [- SERIES]" in mm (e.g. "125x106-C" = Table 2-6). Explicit fields
    override the table; a size not in the tables needs width_m, projection_m and volume_m3.
    """

    model_config = ConfigDict(extra="forbid")

    designation: str | None = Field("125x106-C", description="b x e1 [mm] - series, e.g. 125x106-C")
    series: str | None = Field(None, description="table/series: T2-4..T2-7, 2-6, or an alias (C)")
    width_m: float | None = Field(None, gt=0.0, le=5.0, description="bucket width b [m]")
    projection_m: float | None = Field(None, gt=0.0, le=2.0, description="bucket projection e1 [m]")
    volume_m3: float | None = Field(None, gt=0.0, le=5.0, description="bucket volume V_B [m^3] (water fill)")
    height_m: float | None = Field(None, gt=0.0, le=2.0,
                                   description="bucket height [m] for the parametric bucket (mass, inertia); "
                                               "default: the 125 x 106 - C bucket's 0.100 m scaled with e1")
    wall_thickness_m: float = Field(0.001, gt=0.0, le=0.05,
                                    description="sheet thickness [m] for the mass estimate")
    material_density_kg_per_m3: float = Field(7850.0, gt=0.0, le=25000.0,
                                              description="sheet density [kg/m^3] for the mass estimate (steel)")

    @model_validator(mode="after")
    def _resolve(self) -> "BucketSpec":
        explicit = {"width_m": self.width_m, "projection_m": self.projection_m,
                    "volume_m3": self.volume_m3}
        if self.designation is None:
            missing = [k for k, v in explicit.items() if v is None]
            if missing:
                raise ValueError(f"bucket: without a designation give {', '.join(missing)} "
                                 f"explicitly (got designation=None)")
            return self
        b_mm, e1_mm, _ = parse_designation(self.designation)
        rows = lookup_bucket(self.designation, self.series)
        if not rows:
            missing = [k for k, v in explicit.items() if v is None]
            if missing:
                raise ValueError(
                    f"bucket.designation = {self.designation!r}"
                    f"{'' if self.series is None else f' (series {self.series!r})'} is not in "
                    f"Tables 2-4 to 2-7 (sizes there: {', '.join(known_sizes())}); give "
                    f"{', '.join(missing)} explicitly")
            return self
        if len(rows) > 1 and self.volume_m3 is None:
            where = "; ".join(f"Table {r.table} (series {r.series}) V_b = {r.printed['volume_dm3']} dm^3"
                              for r in rows)
            raise ValueError(f"bucket.designation = {self.designation!r} is ambiguous: {where}. "
                             f"Add the series (e.g. '{rows[0].designation}-{rows[0].series}') or "
                             f"give volume_m3")
        row = rows[0]
        if self.width_m is None:
            self.width_m = b_mm * 1e-3
        if self.projection_m is None:
            self.projection_m = e1_mm * 1e-3
        if self.volume_m3 is None:
            self.volume_m3 = row.volume
        return self

    def table_row(self) -> str | None:
        """"Table 2-6 row 1" when the designation names exactly one table row, else None."""
        if self.designation is None:
            return None
        rows = lookup_bucket(self.designation, self.series)
        return f"Table {rows[0].table} row {rows[0].row}" if len(rows) == 1 else None

    def geometry(self) -> BucketGeometry:
        """The parametric bucket (`dembody.geometry.bucket`, docs/bucket.md) of this size.

        b, e1 and the sheet thickness from this spec; height, front angle and bottom radius those of
        the default 125 x 106 - C bucket, height and radius scaled with e1 / 0.106 m (the radius
        capped at the largest that fits) unless height_m is given.
        """
        base = BucketGeometry()
        scale = self.projection_m / base.projection_m
        h = self.height_m if self.height_m is not None else base.height_m * scale
        g = BucketGeometry(width_m=self.width_m, projection_m=self.projection_m, height_m=h,
                           front_angle_deg=base.front_angle_deg, bottom_radius_m=0.0,
                           wall_thickness_m=self.wall_thickness_m)
        return g.with_(bottom_radius_m=min(base.bottom_radius_m * scale, g.max_bottom_radius()))

    def estimated_mass(self) -> float:
        """Bucket mass [kg]: the sheet mass of the parametric bucket `geometry()` (watertight mesh,
        divergence theorem) at material_density_kg_per_m3. 125 x 106 - C, 1 mm steel: 0.361 kg.
        (`estimate_bucket_mass` is the older open-box estimate, 0.488 kg for the same bucket.)"""
        return cached_mass_properties(self.geometry(), self.material_density_kg_per_m3).mass

    def estimated_inertia(self) -> float:
        """Own inertia [kg m^2] of the bucket sheet about the axis through its centre of mass
        parallel to the drum axis (the pitching axis), from `geometry()`."""
        return float(cached_mass_properties(self.geometry(), self.material_density_kg_per_m3).inertia_com[1, 1])


class ElevatorDescription(BaseModel):
    """A vertical bucket elevator (belt or chain) as a machine. Default: the test elevator."""

    model_config = ConfigDict(extra="forbid")

    axis_distance_m: PositiveLength = Field(5.5, le=500.0,
                                            description="axis distance head-tail drum h [m] (= lift height)")
    head_drum_diameter_m: PositiveLength = Field(0.4, le=10.0, description="drive (head) drum diameter d_T [m]")
    tail_drum_diameter_m: PositiveLength = Field(0.4, le=10.0, description="tail (boot) drum diameter [m]")
    belt_thickness_m: float = Field(0.005, ge=0.0, le=0.1,
                                    description="belt thickness s_G [m]; r_T = d_T/2 + s_G (0 for a chain)")
    bucket_pitch_m: PositiveLength = Field(0.138, le=10.0, description="bucket pitch l_T [m]")
    bucket_count: int | None = Field(None, gt=0, description="number of buckets; default: belt length / pitch")
    bucket: BucketSpec = Field(default_factory=BucketSpec)
    bucket_mass_kg: float | None = Field(None, gt=0.0, le=1000.0,
                                         description="mass of one empty bucket m_B [kg]; default: estimate")
    bucket_com_offset_m: float = Field(0.053, ge=0.0, le=5.0,
                                       description="lever arm hinge -> bucket centre of mass r_B [m]")
    belt_speed_m_per_s: float | None = Field(None, gt=0.0, le=50.0,
                                             description="belt speed v_Z [m/s]; default 4.22 when "
                                                         "drum_speed_rpm is not given either")
    drum_speed_rpm: float | None = Field(None, gt=0.0, le=5000.0,
                                         description="head drum speed [1/min], alternative to belt speed")

    @model_validator(mode="after")
    def _check(self) -> "ElevatorDescription":
        if self.belt_speed_m_per_s is not None and self.drum_speed_rpm is not None:
            raise ValueError(f"give belt_speed_m_per_s or drum_speed_rpm, not both (got "
                             f"{self.belt_speed_m_per_s} m/s and {self.drum_speed_rpm} 1/min)")
        r_head, r_tail = self.head_pitch_radius_m, self.tail_pitch_radius_m
        if self.axis_distance_m <= r_head + r_tail:
            raise ValueError(f"axis_distance_m = {self.axis_distance_m} must exceed the sum of the "
                             f"drum pitch radii {r_head + r_tail:.4g} m")
        if self.bucket_count is not None:
            n_fit = self.belt_length_m / self.bucket_pitch_m
            if abs(self.bucket_count - n_fit) > 1.0:
                raise ValueError(f"bucket_count = {self.bucket_count} does not fit the belt: belt "
                                 f"length {self.belt_length_m:.4f} m / pitch {self.bucket_pitch_m} m "
                                 f"= {n_fit:.2f} buckets (allowed: within 1 of that, or leave it out)")
        return self

    # --- derived geometry -------------------------------------------------------------------
    @property
    def head_pitch_radius_m(self) -> float:
        """r_T at the head drum [m]: drum radius plus belt thickness (where the buckets sit)."""
        return 0.5 * self.head_drum_diameter_m + self.belt_thickness_m

    @property
    def tail_pitch_radius_m(self) -> float:
        """r_T at the tail drum [m]."""
        return 0.5 * self.tail_drum_diameter_m + self.belt_thickness_m

    @property
    def belt_length_m(self) -> float:
        """Closed length of the bucket line at r_T [m] (open belt over two drums)."""
        a, r1, r2 = self.axis_distance_m, self.head_pitch_radius_m, self.tail_pitch_radius_m
        d = r1 - r2
        return 2.0 * math.sqrt(a * a - d * d) + math.pi * (r1 + r2) + 2.0 * d * math.asin(d / a)

    @property
    def resolved_bucket_count(self) -> int:
        """Bucket count: given, or belt length / pitch rounded to the nearest integer."""
        if self.bucket_count is not None:
            return self.bucket_count
        return int(round(self.belt_length_m / self.bucket_pitch_m))

    @property
    def belt_speed(self) -> float:
        """v_Z [m/s]: given, or from the head drum rpm, v = 2 pi N / 60 * r_T,head, or 4.22."""
        if self.belt_speed_m_per_s is not None:
            return float(self.belt_speed_m_per_s)
        if self.drum_speed_rpm is None:
            return DEFAULT_BELT_SPEED
        return 2.0 * math.pi * self.drum_speed_rpm / 60.0 * self.head_pitch_radius_m

    @property
    def drum_speed(self) -> float:
        """Head drum speed [1/min] belonging to the belt speed."""
        if self.drum_speed_rpm is not None:
            return float(self.drum_speed_rpm)
        return self.belt_speed / self.head_pitch_radius_m * 60.0 / (2.0 * math.pi)

    @property
    def bucket_mass(self) -> float:
        """m_B [kg]: given, or the sheet mass of the parametric bucket (`BucketSpec.estimated_mass`)."""
        if self.bucket_mass_kg is not None:
            return float(self.bucket_mass_kg)
        return self.bucket.estimated_mass()

    @property
    def bucket_mass_is_estimate(self) -> bool:
        return self.bucket_mass_kg is None
