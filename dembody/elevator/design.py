"""Elevator design numbers by the standard hand methods (VDI 2324, Beumer-Wehmeier, Dilefeld).

Equation numbers are those of the dissertation (seed/000_dc6a111c26a869a0.txt, section 2.2.3):
Eq. 8-9 pole height and Froude number with the discharge classes of Table 2-2, Eq. 10 mass flow,
Eq. 11-22 strand resistances and the maximum belt force, Eq. 25-27 impact loss and scooping work,
Eq. 28 scooping resistance with W_SS(v) and K(t_F), Eq. 29 relative bucket sequence time,
Eq. 30-31 circumferential force and drive power, Eq. 32-33 Dilefeld's ratios, Eq. 34 Dilefeld's
scooping resistance. All functions take and return SI units (m, kg, s, N, W, J, rad).

Choices where the text is ambiguous are documented in docs/elevator_design.md; the main ones:
q_F in Eq. 28/34 is the mass per length m0/l_T [kg/m] (W_SS in J/kg), while Eq. 16-19 and 22 use
weights per length [N/m]; Eq. 20 "3 * 4 * F_Bi" is read as 4 F_Bi (textile) or 3 F_Bi (steel
cord); Eq. 21's tension term is the mean strand tension by default; Eq. 22's length is the
strand length h/sin(delta).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from dembody.elevator.curves import Curve
from dembody.elevator.description import ElevatorDescription
from dembody.elevator.design_inputs import (DEFLECTION_FACTOR, BeltTraction, ChainTraction,
                                            DesignInputs, resolve_curve)
from dembody.elevator.simulated import SimulatedScoopingWork
from dembody.studies.result import StudyResult

Discharge = Literal["gravity", "mixed", "centrifugal"]


# ---------------------------------------------------------------------------------------------
# Pure design functions
# ---------------------------------------------------------------------------------------------

def bucket_fill_mass(volume: float, bulk_density: float, fill_grade: float) -> float:
    """Bulk mass per bucket m0 = V_B rho eta_F [kg] (Eq. 16). volume [m^3], density [kg/m^3]."""
    return volume * bulk_density * fill_grade


def nominal_mass_flow(belt_speed: float, pitch: float, volume: float, bulk_density: float,
                      fill_grade: float) -> float:
    """Nominal mass flow m_dot = v_Z / l_T * V_B * rho * eta_F [kg/s] (Eq. 10)."""
    return belt_speed / pitch * volume * bulk_density * fill_grade


def drum_angular_velocity(belt_speed: float, pitch_radius: float) -> float:
    """omega = v_Z / r_T [rad/s] of the bucket line on a drum."""
    return belt_speed / pitch_radius


def pole_height(omega: float, g: float = 9.81) -> float:
    """Pole height h_p = g / omega^2 [m] (Eq. 8), measured from the drum axis."""
    return g / omega**2


def froude_squared(belt_speed: float, pitch_radius: float, g: float = 9.81) -> float:
    """Fr^2 = omega^2 r_T / g = v_Z^2 / (g r_T) [-] (Eq. 9)."""
    return belt_speed**2 / (g * pitch_radius)


def tip_radius_ratio(pitch_radius: float, projection: float) -> float:
    """Dilefeld's r_T / r_a = r_T / (r_T + e1) [-] (Eq. 32); r_a is the bucket-tip radius."""
    return pitch_radius / (pitch_radius + projection)


def pitch_angle(pitch: float, pitch_radius: float) -> float:
    """Dilefeld's theta = l_T / r_T [rad] (Eq. 33): angle between two buckets on the drum."""
    return pitch / pitch_radius


def discharge_from_froude(fr2: float, rT_over_ra: float) -> Discharge:
    """Discharge class by Table 2-2, Froude column: gravity Fr^2 < r_T/r_a, mixed
    r_T/r_a <= Fr^2 <= 1, centrifugal Fr^2 > 1."""
    if fr2 < rT_over_ra:
        return "gravity"
    if fr2 <= 1.0:
        return "mixed"
    return "centrifugal"


def discharge_from_pole_height(h_p: float, r_a: float, r_i: float) -> Discharge:
    """Discharge class by Table 2-2, pole-height column: gravity h_p > r_a, mixed
    r_a >= h_p >= r_i, centrifugal h_p < r_i (r_i = inner bucket edge = r_T)."""
    if h_p > r_a:
        return "gravity"
    if h_p >= r_i:
        return "mixed"
    return "centrifugal"


def relative_bucket_sequence_time(reference_projection: float, pitch: float, projection: float,
                                  belt_speed: float) -> float:
    """t_F = e0 l_T / (e1 v_Z) [s] (Eq. 29); e0 = 0.224 m for Beumer-Wehmeier's test elevator."""
    return reference_projection * pitch / (projection * belt_speed)


def weight_per_length_per_bucket(mass: float, pitch: float, g: float = 9.81) -> float:
    """q = m g / l_T [N/m]: weight per metre of a mass carried once per pitch (q_F, q_T, Eq. 16-17)."""
    return mass * g / pitch


def lifting_resistance_bulk(fill_mass: float, pitch: float, height: float, g: float = 9.81) -> float:
    """F_F = q_F h = m0 g h / l_T [N] (Eq. 16)."""
    return fill_mass * g * height / pitch


def lifting_resistance_buckets(bucket_mass: float, pitch: float, height: float,
                               g: float = 9.81) -> float:
    """F_T = q_T h = m_B g h / l_T [N] (Eq. 17)."""
    return bucket_mass * g * height / pitch


def lifting_resistance_traction(mass_per_length: float, height: float, g: float = 9.81) -> float:
    """F_Z = q_Z h = m'_Z g h [N] (Eq. 18)."""
    return mass_per_length * g * height


def chain_resistance(f: float, height: float, q_F: float, q_Z: float, q_T: float,
                     take_up_force: float) -> float:
    """F_Wf = f (h (q_F + 2 q_Z + 2 q_T) + 2 F_Sp) [N] (Eq. 19), chain elevators only.
    q in N/m, f about 0.0035 ... 0.01."""
    return f * (height * (q_F + 2.0 * q_Z + 2.0 * q_T) + 2.0 * take_up_force)


def bending_resistance(width: float, xi: float, tension: float, belt_thickness: float,
                       drum_diameter: float) -> float:
    """F_Bi = 0.12 B (xi + F/B) s_G / d_T [N] (Eq. 21); F is the tension term of Eq. 21 [N],
    B [m], xi [N/m] (1.2e4 textile, 2e4 steel cord)."""
    return 0.12 * width * (xi + tension / width) * belt_thickness / drum_diameter


def deflection_resistance(bending: float, belt_type: str) -> float:
    """F_WU = 4 F_Bi for textile belts, 3 F_Bi for steel-cord belts [N] (Eq. 20, printed as
    '3 * 4 * F_Bi' and explained in the text as 'four times ... three times')."""
    return DEFLECTION_FACTOR[belt_type] * bending


def guide_friction(mu: float, inclination: float, strand_length: float, q_F: float, q_T: float,
                   q_Z: float) -> float:
    """F_R = mu cos(delta) L (q_F + q_T + q_Z) [N] (Eq. 22); delta [rad] against the horizontal,
    L the inclined strand length (the text writes l_t); zero for a vertical elevator."""
    return mu * math.cos(inclination) * strand_length * (q_F + q_T + q_Z)


def return_strand_resistance(F_T: float, F_Z: float, F_Sp: float, F_WS: float) -> float:
    """F_W(Leer) = -(F_T + F_Z + F_Sp - 0.5 F_WS) [N] (Eq. 12); minus the return-strand tension at
    the head."""
    return -(F_T + F_Z + F_Sp - 0.5 * F_WS)


def loaded_strand_resistance(F_F: float, F_T: float, F_Z: float, F_Sp: float, F_WS: float) -> float:
    """F_W(Last) = F_F + F_T + F_Z + F_Sp + 0.5 F_WS [N] (Eq. 13); the mean loaded-strand tension
    at the head."""
    return F_F + F_T + F_Z + F_Sp + 0.5 * F_WS


def gradient_resistance_return(F_T: float, F_Z: float) -> float:
    """F_WSt(Leertrum) = -(F_T + F_Z) [N] (Eq. 14)."""
    return -(F_T + F_Z)


def gradient_resistance_loaded(F_F: float, F_T: float, F_Z: float) -> float:
    """F_WSt(Lasttrum) = F_F + F_T + F_Z [N] (Eq. 15)."""
    return F_F + F_T + F_Z


def max_belt_force(F_WSt: float, F_WS: float, F_Wf: float, F_WU: float, F_Sp: float,
                   F_R: float) -> float:
    """F1max = F_WSt + F_WS + F_Wf + F_WU + F_Sp + F_R [N] (Eq. 11), at the point where the loaded
    strand runs onto the drive drum. The full F_WS: scooping swings between 0 and 2 F_WS, half of
    it loads the loaded strand."""
    return F_WSt + F_WS + F_Wf + F_WU + F_Sp + F_R


def scooping_resistance_eq28(K: float, wss: float, fill_mass: float, pitch: float) -> float:
    """F_WS = K W_SS q_F [N] (Eq. 28) with q_F = m0 / l_T [kg/m] so that W_SS is in J/kg."""
    return K * wss * fill_mass / pitch


def scooping_resistance_eq34(wss: float, volume: float, fill_grade: float, bulk_density: float,
                             pitch: float) -> float:
    """F_WS = W_SS q_F = W_SS V_B eta_F rho / l_T [N] (Eq. 34, Dilefeld: K dropped)."""
    return wss * volume * fill_grade * bulk_density / pitch


def impact_loss(m1: float, m2: float, belt_speed: float) -> float:
    """Delta W_k = 1/2 m1 m2 v^2 / (m1 + m2) [J] (Eq. 25): inelastic impact of the moving parts m1
    on the resting bulk m2 (m2 = 1.5 m0 after [3])."""
    return 0.5 * m1 * m2 * belt_speed**2 / (m1 + m2)


def scooping_work_eq26(friction_work: float, m1: float, m2: float, belt_speed: float, m21: float,
                       lift21: float, m22: float, lift22: float, g: float = 9.81) -> dict[str, float]:
    """Scooping work of one bucket by Eq. 26 [J], term by term, as printed:
    W_S = int(F_R1 + F_R2) ds + 1/2 (m1 + m2) v^2 + m21 dh21 g + m22 dh22 g + Delta W_k."""
    terms = {
        "friction": friction_work,
        "acceleration": 0.5 * (m1 + m2) * belt_speed**2,
        "lift_conveyed": m21 * lift21 * g,
        "lift_displaced": m22 * lift22 * g,
        "impact": impact_loss(m1, m2, belt_speed),
    }
    terms["total"] = sum(terms.values())
    return terms


def scooping_work_eq27(peak_force: float, scooping_path: float) -> float:
    """W_S = 1/2 F_Smax s' [J] (Eq. 27): triangular resistance over the scooping path."""
    return 0.5 * peak_force * scooping_path


def peak_scooping_force_eq27(scooping_work: float, scooping_path: float) -> float:
    """F_Smax = 2 W_S / s' [N] (Eq. 27 solved for the peak)."""
    return 2.0 * scooping_work / scooping_path


def circumferential_force(F_F: float, F_Wf: float, F_WU: float, F_WS: float,
                          F_R: float = 0.0) -> float:
    """F_U = F_W(Leer) + F_W(Last) + F_Wf + F_WU = F_F + F_Wf + F_WU + F_WS [N] (Eq. 30).
    F_R (Eq. 22, inclined elevators only) is added here too; it is zero for a vertical elevator."""
    return F_F + F_Wf + F_WU + F_WS + F_R


def drive_power(F_U: float, belt_speed: float, efficiency: float) -> float:
    """P = F_U v / eta_ges [W] (Eq. 31)."""
    return F_U * belt_speed / efficiency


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
        from dembody import __version__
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


# ---------------------------------------------------------------------------------------------
# The design calculation
# ---------------------------------------------------------------------------------------------

def _q(key, name, symbol, value, unit, equation="", note="") -> Quantity:
    return Quantity(key, name, symbol, value, unit, equation, note)


def _input_note(model, field_name: str, default_note: str = "default") -> str:
    return "given" if field_name in model.model_fields_set else default_note


def design_elevator(description: ElevatorDescription | None = None,
                    inputs: DesignInputs | None = None,
                    simulated_wss: SimulatedScoopingWork | None = None,
                    base_dir: str | Path | None = None, title: str = "") -> DesignResult:
    """Hand design of a vertical bucket elevator by VDI 2324 / Beumer-Wehmeier / Dilefeld.

    description: the machine (default: the dissertation's test elevator);
    inputs: design inputs (default: PVC granulate, fill grade 0.79, textile belt);
    simulated_wss: a simulated specific scooping work, put into Eq. 34 and reported beside the
    handbook values; base_dir: where relative curve paths in `inputs` are resolved.
    """
    d = description if description is not None else ElevatorDescription()
    p = inputs if inputs is not None else DesignInputs()
    base = Path(base_dir) if base_dir is not None else None
    g = p.gravity_m_per_s2
    notes: list[str] = []

    h = d.axis_distance_m
    l_T = d.bucket_pitch_m
    v = d.belt_speed
    b = d.bucket
    V_B, e1 = b.volume_m3, b.projection_m
    r_head, r_tail = d.head_pitch_radius_m, d.tail_pitch_radius_m
    m_B = d.bucket_mass
    tr = p.traction
    rho, eta_F = p.bulk_density_kg_per_m3, p.fill_grade
    F_Sp = p.take_up_force_per_spindle_N

    # --- inputs table ---------------------------------------------------------------------
    bucket_note = b.table_row() or ("given" if b.designation is None else "given dimensions")
    inp = [
        _q("axis_distance", "axis distance = lift height", "h", h, "m", "", _input_note(d, "axis_distance_m")),
        _q("head_drum_diameter", "head (drive) drum diameter", "d_T", d.head_drum_diameter_m, "m", "",
           _input_note(d, "head_drum_diameter_m")),
        _q("tail_drum_diameter", "tail (boot) drum diameter", "d_T,tail", d.tail_drum_diameter_m, "m", "",
           _input_note(d, "tail_drum_diameter_m")),
        _q("belt_thickness", "belt thickness", "s_G", d.belt_thickness_m, "m", "", _input_note(d, "belt_thickness_m")),
        _q("pitch_radius", "drum radius + belt thickness (head)", "r_T", r_head, "m", "", "derived"),
        _q("bucket_pitch", "bucket pitch", "l_T", l_T, "m", "", _input_note(d, "bucket_pitch_m")),
        _q("bucket_count", "number of buckets", "n_B", d.resolved_bucket_count, "-", "",
           "given" if d.bucket_count is not None else
           f"belt length {d.belt_length_m:.4g} m / l_T"),
        _q("bucket", "bucket (b x e1 - series)", "", b.designation or "explicit", "mm", "", bucket_note),
        _q("bucket_width", "bucket width", "b", b.width_m, "m", "", bucket_note),
        _q("bucket_projection", "bucket projection", "e1", e1, "m", "", bucket_note),
        _q("bucket_volume", "bucket volume", "V_B", V_B, "m^3", "", bucket_note),
        _q("bucket_mass", "bucket mass", "m_B", m_B, "kg", "",
           f"estimate: parametric bucket sheet, {b.wall_thickness_m * 1e3:g} mm, {b.material_density_kg_per_m3:g} kg/m^3"
           if d.bucket_mass_is_estimate else "given"),
        _q("belt_speed", "belt speed", "v_Z", v, "m/s", "",
           "given" if d.belt_speed_m_per_s is not None
           else ("from drum rpm: v = 2 pi N/60 r_T" if d.drum_speed_rpm is not None else "default")),
        _q("drum_speed", "head drum speed", "N", d.drum_speed, "1/min", "",
           "given" if d.drum_speed_rpm is not None else "v_Z / r_T"),
        _q("bulk_density", "bulk density", "rho", rho, "kg/m^3", "", _input_note(p, "bulk_density_kg_per_m3")),
        _q("fill_grade", "bucket fill grade", "eta_F", eta_F, "-", "Eq. 35", _input_note(p, "fill_grade")),
        _q("traction", "traction means", "", tr.kind if tr.kind == "chain" else f"belt, {tr.belt_type}", "",
           "", _input_note(p, "traction")),
    ]
    if isinstance(tr, BeltTraction):
        inp += [_q("belt_width", "belt width", "B", tr.width_m, "m", "Eq. 21", _input_note(tr, "width_m", "assumed")),
                _q("belt_bending_constant", "bending constant", "xi", tr.xi, "N/m", "Eq. 21",
                   _input_note(tr, "bending_constant_N_per_m", tr.belt_type))]
    else:
        inp += [_q("chain_coefficient", "chain resistance coefficient", "f", tr.resistance_coefficient, "-",
                   "Eq. 19", _input_note(tr, "resistance_coefficient"))]
    inp += [
        _q("traction_mass_per_length", "traction mass per metre", "m'_Z", tr.mass_per_length_kg_per_m, "kg/m",
           "Eq. 18", _input_note(tr, "mass_per_length_kg_per_m", "assumed")),
        _q("take_up_force", "take-up force per spindle", "F_Sp", F_Sp, "N", "Eq. 11-13",
           _input_note(p, "take_up_force_per_spindle_N", "assumed")),
        _q("drive_efficiency", "drive efficiency", "eta_ges", p.drive_efficiency, "-", "Eq. 31",
           _input_note(p, "drive_efficiency", "assumed")),
        _q("gravity", "gravitational acceleration", "g", g, "m/s^2", "", _input_note(p, "gravity_m_per_s2")),
    ]
    if p.inclination_deg != 90.0 or p.guide_friction_coefficient != 0.0:
        inp += [_q("inclination", "inclination against horizontal", "delta", p.inclination_deg, "deg", "Eq. 22"),
                _q("guide_friction", "guide friction coefficient", "mu", p.guide_friction_coefficient, "-", "Eq. 22")]
    inp.append(_q("reference_projection", "Beumer-Wehmeier bucket projection", "e0",
                  p.scooping.reference_projection_m, "m", "Eq. 29",
                  _input_note(p.scooping, "reference_projection_m", "text: 0.224 m")))

    # --- common results -------------------------------------------------------------------
    m0 = bucket_fill_mass(V_B, rho, eta_F)
    m_dot = nominal_mass_flow(v, l_T, V_B, rho, eta_F)
    omega = drum_angular_velocity(v, r_head)
    h_p = pole_height(omega, g)
    fr2 = froude_squared(v, r_head, g)
    r_a_head = r_head + e1
    ratio_head = tip_radius_ratio(r_head, e1)
    cls_fr = discharge_from_froude(fr2, ratio_head)
    cls_hp = discharge_from_pole_height(h_p, r_a_head, r_head)
    if cls_fr != cls_hp:  # cannot happen with r_i = r_T; guard the two columns of Table 2-2
        notes.append(f"Table 2-2: Froude column gives {cls_fr}, pole-height column {cls_hp}")
    ratio_tail = tip_radius_ratio(r_tail, e1)
    theta_tail = pitch_angle(l_T, r_tail)
    t_F = relative_bucket_sequence_time(p.scooping.reference_projection_m, l_T, e1, v)
    q_F = weight_per_length_per_bucket(m0, l_T, g)
    q_T = weight_per_length_per_bucket(m_B, l_T, g)
    q_Z = tr.mass_per_length_kg_per_m * g
    F_F = lifting_resistance_bulk(m0, l_T, h, g)
    F_T = lifting_resistance_buckets(m_B, l_T, h, g)
    F_Z = lifting_resistance_traction(tr.mass_per_length_kg_per_m, h, g)
    F_WSt_load = gradient_resistance_loaded(F_F, F_T, F_Z)
    F_WSt_ret = gradient_resistance_return(F_T, F_Z)
    delta = math.radians(p.inclination_deg)
    strand_length = h / math.sin(delta)
    F_R = guide_friction(p.guide_friction_coefficient, delta, strand_length, q_F, q_T, q_Z)
    F_Wf = (chain_resistance(tr.resistance_coefficient, h, q_F, q_Z, q_T, F_Sp)
            if isinstance(tr, ChainTraction) else 0.0)

    ref = ElevatorDescription()  # Dilefeld's (= this dissertation's) test elevator, for Eq. 34
    ratio_ref = tip_radius_ratio(ref.tail_pitch_radius_m, ref.bucket.projection_m)
    theta_ref = pitch_angle(ref.bucket_pitch_m, ref.tail_pitch_radius_m)

    res = [
        _q("fill_mass", "bulk mass per bucket", "m0", m0, "kg", "Eq. 16", "V_B rho eta_F"),
        _q("mass_flow", "nominal mass flow", "m_dot", m_dot, "kg/s", "Eq. 10"),
        _q("mass_flow_t_per_h", "nominal mass flow", "m_dot", m_dot * 3.6, "t/h", "Eq. 10"),
        _q("angular_velocity", "head drum angular velocity", "omega", omega, "rad/s", "", "v_Z / r_T"),
        _q("pole_height", "pole height", "h_p", h_p, "m", "Eq. 8"),
        _q("froude_squared", "Froude number squared", "Fr^2", fr2, "-", "Eq. 9"),
        _q("tip_radius_head", "bucket-tip radius at the head", "r_a", r_a_head, "m", "Eq. 32", "r_T + e1"),
        _q("discharge", "discharge class", "", cls_fr, "", "Table 2-2",
           f"Fr^2 vs r_T/r_a = {ratio_head:.3f} and 1; h_p vs r_a, r_i = r_T"),
        _q("rT_over_ra", "Dilefeld ratio r_T/r_a (tail drum)", "r_T/r_a", ratio_tail, "-", "Eq. 32",
           f"test elevator {ratio_ref:.3f}"),
        _q("theta", "Dilefeld angle between buckets (tail drum)", "theta", theta_tail, "rad", "Eq. 33",
           f"test elevator {theta_ref:.3f}"),
        _q("sequence_time", "relative bucket sequence time", "t_F", t_F, "s", "Eq. 29"),
        _q("q_F", "bulk weight per metre", "q_F", q_F, "N/m", "Eq. 16", "m0 g / l_T"),
        _q("q_T", "bucket weight per metre", "q_T", q_T, "N/m", "Eq. 17", "m_B g / l_T"),
        _q("q_Z", "traction weight per metre", "q_Z", q_Z, "N/m", "Eq. 18", "m'_Z g"),
        _q("F_F", "lifting resistance, bulk", "F_F", F_F, "N", "Eq. 16"),
        _q("F_T", "lifting resistance, buckets", "F_T", F_T, "N", "Eq. 17"),
        _q("F_Z", "lifting resistance, traction", "F_Z", F_Z, "N", "Eq. 18"),
        _q("F_WSt_loaded", "gradient resistance, loaded strand", "F_WSt(Last)", F_WSt_load, "N", "Eq. 15"),
        _q("F_WSt_return", "gradient resistance, return strand", "F_WSt(Leer)", F_WSt_ret, "N", "Eq. 14"),
        _q("F_Wf", "chain articulation and sprocket friction", "F_Wf", F_Wf, "N", "Eq. 19",
           "chain only" if isinstance(tr, BeltTraction) else ""),
        _q("F_R", "guide friction (inclined)", "F_R", F_R, "N", "Eq. 22",
           "vertical: cos(90 deg) = 0" if p.inclination_deg == 90.0 else f"L = h/sin(delta) = {strand_length:.4g} m"),
    ]
    dev_ratio = ratio_tail / ratio_ref - 1.0
    dev_theta = theta_tail / theta_ref - 1.0
    if abs(dev_ratio) > 0.05 or abs(dev_theta) > 0.05:
        notes.append(f"Eq. 34 transfers W_SS from Dilefeld's test elevator (r_T/r_a = {ratio_ref:.3f}, "
                     f"theta = {theta_ref:.3f} rad); this elevator differs by {dev_ratio:+.1%} and "
                     f"{dev_theta:+.1%}: Dilefeld requires 'approximately equal' ratios.")

    # --- scooping variants ----------------------------------------------------------------
    curves: dict = {}
    wss_curve: Curve | None = resolve_curve(p.scooping.wss_curve, "wss", base, "scooping.wss_curve")
    k_curve: Curve | None = resolve_curve(p.scooping.k_curve, "k", base, "scooping.k_curve")
    wss_dil: Curve | None = resolve_curve(p.scooping.wss_curve_dilefeld, "wss", base,
                                          "scooping.wss_curve_dilefeld")
    for name, c in (("wss_curve", wss_curve), ("k_curve", k_curve), ("wss_curve_dilefeld", wss_dil)):
        if c is not None:
            curves[name] = c.to_dict()
    if curves:
        notes.append("Handbook curves are user-given CSV read off figures (W_SS: Fig. 2-14/2-17, "
                     "K: Fig. 2-15); dembody ships none. Check the sources listed below.")

    specs: list[tuple[str, str, str, float, float, str]] = []  # name, label, source, W_SS, K, eq
    if wss_curve is not None and k_curve is not None:
        specs.append(("eq28", "Eq. 28 (W_SS, K)", f"W_SS: {wss_curve.source}; K: {k_curve.source}",
                      wss_curve(v), k_curve(t_F), "Eq. 28"))
    elif wss_curve is not None and k_curve is None:
        notes.append("Eq. 28 not computed: scooping.k_curve (K over t_F, Fig. 2-15) not given.")
    elif k_curve is not None:
        notes.append("Eq. 28 not computed: scooping.wss_curve (W_SS over v, Fig. 2-14) not given.")
    c34 = wss_dil if wss_dil is not None else wss_curve
    if c34 is not None:
        specs.append(("eq34", "Eq. 34 (handbook W_SS)", c34.source, c34(v), 1.0, "Eq. 34"))
    if simulated_wss is not None:
        s = simulated_wss
        specs.append(("simulated", "Eq. 34 (simulated W_SS)", s.source, s.specific_scooping_work_J_per_kg,
                      1.0, "Eq. 34"))
        if abs(s.belt_speed_m_per_s - v) > 0.005 * v:
            notes.append(f"The simulated W_SS was obtained at {s.belt_speed_m_per_s:g} m/s, the design "
                         f"speed is {v:g} m/s: W_SS depends strongly on speed.")
    sw = p.scooping_work
    eq26 = None
    if sw is not None:
        m1 = sw.moving_mass_kg if sw.moving_mass_kg is not None else m_B + tr.mass_per_length_kg_per_m * l_T
        m2 = sw.resting_mass_factor * m0
        dWk = impact_loss(m1, m2, v)
        res += [_q("m1", "moving mass per bucket", "m1", m1, "kg", "Eq. 25",
                   "given" if sw.moving_mass_kg is not None else "m_B + m'_Z l_T"),
                _q("m2", "resting bulk mass per bucket", "m2", m2, "kg", "Eq. 25",
                   f"{sw.resting_mass_factor:g} m0"),
                _q("impact_loss", "impact loss per bucket", "dW_k", dWk, "J", "Eq. 25")]
        if sw.lift_conveyed_m is not None and sw.lift_displaced_m is not None:
            m21, m22 = m0, max(m2 - m0, 0.0)
            eq26 = scooping_work_eq26(sw.friction_work_J, m1, m2, v, m21, sw.lift_conveyed_m, m22,
                                      sw.lift_displaced_m, g)
            res += [_q("W_S_eq26_friction", "scooping work: friction", "int F_R ds", eq26["friction"], "J", "Eq. 26"),
                    _q("W_S_eq26_acceleration", "scooping work: acceleration", "(m1+m2) v^2/2",
                       eq26["acceleration"], "J", "Eq. 26", "as printed, incl. m1"),
                    _q("W_S_eq26_lift", "scooping work: lifting m21, m22", "m2i dh2i g",
                       eq26["lift_conveyed"] + eq26["lift_displaced"], "J", "Eq. 26",
                       f"m21 = m0, m22 = m2 - m0; dh = {sw.lift_conveyed_m:g}, {sw.lift_displaced_m:g} m"),
                    _q("W_S_eq26", "scooping work per bucket", "W_S", eq26["total"], "J", "Eq. 26")]
            specs.append(("eq26", "Eq. 26 -> Eq. 34", "Eq. 26 estimate", eq26["total"] / m0, 1.0, "Eq. 26/34"))
        else:
            notes.append("Eq. 26 not computed: scooping_work.lift_conveyed_m and lift_displaced_m needed.")
    if not specs:
        specs.append(("none", "no scooping", "no W_SS given", 0.0, 1.0, ""))
        notes.append("Scooping resistance not computed (no W_SS curve and no simulated W_SS): "
                     "F_WS = 0, so belt force and drive power are LOWER BOUNDS.")

    variants = []
    for name, label, source, wss, K, eq in specs:
        variants.append(_variant(name, label, source, wss, K, eq, d, p, m0, v, h, l_T, F_F, F_T, F_Z,
                                 F_Sp, F_Wf, F_R, F_WSt_load, q_F, q_T, q_Z, sw))

    basis = p.scooping.design_basis
    names = [x.name for x in variants]
    if basis == "auto":
        basis = next((n for n in ("eq28", "eq34", "simulated", "eq26", "none") if n in names))
    elif basis not in names:
        raise ValueError(f"scooping.design_basis = {basis!r} but that variant was not computed "
                         f"(computed: {names})")
    prim = next(x for x in variants if x.name == basis)
    if prim.value("F_Sp_minus_F_WS") < 0:
        notes.append(f"With peak scooping (2 F_WS) the return strand at the boot would go slack "
                     f"(F_Sp - F_WS = {prim.value('F_Sp_minus_F_WS'):.4g} N < 0): raise the take-up force.")
    if d.bucket_mass_is_estimate:
        bg = b.geometry()
        notes.append(f"Bucket mass not given: estimated {m_B:.3g} kg (sheet of the parametric bucket "
                     f"b x e1 x h = {bg.width_m:g} x {bg.projection_m:g} x {bg.height_m:.4g} m, docs/bucket.md, "
                     f"{b.wall_thickness_m * 1e3:g} mm, {b.material_density_kg_per_m3:g} kg/m^3). "
                     "It enters F_T and F1max, not F_U.")

    return DesignResult(inputs=inp, results=res, variants=variants, design_basis=basis, notes=notes,
                        curves=curves,
                        simulated=(simulated_wss.model_dump(exclude_none=True)
                                   if simulated_wss is not None else None),
                        belt_speed=v, axis_distance=h, title=title)


def _variant(name, label, source, wss, K, eq, d, p, m0, v, h, l_T, F_F, F_T, F_Z, F_Sp, F_Wf,
             F_R, F_WSt_load, q_F, q_T, q_Z, sw) -> ScoopingVariant:
    """Scooping resistance of one W_SS source and everything downstream of it (Eq. 11-13, 20-21,
    27, 30, 31)."""
    tr = p.traction
    if name == "eq28":
        F_WS = scooping_resistance_eq28(K, wss, m0, l_T)
    else:
        F_WS = scooping_resistance_eq34(wss, d.bucket.volume_m3, p.fill_grade,
                                        p.bulk_density_kg_per_m3, l_T)
    F_leer = return_strand_resistance(F_T, F_Z, F_Sp, F_WS)
    F_last = loaded_strand_resistance(F_F, F_T, F_Z, F_Sp, F_WS)
    if isinstance(tr, BeltTraction):
        tension = (0.5 * (abs(F_leer) + F_last) if tr.bending_tension == "mean"
                   else 0.5 * (F_leer + F_last))
        d_min = min(d.head_drum_diameter_m, d.tail_drum_diameter_m)
        F_Bi = bending_resistance(tr.width_m, tr.xi, tension, d.belt_thickness_m, d_min)
        F_WU = deflection_resistance(F_Bi, tr.belt_type)
    else:
        tension, F_Bi, F_WU = 0.0, 0.0, 0.0
    F1 = max_belt_force(F_WSt_load, F_WS, F_Wf, F_WU, F_Sp, F_R)
    F_U = circumferential_force(F_F, F_Wf, F_WU, F_WS, F_R)
    P = drive_power(F_U, v, p.drive_efficiency)
    qs = [_q("W_SS", "specific scooping work", "W_SS", wss, "J/kg", "input", source)]
    if name == "eq28":
        qs.append(_q("K", "reduction factor at t_F", "K", K, "-", "Fig. 2-15 (CSV)"))
    qs += [
        _q("F_WS", "scooping resistance", "F_WS", F_WS, "N", eq),
        _q("scooping_work_per_bucket", "scooping work per bucket", "W_S", wss * m0, "J", "W_SS m0"),
    ]
    if sw is not None and sw.scooping_path_m is not None:
        qs.append(_q("F_Smax", "peak scooping force on one bucket", "F_Smax",
                     peak_scooping_force_eq27(wss * m0, sw.scooping_path_m), "N", "Eq. 27",
                     f"s' = {sw.scooping_path_m:g} m"))
    qs += [
        _q("F_W_return", "return-strand resistance", "F_W(Leer)", F_leer, "N", "Eq. 12"),
        _q("F_W_loaded", "loaded-strand resistance", "F_W(Last)", F_last, "N", "Eq. 13"),
    ]
    if isinstance(tr, BeltTraction):
        qs += [_q("bending_tension", "tension term of Eq. 21", "F", tension, "N", "Eq. 21", tr.bending_tension),
               _q("F_Bi", "belt bending resistance", "F_Bi", F_Bi, "N", "Eq. 21"),
               _q("F_WU", "belt deflection resistance", "F_WU", F_WU, "N", "Eq. 20",
                  f"{DEFLECTION_FACTOR[tr.belt_type]:g} F_Bi ({tr.belt_type})")]
    qs += [
        _q("F1max", "maximum belt force (onto drive drum)", "F1max", F1, "N", "Eq. 11"),
        _q("F_Sp_minus_F_WS", "min. return-strand tension at boot", "F_Sp - F_WS", F_Sp - F_WS, "N",
           "Eq. 12", "peak scooping 2 F_WS"),
        _q("F_U", "circumferential force at drive drum", "F_U", F_U, "N", "Eq. 30"),
        _q("P", "required drive power", "P", P, "W", "Eq. 31"),
        _q("P_lift", "power: lifting the bulk", "F_F v", F_F * v, "W", "Eq. 16, 31"),
        _q("P_scoop", "power: scooping", "F_WS v", F_WS * v, "W", "Eq. 28/34, 31"),
        _q("P_traction_losses", "power: belt/chain/guide losses", "(F_Wf+F_WU+F_R) v",
           (F_Wf + F_WU + F_R) * v, "W", "Eq. 19-22, 31"),
        _q("P_drive_losses", "power: drive losses", "P (1 - eta_ges)", P - F_U * v, "W", "Eq. 31"),
    ]
    # strand tensions along the height z (0 at the tail axis, h at the head axis) for the plot:
    # at the boot the free tail drum splits scooping into +F_WS/2 (loaded) and -F_WS/2 (return)
    profile = {
        "loaded_boot_mean": F_Sp + 0.5 * F_WS, "loaded_boot_peak": F_Sp + F_WS,
        "loaded_slope": q_F + q_T + q_Z + (F_Wf + F_R) / h,
        "return_boot_mean": F_Sp - 0.5 * F_WS, "return_boot_peak": F_Sp - F_WS,
        "return_slope": q_T + q_Z, "F1max": F1, "F_WU": F_WU, "F_Sp": F_Sp,
    }
    short = {"eq28": "Eq. 28", "eq34": "Eq. 34 handbook", "simulated": "Eq. 34 simulated",
             "eq26": "Eq. 26 -> 34", "none": "no scooping"}[name]
    return ScoopingVariant(name=name, label=label, source=source, short=short, quantities=qs,
                           profile=profile)
