"""Design equations (Eq. 8-34) against hand-computed values and printed tables.

Hand values are worked out in the docstrings; most use g = 10 m/s^2 and round numbers so that the
arithmetic can be checked on paper. The test elevator (chapter 5.1): h = 5.5 m, l_T = 0.138 m,
d_T = 0.4 m, r_T = 0.205 m, buckets 125 x 106 - C (Table 2-6: e1 = 0.106 m, V_b = 0.56 dm^3).
"""

import math

import pytest

from dembody.elevator import design as D
from dembody.elevator import equations as E
from dembody.elevator.buckets import printed_test_elevator_tables
from dembody.elevator.description import ElevatorDescription
from dembody.elevator.design_inputs import BeltTraction, ChainTraction, DesignInputs
from dembody.elevator.simulated import SimulatedScoopingWork

G = 9.81
R_T = 0.205
L_T = 0.138
V_B = 0.56e-3
RHO_PVC = 675.0


# --- Eq. 10: mass flow -----------------------------------------------------------------------

def test_mass_flow_eq10_reproduces_table_5_2_at_4_22():
    """Eq. 10 / Table 5-2: a fill that puts 0.3 kg into the 0.56 dm^3 bucket (eta_F = 0.3/(0.56e-3
    * 675) = 0.79365) gives m_dot = 4.22/0.138 * 0.3 = 9.1739 kg/s; printed 9.15 kg/s ("about 0.3 kg
    per bucket"), tolerance 0.5 %."""
    eta = 0.3 / (V_B * RHO_PVC)
    m_dot = E.nominal_mass_flow(4.22, L_T, V_B, RHO_PVC, eta)
    assert m_dot == pytest.approx(4.22 / 0.138 * 0.3, rel=1e-12)
    assert m_dot == pytest.approx(9.1739, abs=1e-4)
    assert m_dot == pytest.approx(9.15, rel=5e-3)


def test_mass_flow_eq10_all_rows_of_table_5_2():
    """Eq. 10 / Table 5-2: with m0 = 0.3 kg every printed (v, m_dot) pair is met within 0.5 %
    (1.15, 2.59, 4.6, 9.15 kg/s at 0.53, 1.19, 2.12, 4.22 m/s)."""
    eta = 0.3 / (V_B * RHO_PVC)
    rows = printed_test_elevator_tables()["table_5_2"]["rows"]
    assert len(rows) == 4
    for _, m_print, v, _, _ in rows:
        assert E.nominal_mass_flow(float(v), L_T, V_B, RHO_PVC, eta) == pytest.approx(
            float(m_print), rel=5e-3)


def test_fill_mass_eq16():
    """Eq. 16: m0 = V_B rho eta_F = 0.56e-3 * 675 * 0.79 = 0.298620 kg."""
    assert E.bucket_fill_mass(V_B, RHO_PVC, 0.79) == pytest.approx(0.29862, rel=1e-9)


# --- Eq. 8-9, Table 2-2: pole height, Froude number, discharge class --------------------------

def test_froude_eq9_test_elevator_4_22():
    """Eq. 9: Fr^2 = v^2/(g r_T) = 4.22^2 / (9.81 * 0.205) = 17.8084 / 2.01105 = 8.8553."""
    assert E.froude_squared(4.22, R_T, G) == pytest.approx(8.8553, rel=1e-4)


def test_pole_height_eq8_and_both_forms_of_eq9_agree():
    """Eq. 8-9: omega = 4.22/0.205 = 20.585 rad/s, h_p = g/omega^2 = 0.023150 m, and
    Fr^2 = omega^2 r_T / g = r_T / h_p equals v^2/(g r_T)."""
    w = E.drum_angular_velocity(4.22, R_T)
    h_p = E.pole_height(w, G)
    assert w == pytest.approx(20.5854, rel=1e-4)
    assert h_p == pytest.approx(0.023150, rel=1e-4)
    assert R_T / h_p == pytest.approx(E.froude_squared(4.22, R_T, G), rel=1e-12)


def test_discharge_class_table_5_1_all_rows():
    """Table 2-2 applied to Table 5-1: with r_T = 0.205 m and r_T/r_a = 0.205/0.311 = 0.659 the
    printed class (gravity/mixed/centrifugal) of all 8 speed series is reproduced."""
    ratio = E.tip_radius_ratio(R_T, 0.106)
    rows = printed_test_elevator_tables()["table_5_1"]["rows"]
    assert len(rows) == 8
    for _, _, v, _, cls in rows:
        assert E.discharge_from_froude(E.froude_squared(float(v), R_T, G), ratio) == cls


def test_discharge_pole_height_column_agrees_with_froude_column():
    """Table 2-2: the pole-height column (h_p vs r_a and r_i = r_T) and the Froude column
    (Fr^2 vs r_T/r_a and 1) give the same class over a sweep of speeds 0.1 ... 6 m/s."""
    e1 = 0.106
    ratio, r_a = E.tip_radius_ratio(R_T, e1), R_T + e1
    for i in range(1, 120):
        v = 0.05 * i
        h_p = E.pole_height(E.drum_angular_velocity(v, R_T), G)
        assert E.discharge_from_pole_height(h_p, r_a, R_T) == E.discharge_from_froude(
            E.froude_squared(v, R_T, G), ratio)


def test_discharge_class_boundaries():
    """Table 2-2 limits: Fr^2 < r_T/r_a gravity, r_T/r_a <= Fr^2 <= 1 mixed, Fr^2 > 1 centrifugal."""
    assert E.discharge_from_froude(0.5, 0.6) == "gravity"
    assert E.discharge_from_froude(0.6, 0.6) == "mixed"
    assert E.discharge_from_froude(1.0, 0.6) == "mixed"
    assert E.discharge_from_froude(1.0001, 0.6) == "centrifugal"


# --- Eq. 29, 32, 33 -----------------------------------------------------------------------------

def test_dilefeld_ratios_eq32_eq33_test_elevator():
    """Eq. 32-33 for the test elevator: r_T/r_a = 0.205/(0.205 + 0.106) = 0.659164,
    theta = 0.138/0.205 = 0.673171 rad."""
    assert E.tip_radius_ratio(R_T, 0.106) == pytest.approx(0.659164, rel=1e-6)
    assert E.pitch_angle(L_T, R_T) == pytest.approx(0.673171, rel=1e-6)


def test_relative_bucket_sequence_time_eq29():
    """Eq. 29: t_F = e0 l_T / (e1 v) = 0.224 * 0.138 / (0.106 * 4.22) = 0.030912/0.44732 = 0.069105 s."""
    assert E.relative_bucket_sequence_time(0.224, L_T, 0.106, 4.22) == pytest.approx(0.069105, rel=1e-5)


# --- Eq. 11-22: strand resistances and belt force (g = 10, round numbers) -----------------------

def test_lifting_resistances_eq16_to_18():
    """Eq. 16-18 with h = 10 m, l_T = 0.5 m, m0 = 2 kg, m_B = 1 kg, m'_Z = 2 kg/m, g = 10:
    F_F = 2*10*10/0.5 = 400 N, F_T = 1*10*10/0.5 = 200 N, F_Z = 2*10*10 = 200 N."""
    assert E.lifting_resistance_bulk(2.0, 0.5, 10.0, 10.0) == pytest.approx(400.0)
    assert E.lifting_resistance_buckets(1.0, 0.5, 10.0, 10.0) == pytest.approx(200.0)
    assert E.lifting_resistance_traction(2.0, 10.0, 10.0) == pytest.approx(200.0)


def test_strand_resistances_eq12_13_and_circumferential_force_eq30():
    """Eq. 12, 13, 30: F_T = F_Z = 200, F_F = 400, F_Sp = 1000, F_WS = 100 N:
    F_W(Leer) = -(200 + 200 + 1000 - 50) = -1350 N, F_W(Last) = 400+200+200+1000+50 = 1850 N;
    their sum 500 N = F_F + F_WS = F_U of Eq. 30 (no chain/deflection losses)."""
    leer = E.return_strand_resistance(200.0, 200.0, 1000.0, 100.0)
    last = E.loaded_strand_resistance(400.0, 200.0, 200.0, 1000.0, 100.0)
    assert leer == pytest.approx(-1350.0)
    assert last == pytest.approx(1850.0)
    assert leer + last == pytest.approx(E.circumferential_force(400.0, 0.0, 0.0, 100.0))
    assert E.circumferential_force(400.0, 0.0, 0.0, 100.0) == pytest.approx(500.0)


def test_gradient_resistances_eq14_15_and_max_belt_force_eq11():
    """Eq. 14, 15, 11: F_WSt(Leer) = -(200+200) = -400 N, F_WSt(Last) = 400+200+200 = 800 N;
    F1max = 800 + 100 + 32 + 73 + 1000 + 5 = 2010 N."""
    assert E.gradient_resistance_return(200.0, 200.0) == pytest.approx(-400.0)
    assert E.gradient_resistance_loaded(400.0, 200.0, 200.0) == pytest.approx(800.0)
    assert E.max_belt_force(800.0, 100.0, 32.0, 73.0, 1000.0, 5.0) == pytest.approx(2010.0)


def test_chain_resistance_eq19():
    """Eq. 19: f = 0.01, h = 10, q_F = 40, q_Z = 20, q_T = 20 N/m, F_Sp = 1000 N:
    0.01 * (10 * (40 + 40 + 40) + 2000) = 0.01 * 3200 = 32 N."""
    assert E.chain_resistance(0.01, 10.0, 40.0, 20.0, 20.0, 1000.0) == pytest.approx(32.0)


def test_belt_bending_eq21_and_deflection_eq20():
    """Eq. 21: B = 0.5 m, xi = 1.2e4 N/m, F = 1600 N, s_G = 0.01 m, d_T = 0.5 m:
    F_Bi = 0.12 * 0.5 * (12000 + 3200) * 0.02 = 18.24 N; Eq. 20: F_WU = 4 * 18.24 = 72.96 N (textile);
    steel cord xi = 2e4: F_Bi = 0.06 * 23200 * 0.02 = 27.84 N, F_WU = 3 * 27.84 = 83.52 N."""
    f_bi = E.bending_resistance(0.5, 1.2e4, 1600.0, 0.01, 0.5)
    assert f_bi == pytest.approx(18.24)
    assert E.deflection_resistance(f_bi, "textile") == pytest.approx(72.96)
    f_sc = E.bending_resistance(0.5, 2.0e4, 1600.0, 0.01, 0.5)
    assert f_sc == pytest.approx(27.84)
    assert E.deflection_resistance(f_sc, "steel_cord") == pytest.approx(83.52)


def test_guide_friction_eq22():
    """Eq. 22: mu = 0.3, delta = 60 deg, L = 10 m, q_F + q_T + q_Z = 100 N/m:
    F_R = 0.3 * 0.5 * 10 * 100 = 150 N; vertical (delta = 90 deg): 0 N."""
    assert E.guide_friction(0.3, math.radians(60.0), 10.0, 40.0, 40.0, 20.0) == pytest.approx(150.0)
    assert E.guide_friction(0.3, math.radians(90.0), 10.0, 40.0, 40.0, 20.0) == pytest.approx(0.0, abs=1e-12)


# --- Eq. 25-28, 34: scooping ------------------------------------------------------------------

def test_impact_loss_eq25():
    """Eq. 25: m1 = 1 kg, m2 = 3 kg, v = 2 m/s: 0.5 * 1 * 3 * 4 / 4 = 1.5 J."""
    assert E.impact_loss(1.0, 3.0, 2.0) == pytest.approx(1.5)


def test_scooping_work_eq26_terms():
    """Eq. 26 as printed: friction 5 J + 0.5 (1 + 3) 2^2 = 8 J + 2 * 0.5 * 10 = 10 J
    + 1 * 0.2 * 10 = 2 J + impact 1.5 J = 26.5 J (g = 10)."""
    t = E.scooping_work_eq26(5.0, 1.0, 3.0, 2.0, 2.0, 0.5, 1.0, 0.2, g=10.0)
    assert t["acceleration"] == pytest.approx(8.0)
    assert t["lift_conveyed"] == pytest.approx(10.0)
    assert t["lift_displaced"] == pytest.approx(2.0)
    assert t["impact"] == pytest.approx(1.5)
    assert t["total"] == pytest.approx(26.5)


def test_scooping_work_eq27_triangle():
    """Eq. 27: W_S = 0.5 * F_Smax * s' = 0.5 * 20 N * 0.5 m = 5 J, and back: F_Smax = 2 * 5 / 0.5 = 20 N."""
    assert E.scooping_work_eq27(20.0, 0.5) == pytest.approx(5.0)
    assert E.peak_scooping_force_eq27(5.0, 0.5) == pytest.approx(20.0)


def test_scooping_resistance_eq28_and_eq34():
    """Eq. 28: K = 0.8, W_SS = 50 J/kg, q_F = m0/l_T = 2/0.5 = 4 kg/m: F_WS = 160 N.
    Eq. 34: W_SS V_B eta_F rho / l_T = 50 * 0.004 * 0.5 * 1000 / 0.5 = 200 N (= Eq. 28 with K = 1)."""
    assert E.scooping_resistance_eq28(0.8, 50.0, 2.0, 0.5) == pytest.approx(160.0)
    assert E.scooping_resistance_eq34(50.0, 0.004, 0.5, 1000.0, 0.5) == pytest.approx(200.0)
    assert E.scooping_resistance_eq28(1.0, 50.0, 2.0, 0.5) == pytest.approx(200.0)


def test_eq34_scooping_power_equals_wss_times_mass_flow():
    """Eq. 10 and 34: F_WS v = W_SS m_dot (the specific work per kg times the kg per second), for
    the test elevator with W_SS = 63.16 J/kg (Table 5-3): 63.16 * 9.1317 = 576.76 W."""
    f_ws = E.scooping_resistance_eq34(63.16, V_B, 0.79, RHO_PVC, L_T)
    m_dot = E.nominal_mass_flow(4.22, L_T, V_B, RHO_PVC, 0.79)
    assert f_ws * 4.22 == pytest.approx(63.16 * m_dot, rel=1e-12)
    assert f_ws * 4.22 == pytest.approx(576.76, rel=1e-4)


def test_drive_power_eq31():
    """Eq. 31: P = F_U v / eta = 500 N * 2 m/s / 0.8 = 1250 W."""
    assert E.drive_power(500.0, 2.0, 0.8) == pytest.approx(1250.0)


# --- design_elevator end to end (hand-computed, g = 10) ------------------------------------------

def _round_elevator(**kw):
    """h = 10 m, l_T = 0.5 m, d_T = 0.5 m, s_G = 0.01 m (r_T = 0.26 m), bucket b 0.4 x e1 0.2 m,
    V_B = 4 dm^3, m_B = 1 kg, v = 2 m/s."""
    return ElevatorDescription(axis_distance_m=10.0, head_drum_diameter_m=0.5, tail_drum_diameter_m=0.5,
                               belt_thickness_m=0.01, bucket_pitch_m=0.5,
                               bucket={"designation": None, "width_m": 0.4, "projection_m": 0.2,
                                       "volume_m3": 0.004},
                               bucket_mass_kg=1.0, belt_speed_m_per_s=2.0, **kw)


def _round_inputs(traction=None, **kw):
    """rho = 1000, eta_F = 0.5 (m0 = 2 kg), m'_Z = 2 kg/m, F_Sp = 1000 N, eta = 0.8, g = 10,
    W_SS = 50 J/kg flat, K = 0.8 flat."""
    return DesignInputs(
        bulk_density_kg_per_m3=1000.0, fill_grade=0.5,
        traction=traction or BeltTraction(width_m=0.5, mass_per_length_kg_per_m=2.0),
        take_up_force_per_spindle_N=1000.0, drive_efficiency=0.8, gravity_m_per_s2=10.0,
        scooping={"wss_curve": {"points": [[0.0, 50.0], [4.0, 50.0]], "source": "test"},
                  "k_curve": {"points": [[0.0, 0.8], [1.0, 0.8]], "source": "test"}}, **kw)


def test_design_elevator_belt_end_to_end():
    """Whole chain, Eq. 10-31, hand-computed: m_dot = 2/0.5 * 2 = 8 kg/s; Fr^2 = 4/(10 * 0.26) =
    1.53846; F_WS(Eq. 28) = 0.8 * 50 * 2 / 0.5 = 160 N; F_W(Leer) = -(200+200+1000-80) = -1320 N;
    F_W(Last) = 400+200+200+1000+80 = 1880 N; mean tension 1600 N -> F_Bi = 18.24 N,
    F_WU = 72.96 N; F1max = 800 + 160 + 72.96 + 1000 = 2032.96 N; F_U = 400 + 72.96 + 160 =
    632.96 N; P = 632.96 * 2 / 0.8 = 1582.4 W. Eq. 34 (K dropped): F_WS = 200 N."""
    r = D.design_elevator(_round_elevator(), _round_inputs())
    assert r.value("mass_flow") == pytest.approx(8.0)
    assert r.value("froude_squared") == pytest.approx(1.538462, rel=1e-6)
    assert r.value("discharge") == "centrifugal"
    assert r.design_basis == "eq28"
    v = r.variant("eq28")
    assert v.value("K") == pytest.approx(0.8)
    assert v.value("F_WS") == pytest.approx(160.0)
    assert v.value("F_W_return") == pytest.approx(-1320.0)
    assert v.value("F_W_loaded") == pytest.approx(1880.0)
    assert v.value("F_Bi") == pytest.approx(18.24)
    assert v.value("F_WU") == pytest.approx(72.96)
    assert v.value("F1max") == pytest.approx(2032.96)
    assert v.value("F_U") == pytest.approx(632.96)
    assert v.value("P") == pytest.approx(1582.4)
    assert r.variant("eq34").value("F_WS") == pytest.approx(200.0)


def test_power_split_adds_up_to_drive_power():
    """Eq. 30-31: lifting + scooping + traction losses + drive losses = P for every variant
    (round elevator: 800 + 320 + 145.92 + 316.48 = 1582.4 W for Eq. 28)."""
    r = D.design_elevator(_round_elevator(), _round_inputs())
    for v in r.variants:
        parts = sum(v.value(k) for k in ("P_lift", "P_scoop", "P_traction_losses", "P_drive_losses"))
        assert parts == pytest.approx(v.value("P"), rel=1e-12)
    v = r.variant("eq28")
    assert v.value("P_lift") == pytest.approx(800.0)
    assert v.value("P_drive_losses") == pytest.approx(316.48)


def test_design_elevator_chain_end_to_end():
    """Chain variant: F_Wf by Eq. 19 = 32 N (q_F = 40, q_T = 20, q_Z = 20 N/m, F_Sp = 1000 N,
    f = 0.01), no belt deflection; F_U = 400 + 32 + 160 = 592 N (Eq. 30), F1max = 800 + 160 + 32 +
    1000 = 1992 N (Eq. 11)."""
    r = D.design_elevator(_round_elevator(), _round_inputs(
        traction=ChainTraction(mass_per_length_kg_per_m=2.0, resistance_coefficient=0.01)))
    assert r.value("F_Wf") == pytest.approx(32.0)
    v = r.variant("eq28")
    assert not v.has("F_WU")
    assert v.value("F_U") == pytest.approx(592.0)
    assert v.value("F1max") == pytest.approx(1992.0)


def test_tension_profile_reaches_f1max_at_the_head():
    """Eq. 11-13 consistency of the plotted strand tensions: loaded strand at the head with the
    peak scooping share plus F_WU equals F1max; return strand at the head equals -F_W(Leer)."""
    r = D.design_elevator(_round_elevator(), _round_inputs())
    v = r.variant("eq28")
    p = v.profile
    h = 10.0
    assert p["loaded_boot_peak"] + p["loaded_slope"] * h + p["F_WU"] == pytest.approx(v.value("F1max"))
    assert p["return_boot_mean"] + p["return_slope"] * h == pytest.approx(-v.value("F_W_return"))
    assert p["loaded_boot_mean"] + p["loaded_slope"] * h == pytest.approx(v.value("F_W_loaded"))


def test_simulated_wss_goes_into_eq34_side_by_side():
    """Eq. 34 with a simulated W_SS (Table 5-3, loaded strand, cohesionless: 63.16 J/kg) for the
    default test elevator (eta_F 0.79): F_WS = 63.16 * 0.29862 / 0.138 = 136.67 N, beside the
    handbook variants."""
    sim = SimulatedScoopingWork(specific_scooping_work_J_per_kg=63.16, belt_speed_m_per_s=4.22)
    inputs = DesignInputs(scooping={"wss_curve": {"points": [[0.0, 40.0], [5.0, 40.0]]}})
    r = D.design_elevator(ElevatorDescription(), inputs, simulated_wss=sim)
    assert [v.name for v in r.variants] == ["eq34", "simulated"]
    assert r.variant("simulated").value("F_WS") == pytest.approx(136.67, rel=1e-4)
    assert r.variant("eq34").value("F_WS") == pytest.approx(40.0 * 0.29862 / 0.138, rel=1e-9)
    assert r.design_basis == "eq34"
    text = r.to_text()
    assert "Eq. 34 (simulated W_SS)" in text and "Eq. 34 (handbook W_SS)" in text


def test_eq26_variant_and_eq27_peak_force():
    """Eq. 25-27 through design_elevator (round elevator, m1 = 1 kg given, m2 = 1.5 m0 = 3 kg,
    v = 2 m/s, dh21 = 0.5 m, dh22 = 0.2 m, friction 5 J, g = 10): W_S = 5 + 8 + 2*0.5*10 +
    1*0.2*10 + 1.5 = 26.5 J (m21 = m0 = 2 kg, m22 = m2 - m0 = 1 kg); W_SS = 26.5/2 = 13.25 J/kg;
    F_Smax = 2 W_S / s' = 2 * 26.5 / 0.5 = 106 N."""
    inp = _round_inputs(scooping_work={"moving_mass_kg": 1.0, "friction_work_J": 5.0,
                                       "lift_conveyed_m": 0.5, "lift_displaced_m": 0.2,
                                       "scooping_path_m": 0.5})
    r = D.design_elevator(_round_elevator(), inp)
    assert r.value("impact_loss") == pytest.approx(1.5)
    assert r.value("W_S_eq26") == pytest.approx(26.5)
    v = r.variant("eq26")
    assert v.value("W_SS") == pytest.approx(13.25)
    assert v.value("F_Smax") == pytest.approx(106.0)
    assert v.value("F_WS") == pytest.approx(26.5 / 0.5)


def test_no_scooping_curve_gives_lower_bound_with_note():
    """Without any W_SS the design still runs with F_WS = 0 and says that P is a lower bound:
    F_U = F_F + F_WU (Eq. 30)."""
    r = D.design_elevator()
    assert r.design_basis == "none"
    v = r.primary
    assert v.value("F_WS") == 0.0
    assert v.value("F_U") == pytest.approx(r.value("F_F") + v.value("F_WU"))
    assert any("LOWER BOUNDS" in n for n in r.notes)


def test_bucket_count_from_belt_length_test_elevator():
    """Test elevator: bucket line length 2 * 5.5 + 2 pi 0.205 = 12.2881 m; / 0.138 m = 89.04 ->
    89 buckets, as in the text."""
    d = ElevatorDescription()
    assert d.belt_length_m == pytest.approx(11.0 + 2.0 * math.pi * 0.205, rel=1e-12)
    assert d.resolved_bucket_count == 89


def test_rpm_input_converts_with_pitch_radius():
    """v = 2 pi N / 60 * r_T: 191 1/min on r_T = 0.205 m gives 4.1003 m/s."""
    d = ElevatorDescription(drum_speed_rpm=191.0)
    assert d.belt_speed == pytest.approx(2.0 * math.pi * 191.0 / 60.0 * 0.205, rel=1e-12)
    assert d.belt_speed == pytest.approx(4.1003, rel=1e-4)
