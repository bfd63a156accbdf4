"""The contact sub-laws of physics/contact.py called on their own, without a Simulation, each against
its closed form (docs/reference_dissertation.md section 2): Hertz F = 4/3 Y* sqrt(R*) delta^1.5 (Eq. 110-111), Hooke
F = k_n delta, the Coulomb cap mu F_n (Eq. 113), the EPSD2 cap mu_r R* F_n (Eq. 125-126), SJKR
F = k_coh A with A = 2 pi delta (2 R*) (Eq. 123-124). Pair values come from the pair table of a
`MaterialTable` holding the PVC presets (PVC-steel friction 0.377 from the presets' pair values).
"""

import math

import numpy as np
import pytest

from dembody.engine.simulation import ContactSettings
from dembody.materials import MaterialTable, preset
from dembody.physics import contact as laws
from dembody.physics.timestep import hertz_contact_time, hertz_impact_overlap, hooke_contact_time

R_EFF = 1e-3      # m (two 2 mm spheres)
M_EFF = 2.3e-5    # kg
DELTA = 2e-5      # m
DT = 1e-6         # s
PVC, STEEL, COHESIVE = 0, 1, 2


def materials() -> MaterialTable:
    """PVC, steel and cohesive PVC with their preset names (so the preset pair values apply)."""
    table = MaterialTable()
    for name in ("pvc", "steel", "pvc_cohesive"):
        table.add(preset(name), name)
    return table


def pair_row(i: int = PVC, j: int = PVC, **hooke) -> np.ndarray:
    """The pair-table row of materials i and j."""
    return laws.pair_table(materials(), **hooke)[i, j]


def effective_young_pvc() -> float:
    """Y* [Pa] of two PVC spheres: 1 / (2 (1 - nu^2) / E)."""
    m = preset("pvc")
    return 1.0 / (2.0 * (1.0 - m.poisson_ratio ** 2) / m.youngs_modulus)


def hertz(row: np.ndarray, overlap: float = DELTA) -> tuple[float, float, float, float]:
    """(k_n, k_t, gamma_n, gamma_t) of the Hertz sub-law for a pair-table row."""
    return laws.hertz_stiffness_damping(row[laws.COL_YOUNG], row[laws.COL_SHEAR], row[laws.COL_GAMMA_N],
                                        row[laws.COL_GAMMA_T], R_EFF, M_EFF, overlap)


@pytest.mark.parametrize("overlap", [1e-6, 2e-5, 1e-4])
def test_hertz_normal_force_is_four_thirds_young_root_radius_overlap_to_three_halves(overlap):
    """Eq. 110-111 at rest: F = 4/3 Y* sqrt(R*) delta^1.5, with Y* of the PVC pair."""
    row = pair_row()
    assert row[laws.COL_YOUNG] == pytest.approx(effective_young_pvc(), rel=1e-14)
    k_n, k_t, gamma_n, _ = hertz(row, overlap)
    force = laws.normal_force(k_n, gamma_n, overlap, 0.0, False)
    assert force == pytest.approx(4.0 / 3.0 * effective_young_pvc() * math.sqrt(R_EFF) * overlap ** 1.5, rel=1e-12)
    assert k_t == pytest.approx(8.0 * row[laws.COL_SHEAR] * math.sqrt(R_EFF * overlap), rel=1e-14)


def test_hertz_damping_follows_eq_119_120():
    """gamma_n = -2 sqrt(5/6) beta sqrt(2 Y* sqrt(R* delta) m*), gamma_t likewise with k_t (beta < 0 for
    e = 0.2, so both are positive and the dashpot opposes the approach)."""
    row = pair_row()
    k_n, k_t, gamma_n, gamma_t = hertz(row)
    beta = laws.damping_beta(0.2)
    root = math.sqrt(R_EFF * DELTA)
    assert gamma_n == pytest.approx(-2 * math.sqrt(5 / 6) * beta * math.sqrt(2 * row[laws.COL_YOUNG] * root * M_EFF),
                                    rel=1e-12)
    assert gamma_t == pytest.approx(-2 * math.sqrt(5 / 6) * beta * math.sqrt(k_t * M_EFF), rel=1e-12)
    vn = -0.1  # approaching
    assert laws.normal_force(k_n, gamma_n, DELTA, vn, False) == pytest.approx(k_n * DELTA + gamma_n * 0.1, rel=1e-14)


def test_hooke_normal_force_is_stiffness_times_overlap():
    """Constant stiffness: F = k_n delta at rest; gamma = -2 beta sqrt(k m*)."""
    row = pair_row(hooke_normal_stiffness=2.0e4, hooke_tangential_stiffness=5.0e3)
    k_n, k_t, gamma_n, gamma_t = laws.normal_stiffness_damping(laws.NORMAL_HOOKE, row[None, None, :], 0, 0, R_EFF,
                                                               M_EFF, DELTA)
    assert (k_n, k_t) == (2.0e4, 5.0e3)
    assert laws.normal_force(k_n, gamma_n, DELTA, 0.0, False) == pytest.approx(2.0e4 * DELTA, rel=1e-14)
    beta = laws.damping_beta(0.2)
    assert gamma_n == pytest.approx(-2 * beta * math.sqrt(2.0e4 * M_EFF), rel=1e-14)
    assert gamma_t == pytest.approx(-2 * beta * math.sqrt(5.0e3 * M_EFF), rel=1e-14)


def test_normal_model_branch_picks_hertz():
    """normal_stiffness_damping(NORMAL_HERTZ) is the Hertz sub-law on the pair's table values."""
    table = laws.pair_table(materials())
    expected = hertz(table[PVC, STEEL])
    got = laws.normal_stiffness_damping(laws.NORMAL_HERTZ, table, PVC, STEEL, R_EFF, M_EFF, DELTA)
    assert got == expected


def test_limit_normal_force_clamps_a_pulling_dashpot_at_zero():
    """Receding fast, k_n delta - gamma_n v_n < 0: kept when unlimited, 0 with limit_normal_force."""
    k_n, _, gamma_n, _ = hertz(pair_row())
    vn = 10.0 * k_n * DELTA / gamma_n  # receding
    assert laws.normal_force(k_n, gamma_n, DELTA, vn, False) == pytest.approx(-9.0 * k_n * DELTA, rel=1e-12)
    assert laws.normal_force(k_n, gamma_n, DELTA, vn, True) == 0.0


@pytest.mark.parametrize("f_normal", [3e-3, -3e-3])
def test_pressing_force_of_both_conventions(f_normal):
    """max(F_n, 0) for 'dembody', |F_n| for 'liggghts'."""
    assert laws.pressing_force(f_normal, laws.FRICTION_DEMBODY) == max(f_normal, 0.0)
    assert laws.pressing_force(f_normal, laws.FRICTION_LIGGGHTS) == abs(f_normal)


@pytest.mark.parametrize("convention", [laws.FRICTION_DEMBODY, laws.FRICTION_LIGGGHTS])
def test_sliding_tangential_force_is_capped_at_mu_normal_force(convention):
    """A fresh contact sliding fast along x: |F_t| = mu F_n against the motion (Eq. 113), mu of the
    PVC-steel pair (0.377); the spring is rescaled to carry F_t alone."""
    row = pair_row(PVC, STEEL)
    assert row[laws.COL_FRICTION] == 0.377
    k_n, k_t, gamma_n, gamma_t = hertz(row)
    f_n = laws.normal_force(k_n, gamma_n, DELTA, 0.0, False)
    hist = np.zeros((1, laws.HISTORY_SLOTS))
    vt = 100.0 * 0.377 * f_n / (k_t * DT)
    ftx, fty, ftz = laws.tangential_force(hist, 0, 0.0, 0.0, 1.0, vt, 0.0, 0.0, k_t, gamma_t, row[laws.COL_FRICTION],
                                          f_n, DT, convention)
    assert ftx == pytest.approx(-0.377 * f_n, rel=1e-12)
    assert (fty, ftz) == (0.0, 0.0)
    assert -k_t * hist[0, 0] == pytest.approx(ftx, rel=1e-12)


def test_sticking_tangential_force_is_spring_plus_dashpot():
    """Below the cap: F_t = -k_t v_t dt - gamma_t v_t, the spring holding v_t dt."""
    row = pair_row()
    k_n, k_t, gamma_n, gamma_t = hertz(row)
    f_n = laws.normal_force(k_n, gamma_n, DELTA, 0.0, False)
    vt = 1e-3 * row[laws.COL_FRICTION] * f_n / (k_t * DT + gamma_t)
    hist = np.zeros((1, laws.HISTORY_SLOTS))
    ftx, _, _ = laws.tangential_force(hist, 0, 0.0, 0.0, 1.0, vt, 0.0, 0.0, k_t, gamma_t, row[laws.COL_FRICTION],
                                      f_n, DT, laws.FRICTION_DEMBODY)
    assert ftx == pytest.approx(-k_t * vt * DT - gamma_t * vt, rel=1e-12)
    assert hist[0, 0] == pytest.approx(vt * DT, rel=1e-14)


def test_coulomb_cap_scales_to_the_limit_only_when_longer():
    """coulomb_cap keeps a short vector and scales a long one to length f_max."""
    assert laws.coulomb_cap(0.3, 0.4, 0.0, 1.0) == (0.3, 0.4, 0.0, False)
    fx, fy, fz, sliding = laws.coulomb_cap(3.0, 4.0, 0.0, 1.0)
    assert sliding and (fx, fy, fz) == pytest.approx((0.6, 0.8, 0.0), rel=1e-15)


@pytest.mark.parametrize("convention", [laws.FRICTION_DEMBODY, laws.FRICTION_LIGGGHTS])
def test_epsd2_rolling_torque_is_capped_at_mu_r_radius_normal_force(convention):
    """Spinning fast about x on a contact along z: |M_r| = mu_r R* F_n (Eq. 125-126), against the spin."""
    row = pair_row()
    k_n, k_t, gamma_n, _ = hertz(row)
    f_n = laws.normal_force(k_n, gamma_n, DELTA, 0.0, False)
    f_press = laws.pressing_force(f_n, convention)
    mu_r = row[laws.COL_ROLLING]
    wx = 100.0 * mu_r * R_EFF * f_n / (R_EFF ** 2 * k_t * DT)
    hist = np.zeros((1, laws.HISTORY_SLOTS))
    mx, my, mz = laws.rolling_torque(laws.ROLLING_EPSD2, hist, 0, 0.0, 0.0, 1.0, wx, 0.0, 3.0, mu_r, R_EFF, f_press,
                                     k_t, 1e-12, 0.3, DT)
    assert mx == pytest.approx(-mu_r * R_EFF * f_n, rel=1e-12)
    assert (my, mz) == (0.0, 0.0)  # the spin along the normal is not resisted
    assert hist[0, 3] == mx


def test_epsd2_below_cap_is_rolling_spring_and_epsd_adds_viscous_part():
    """Below the cap: M_r = -k_r w dt with k_r = R*^2 k_t (Eq. 125-126); EPSD adds -2 eta_r sqrt(I_r k_r) w."""
    row = pair_row()
    k_n, k_t, gamma_n, _ = hertz(row)
    f_n = laws.normal_force(k_n, gamma_n, DELTA, 0.0, False)
    k_r = R_EFF ** 2 * k_t
    wx = 1e-3 * row[laws.COL_ROLLING] * R_EFF * f_n / (k_r * DT)
    inertia, eta = 2e-11, 0.3
    torques = {}
    for model in (laws.ROLLING_EPSD2, laws.ROLLING_EPSD):
        hist = np.zeros((1, laws.HISTORY_SLOTS))
        torques[model] = laws.rolling_torque(model, hist, 0, 0.0, 0.0, 1.0, wx, 0.0, 0.0, row[laws.COL_ROLLING], R_EFF,
                                             f_n, k_t, inertia, eta, DT)[0]
        assert hist[0, 3] == pytest.approx(-k_r * wx * DT, rel=1e-14)
    assert torques[laws.ROLLING_EPSD2] == pytest.approx(-k_r * wx * DT, rel=1e-14)
    assert torques[laws.ROLLING_EPSD] == pytest.approx(-k_r * wx * DT - eta * 2 * math.sqrt(inertia * k_r) * wx,
                                                       rel=1e-12)


def test_cdt_rolling_torque_is_mu_r_radius_normal_force_against_the_spin():
    """Type A: |M_r| = mu_r R* F_n whatever the spin rate, along -w_t."""
    mx, my, mz = laws.rolling_torque(laws.ROLLING_CDT, np.zeros((1, 6)), 0, 0.0, 0.0, 1.0, 0.0, 1e-3, 0.0, 0.4, R_EFF,
                                     2e-3, 1e3, 0.0, 0.3, DT)
    assert (mx, mz) == (0.0, 0.0)
    assert my == pytest.approx(-0.4 * R_EFF * 2e-3, rel=1e-14)


def test_sjkr_cohesion_force_is_energy_density_times_contact_area():
    """Eq. 123-124: F = k_coh A, A = 2 pi delta (2 R*), k_coh of the cohesive PVC preset (1.5e5 J/m^3);
    the composed law subtracts it from the normal force."""
    table = laws.pair_table(materials())
    k_coh = table[COHESIVE, COHESIVE, laws.COL_COHESION]
    assert k_coh == 1.5e5
    area = 2.0 * math.pi * DELTA * 2.0 * R_EFF
    assert laws.sjkr_force(k_coh, R_EFF, DELTA) == pytest.approx(k_coh * area, rel=1e-14)
    assert table[COHESIVE, PVC, laws.COL_COHESION] == 0.0  # the smaller of the two
    k_n, _, gamma_n, _ = hertz(table[COHESIVE, COHESIVE])
    model = laws.contact_model_bundle(rolling="none")
    out = laws.contact_response(0.0, 0.0, 1.0, DELTA, R_EFF, M_EFF, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                                table, COHESIVE, COHESIVE, np.zeros((1, 6)), 0, DT, model)
    assert out[2] == pytest.approx(k_n * DELTA - k_coh * area, rel=1e-12)
    assert out[:2] + out[3:] == (0.0, 0.0, 0.0, 0.0, 0.0)


def test_contact_model_bundle_layout_and_errors():
    """The bundle holds the codes at MODEL_*; ContactSettings gives the same bundle; bad names are named."""
    model = laws.contact_model_bundle("hooke", "epsd", True, "liggghts", 0.25)
    assert model[laws.MODEL_NORMAL] == laws.NORMAL_HOOKE
    assert model[laws.MODEL_ROLLING] == laws.ROLLING_EPSD
    assert model[laws.MODEL_LIMIT_NORMAL_FORCE] is True
    assert model[laws.MODEL_FRICTION] == laws.FRICTION_LIGGGHTS
    assert model[laws.MODEL_EPSD_DAMPING_RATIO] == 0.25
    assert laws.contact_model_of(ContactSettings()) == laws.contact_model_bundle()
    with pytest.raises(ValueError, match=r"contact.rolling = 'spring' is unknown; allowed: none, cdt, epsd, epsd2"):
        laws.contact_model_bundle(rolling="spring")
    with pytest.raises(ValueError, match=r"contact.epsd_damping_ratio = -1.0 is invalid"):
        laws.contact_model_bundle(epsd_damping_ratio=-1.0)


def test_normal_model_registry_gives_codes_and_contact_times():
    """NORMAL_MODELS is derived from NORMAL_MODEL_INFO; each entry's estimates are the time-step formulas."""
    assert laws.NORMAL_MODELS == {"hertz": laws.NORMAL_HERTZ, "hooke": laws.NORMAL_HOOKE}
    row = pair_row(hooke_normal_stiffness=2.0e4, hooke_tangential_stiffness=5.0e3)
    hertz_info = laws.normal_model_info(laws.NORMAL_HERTZ)
    hooke_info = laws.normal_model_info(laws.NORMAL_HOOKE)
    assert hertz_info.contact_time(row, M_EFF, R_EFF, 2.0) == hertz_contact_time(M_EFF, R_EFF, row[laws.COL_YOUNG], 2.0)
    assert hooke_info.contact_time(row, M_EFF, R_EFF, 2.0) == hooke_contact_time(M_EFF, 2.0e4)
    overlap = hertz_impact_overlap(M_EFF, R_EFF, row[laws.COL_YOUNG], 2.0)
    k_t, gamma_t = hertz_info.tangential_at_impact(row, M_EFF, R_EFF, 2.0)
    assert (k_t, gamma_t) == pytest.approx(hertz(row, overlap)[1::2], rel=1e-14)
    assert hooke_info.tangential_at_impact(row, M_EFF, R_EFF, 2.0) == pytest.approx(
        (5.0e3, -2 * row[laws.COL_BETA] * math.sqrt(5.0e3 * M_EFF)), rel=1e-14)
    with pytest.raises(ValueError, match=r"normal model code = 7 is unknown; allowed: 0 \(hertz\), 1 \(hooke\)"):
        laws.normal_model_info(7)
