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

import math
from typing import Literal

from dembody.elevator.design_inputs import DEFLECTION_FACTOR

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
