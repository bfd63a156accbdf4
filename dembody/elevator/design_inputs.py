"""Design-only inputs for the standard hand methods (VDI 2324, Beumer-Wehmeier, Dilefeld).

The machine itself is `ElevatorDescription`; this model holds what only the design calculation
needs: bulk density, fill grade, belt or chain data, take-up force, drive efficiency, the curves
W_SS(v) and K(t_F), and the optional inputs of the scooping-work estimate (Eq. 25-27).
Every field name carries its SI unit.

Defaults are the test elevator with PVC granulate (675 kg/m^3, section 5) and a fill grade of 0.79,
which gives about 0.3 kg per 0.56 dm^3 bucket (Table 5-2). Belt width, belt mass per metre, take-up
force per spindle and drive efficiency are not in the dissertation: the defaults are assumptions,
marked as such in docs/elevator_design.md.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, model_validator

from dembody.elevator.curves import K_COLUMNS, WSS_COLUMNS, Curve, load_curve_csv, make_curve

# Bending constant xi of Eq. 21 [N/m]
XI_TEXTILE = 1.2e4
XI_STEEL_CORD = 2.0e4
# Eq. 20: deflection resistance = 4 x bending resistance (textile), 3 x (steel cord)
DEFLECTION_FACTOR = {"textile": 4.0, "steel_cord": 3.0}


class BeltTraction(BaseModel):
    """Belt as traction means (Eq. 18, 20, 21)."""

    model_config = ConfigDict(extra="forbid")

    kind: Literal["belt"] = "belt"
    belt_type: Literal["textile", "steel_cord"] = Field("textile", description="xi and Eq. 20 factor")
    width_m: float = Field(0.15, gt=0.0, le=5.0, description="belt width B [m] (assumed 150 mm)")
    mass_per_length_kg_per_m: float = Field(0.9, ge=0.0, le=500.0,
                                            description="belt mass per metre m'_Z [kg/m] (assumed)")
    bending_constant_N_per_m: float | None = Field(
        None, gt=0.0, le=1e7, description="xi of Eq. 21 [N/m]; default 1.2e4 textile, 2e4 steel cord")
    bending_tension: Literal["mean", "signed"] = Field(
        "mean", description="Eq. 21 tension term: 'mean' = (|F_W(Leer)| + F_W(Last))/2, the mean "
                            "strand tension; 'signed' = (F_W(Leer) + F_W(Last))/2 as printed with "
                            "the signed return-strand resistance of Eq. 12")

    @property
    def xi(self) -> float:
        if self.bending_constant_N_per_m is not None:
            return float(self.bending_constant_N_per_m)
        return XI_TEXTILE if self.belt_type == "textile" else XI_STEEL_CORD


class ChainTraction(BaseModel):
    """Chain as traction means (Eq. 18, 19)."""

    model_config = ConfigDict(extra="forbid")

    kind: Literal["chain"] = "chain"
    mass_per_length_kg_per_m: float = Field(..., ge=0.0, le=1000.0,
                                            description="chain mass per metre m'_Z [kg/m]")
    resistance_coefficient: float = Field(
        0.0035, ge=0.0, le=0.05,
        description="f of Eq. 19 [-]: about 0.0035 (small buckets, low height) to 0.01 (large)")


Traction = Annotated[Union[BeltTraction, ChainTraction], Field(discriminator="kind")]


class InlineCurve(BaseModel):
    """A curve given in the case file: points [[x, y], ...] and where they come from."""

    model_config = ConfigDict(extra="forbid")

    points: list[tuple[float, float]] = Field(..., min_length=2)
    source: str = Field("inline in the case file")


CurveInput = Union[str, InlineCurve]


class ScoopingInputs(BaseModel):
    """Scooping resistance inputs (Eq. 28, 29, 34). Curves: CSV path (relative to the case file) or
    inline points. The handbook curves are figures (Fig. 2-14, 2-15, 2-17), read them off yourself."""

    model_config = ConfigDict(extra="forbid")

    wss_curve: CurveInput | None = Field(
        None, description="W_SS(v) for Eq. 28 (Beumer-Wehmeier, Fig. 2-14); CSV columns "
                          + ",".join(WSS_COLUMNS))
    k_curve: CurveInput | None = Field(
        None, description="K(t_F) for Eq. 28 (Wehmeier, Fig. 2-15); CSV columns " + ",".join(K_COLUMNS))
    wss_curve_dilefeld: CurveInput | None = Field(
        None, description="W_SS(v) for Eq. 34 (Dilefeld, Fig. 2-17/2-18); default: wss_curve")
    reference_projection_m: float = Field(0.224, gt=0.0, le=2.0,
                                          description="e0 of Eq. 29 [m]: Beumer-Wehmeier's bucket projection")
    design_basis: Literal["auto", "eq28", "eq34", "simulated", "none"] = Field(
        "auto", description="which scooping resistance sizes belt and drive: auto = eq28 if K is "
                            "given, else eq34, else none")


class ScoopingWorkInputs(BaseModel):
    """Optional inputs of the scooping-work estimate, Eq. 25-27 (per bucket)."""

    model_config = ConfigDict(extra="forbid")

    moving_mass_kg: float | None = Field(
        None, gt=0.0, le=1e4, description="m1 of Eq. 25 [kg]: moving parts per bucket; "
                                          "default: bucket mass + traction mass of one pitch")
    resting_mass_factor: float = Field(1.5, gt=0.0, le=10.0,
                                       description="m2 = factor * m0 (Eq. 25: 1.5 after [3])")
    friction_work_J: float = Field(0.0, ge=0.0, le=1e6,
                                   description="integral of (F_R1 + F_R2) ds of Eq. 26 [J]")
    lift_conveyed_m: float | None = Field(None, ge=0.0, le=10.0,
                                          description="Delta h_21 of Eq. 26 [m]: lift of the conveyed mass m21")
    lift_displaced_m: float | None = Field(None, ge=0.0, le=10.0,
                                           description="Delta h_22 of Eq. 26 [m]: lift of the displaced mass m22")
    scooping_path_m: float | None = Field(None, gt=0.0, le=20.0,
                                          description="scooping path s' of Eq. 27 [m]")


class DesignInputs(BaseModel):
    """Inputs of the hand design that are not part of the machine description."""

    model_config = ConfigDict(extra="forbid")

    bulk_density_kg_per_m3: float = Field(675.0, gt=0.0, le=20000.0, description="bulk density rho [kg/m^3]")
    fill_grade: float = Field(0.79, gt=0.0, le=1.5,
                              description="bucket fill grade eta_F [-] (Eq. 35; > 1 when overfilled, at most 1.5)")
    traction: Traction = Field(default_factory=BeltTraction)
    take_up_force_per_spindle_N: float = Field(
        900.0, ge=0.0, le=1e7, description="F_Sp [N], take-up force per spindle (two spindles; "
                                            "900 N = the 1.8 kN 'high pretension' read as a total)")
    drive_efficiency: float = Field(0.85, gt=0.0, le=1.0, description="eta_ges of Eq. 31 [-] (assumed)")
    inclination_deg: float = Field(90.0, gt=0.0, le=90.0,
                                   description="delta of Eq. 22 [deg] against the horizontal; 90 = vertical")
    guide_friction_coefficient: float = Field(0.0, ge=0.0, le=2.0,
                                              description="mu of Eq. 22 [-] (inclined elevators)")
    gravity_m_per_s2: float = Field(9.81, gt=0.0, le=100.0, description="g [m/s^2]")
    scooping: ScoopingInputs = Field(default_factory=ScoopingInputs)
    scooping_work: ScoopingWorkInputs | None = Field(None, description="Eq. 25-27 inputs, optional")

    @model_validator(mode="after")
    def _check(self) -> "DesignInputs":
        if self.scooping.design_basis == "eq28" and (self.scooping.wss_curve is None
                                                     or self.scooping.k_curve is None):
            raise ValueError("scooping.design_basis = 'eq28' needs scooping.wss_curve and "
                             "scooping.k_curve")
        if self.scooping.design_basis == "eq34" and (self.scooping.wss_curve is None
                                                     and self.scooping.wss_curve_dilefeld is None):
            raise ValueError("scooping.design_basis = 'eq34' needs scooping.wss_curve_dilefeld "
                             "or scooping.wss_curve")
        return self


def resolve_curve(spec: CurveInput | None, kind: Literal["wss", "k"], base_dir: Path | None,
                  field_name: str) -> Curve | None:
    """Turn a curve input (CSV path relative to base_dir, or inline points) into a Curve."""
    if spec is None:
        return None
    name, cols = ("W_SS(v)", WSS_COLUMNS) if kind == "wss" else ("K(t_F)", K_COLUMNS)
    name = f"{field_name} {name}"
    if isinstance(spec, InlineCurve):
        return make_curve(name, cols, spec.points, source=spec.source)
    p = Path(spec)
    if not p.is_absolute() and base_dir is not None:
        p = base_dir / p
    return load_curve_csv(p, name, cols)
