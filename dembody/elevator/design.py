"""Elevator design by the standard hand methods (VDI 2324, Beumer-Wehmeier, Dilefeld): `design_elevator`.

The equations are in `dembody.elevator.equations`, the result types in `dembody.elevator.result`.

The equation numbers (dissertation section 2.2.3; summary in docs/reference_dissertation.md section
9) and the readings chosen where the text is ambiguous are listed in the docstring of
`dembody.elevator.equations` (details in docs/elevator_design.md). SI units throughout.
"""

from __future__ import annotations

import math
from pathlib import Path

from dembody.elevator.curves import Curve
from dembody.elevator.description import ElevatorDescription
from dembody.elevator.design_inputs import DEFLECTION_FACTOR, BeltTraction, ChainTraction, DesignInputs, resolve_curve
from dembody.elevator.equations import (
    bending_resistance,
    bucket_fill_mass,
    chain_resistance,
    circumferential_force,
    deflection_resistance,
    discharge_from_froude,
    discharge_from_pole_height,
    drive_power,
    drum_angular_velocity,
    froude_squared,
    gradient_resistance_loaded,
    gradient_resistance_return,
    guide_friction,
    impact_loss,
    lifting_resistance_buckets,
    lifting_resistance_bulk,
    lifting_resistance_traction,
    loaded_strand_resistance,
    max_belt_force,
    nominal_mass_flow,
    peak_scooping_force_eq27,
    pitch_angle,
    pole_height,
    relative_bucket_sequence_time,
    return_strand_resistance,
    scooping_resistance_eq28,
    scooping_resistance_eq34,
    scooping_work_eq26,
    tip_radius_ratio,
    weight_per_length_per_bucket,
)
from dembody.elevator.result import DesignResult, Quantity, ScoopingVariant
from dembody.elevator.simulated import SimulatedScoopingWork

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
