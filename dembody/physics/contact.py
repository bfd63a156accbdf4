"""Contact laws (docs/reference_dissertation.md section 2, Eq. 109-126), written once for particle-particle,
particle-wall and particle-triangle contacts.

`contact_response` is a Numba function of one contact: the caller gives the unit normal n (pointing
from the partner to particle i), the overlap, the effective radius and mass, the relative velocity of
i against the partner at the contact point and the relative angular velocity; it returns the force on
i and the rolling-resistance torque on i, and updates the contact's history row in place
(tangential spring displacement [m] and elastic rolling torque [N m]). It composes the sub-laws, each
an inlined Numba function that can be called (and tested) on its own:

- normal: `hertz_stiffness_damping` / `hooke_stiffness_damping` (chosen by `normal_stiffness_damping`),
  `normal_force` (spring + dashpot, optional clamp at zero), `pressing_force` (what the limits see);
- tangential: `tangential_force` (history spring + dashpot), `coulomb_cap` (the limit; the spring is
  rescaled when sliding);
- rolling: `rolling_torque` (`cdt_torque`, `epsd_torque` for EPSD and EPSD2);
- cohesion: `sjkr_force`.

Model selection is by small integer codes fixed per simulation (the branch is uniform over a whole
step, so it costs nothing measurable), handed to the kernels as one tuple (`contact_model_bundle`); all
material data come from one row of the pair table built by `pair_table`. What the rest of the engine
needs to know of a normal model (name, code, contact-time estimates for the time-step check) is in
`NORMAL_MODEL_INFO`: a new normal model touches this module (its code, its branch in
`normal_stiffness_damping`, its entry there) and the case schema's list of names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from numba import njit

from dembody.physics.timestep import hertz_contact_time, hertz_impact_overlap, hooke_contact_time

# Normal models.
NORMAL_HERTZ = 0  # Hertz-Mindlin, Eq. 110-122
NORMAL_HOOKE = 1  # linear spring-dashpot with constant stiffness (MFiX-DEM DEM-01...06, LIGGGHTS hooke)
# NORMAL_MODELS (name -> code) is derived from NORMAL_MODEL_INFO below.

# Rolling-resistance models (section 3.2.3.2).
ROLLING_NONE = 0
ROLLING_CDT = 1    # type A, constant directional torque
ROLLING_EPSD = 2   # type C, elastic-plastic spring-dashpot with a viscous part
ROLLING_EPSD2 = 3  # type C without the viscous part, Eq. 125-126
ROLLING_MODELS = {"none": ROLLING_NONE, "cdt": ROLLING_CDT, "epsd": ROLLING_EPSD, "epsd2": ROLLING_EPSD2}

# How the Coulomb and rolling limits are applied.
FRICTION_DEMBODY = 0   # |spring + damping| <= mu max(F_n, 0); |M_r| <= mu_r R* max(F_n, 0)
FRICTION_LIGGGHTS = 1  # LIGGGHTS 3.8: the spring alone against mu |F_n| (a tensile damped F_n too), damping
                       # added only while sticking; |M_r| <= mu_r R* |F_n|; at walls rolling sees the
                       # particle's spin alone
FRICTION_CONVENTIONS = {"dembody": FRICTION_DEMBODY, "liggghts": FRICTION_LIGGGHTS}

# Columns of the pair table.
COL_YOUNG = 0        # Y* [Pa]
COL_SHEAR = 1        # G* [Pa]
COL_BETA = 2         # beta = ln e / sqrt(ln^2 e + pi^2) (<= 0), Eq. 121
COL_FRICTION = 3     # mu
COL_ROLLING = 4      # mu_r
COL_COHESION = 5     # k_coh [J/m^3]
COL_KN_HOOKE = 6     # k_n [N/m] (Hooke)
COL_KT_HOOKE = 7     # k_t [N/m] (Hooke)
COL_RESTITUTION = 8  # e (kept for reports)
COL_GAMMA_N = 9      # -2 sqrt(5/6) beta sqrt(2 Y*): Hertz gamma_n = this x sqrt(m* sqrt(R* delta)) (Eq. 119)
COL_GAMMA_T = 10     # -2 sqrt(5/6) beta sqrt(8 G*): Hertz gamma_t = this x sqrt(m* sqrt(R* delta)) (Eq. 120)
PAIR_COLUMNS = 11

HISTORY_SLOTS = 6  # tangential spring displacement (3), elastic rolling torque (3)

# The contact-model bundle: one tuple of the model codes, built once by `contact_model_bundle` and passed
# to every kernel as one argument (a plain tuple of scalars: Numba types each field, so reading one costs
# what a scalar argument costs, and the dispatcher takes it as fast as scalars, unlike a named tuple).
# Layout:
MODEL_NORMAL = 0              # int: NORMAL_HERTZ | NORMAL_HOOKE
MODEL_ROLLING = 1             # int: ROLLING_NONE | ROLLING_CDT | ROLLING_EPSD | ROLLING_EPSD2
MODEL_LIMIT_NORMAL_FORCE = 2  # bool: clamp the damped normal force at zero
MODEL_FRICTION = 3            # int: FRICTION_DEMBODY | FRICTION_LIGGGHTS
MODEL_EPSD_DAMPING_RATIO = 4  # float: eta_r of the EPSD viscous part [-]
CONTACT_MODEL_FIELDS = ("normal", "rolling", "limit_normal_force", "friction_convention", "epsd_damping_ratio")

SQRT_5_6 = math.sqrt(5.0 / 6.0)


def damping_beta(restitution: float) -> float:
    """beta = ln e / sqrt(ln^2 e + pi^2) (Eq. 121); 0 for e = 1."""
    if restitution >= 1.0:
        return 0.0
    ln_e = math.log(restitution)
    return ln_e / math.sqrt(ln_e * ln_e + math.pi * math.pi)


def pair_table(materials, hooke_normal_stiffness: float = 0.0, hooke_tangential_stiffness: float = 0.0):
    """Pair table [n_materials, n_materials, PAIR_COLUMNS] of a `MaterialTable` for the kernels.

    hooke_*_stiffness [N/m] are used by the Hooke normal model only.
    """
    n = len(materials.materials)
    table = np.zeros((n, n, PAIR_COLUMNS))
    for i in range(n):
        for j in range(n):
            p = materials.pair(i, j)
            table[i, j, COL_YOUNG] = p.effective_young
            table[i, j, COL_SHEAR] = p.effective_shear
            table[i, j, COL_BETA] = damping_beta(p.restitution)
            table[i, j, COL_FRICTION] = p.friction
            table[i, j, COL_ROLLING] = p.rolling_friction
            table[i, j, COL_COHESION] = p.cohesion_energy_density
            table[i, j, COL_KN_HOOKE] = hooke_normal_stiffness
            table[i, j, COL_KT_HOOKE] = hooke_tangential_stiffness
            table[i, j, COL_RESTITUTION] = p.restitution
            # Eq. 119-120 with s_n = 2 Y* sqrt(R* delta), k_t = 8 G* sqrt(R* delta): one square root
            # per contact, sqrt(m* sqrt(R* delta)), instead of two.
            beta = table[i, j, COL_BETA]
            table[i, j, COL_GAMMA_N] = -2.0 * SQRT_5_6 * beta * math.sqrt(2.0 * p.effective_young)
            table[i, j, COL_GAMMA_T] = -2.0 * SQRT_5_6 * beta * math.sqrt(8.0 * p.effective_shear)
    return table


# ------------------------------------------------------------------------------ normal-model registry
def _hertz_contact_time(row, m_eff: float, r_eff: float, impact_speed: float) -> float:
    return hertz_contact_time(m_eff, r_eff, row[COL_YOUNG], impact_speed)


def _hooke_contact_time(row, m_eff: float, r_eff: float, impact_speed: float) -> float:
    return hooke_contact_time(m_eff, row[COL_KN_HOOKE])


def _hertz_tangential_at_impact(row, m_eff: float, r_eff: float, impact_speed: float) -> tuple[float, float]:
    # The stiffest a Hertz contact gets: at the overlap of an elastic impact at impact_speed.
    root = math.sqrt(r_eff * hertz_impact_overlap(m_eff, r_eff, row[COL_YOUNG], impact_speed))
    return 8.0 * row[COL_SHEAR] * root, row[COL_GAMMA_T] * math.sqrt(m_eff * root)


def _hooke_tangential_at_impact(row, m_eff: float, r_eff: float, impact_speed: float) -> tuple[float, float]:
    k_t = row[COL_KT_HOOKE]
    return k_t, -2.0 * row[COL_BETA] * math.sqrt(k_t * m_eff)


@dataclass(frozen=True)
class NormalModelInfo:
    """What the engine outside the kernels knows of one normal model.

    name: the case-file name; code: the kernel code (branch of `normal_stiffness_damping`);
    contact_time(row, m*, R*, v) [s]: duration of a contact of the pair table row `row` with effective
    mass m* [kg] and radius R* [m] at impact speed v [m/s] (the time-step check);
    tangential_at_impact(row, m*, R*, v): (k_t [N/m], gamma_t [N s/m]) of that contact at its stiffest
    (`timestep.sticking_mode_critical_step`)."""

    name: str
    code: int
    contact_time: Callable[..., float]
    tangential_at_impact: Callable[..., tuple[float, float]]


# The one place that lists the normal models (a new one adds its entry here and its branch in
# `normal_stiffness_damping`).
NORMAL_MODEL_INFO = {
    "hertz": NormalModelInfo("hertz", NORMAL_HERTZ, _hertz_contact_time, _hertz_tangential_at_impact),
    "hooke": NormalModelInfo("hooke", NORMAL_HOOKE, _hooke_contact_time, _hooke_tangential_at_impact),
}
NORMAL_MODELS = {name: info.code for name, info in NORMAL_MODEL_INFO.items()}  # name -> kernel code


def normal_model_info(code: int) -> NormalModelInfo:
    """The registry entry of the normal model with kernel code `code`."""
    for info in NORMAL_MODEL_INFO.values():
        if info.code == code:
            return info
    raise ValueError(f"normal model code = {code!r} is unknown; allowed: "
                     f"{', '.join(f'{i.code} ({i.name})' for i in NORMAL_MODEL_INFO.values())}")


def contact_model_bundle(normal: str = "hertz", rolling: str = "epsd2", limit_normal_force: bool = False,
                         friction_convention: str = "dembody", epsd_damping_ratio: float = 0.3) -> tuple:
    """The contact-model bundle the kernels take: (normal code, rolling code, limit_normal_force,
    friction code, epsd_damping_ratio [-]), indexed by MODEL_NORMAL ... MODEL_EPSD_DAMPING_RATIO.

    normal: a name of NORMAL_MODELS; rolling: of ROLLING_MODELS; friction_convention: of
    FRICTION_CONVENTIONS. The types are fixed (int, int, bool, int, float) so that every bundle
    selects the same compiled kernel. Raises ValueError naming the field, the value and what is allowed."""
    for field, value, allowed in (("normal", normal, NORMAL_MODELS), ("rolling", rolling, ROLLING_MODELS),
                                  ("friction_convention", friction_convention, FRICTION_CONVENTIONS)):
        if value not in allowed:
            raise ValueError(f"contact.{field} = {value!r} is unknown; allowed: {', '.join(allowed)}")
    if not (epsd_damping_ratio >= 0.0 and math.isfinite(epsd_damping_ratio)):
        raise ValueError(f"contact.epsd_damping_ratio = {epsd_damping_ratio!r} is invalid; allowed: a finite "
                         "value >= 0")
    return (int(NORMAL_MODELS[normal]), int(ROLLING_MODELS[rolling]), bool(limit_normal_force),
            int(FRICTION_CONVENTIONS[friction_convention]), float(epsd_damping_ratio))


def contact_model_of(settings) -> tuple:
    """`contact_model_bundle` of a settings object with the fields CONTACT_MODEL_FIELDS
    (`engine.simulation.ContactSettings`, the case file's contact section)."""
    return contact_model_bundle(*(getattr(settings, name) for name in CONTACT_MODEL_FIELDS))


# ---------------------------------------------------------------------------------------------- sub-laws
# Each is inlined into its caller (inline="always"): the composed law compiles to the same operations in
# the same order as one function, so splitting it changes no result bit.

@njit(cache=True, inline="always")
def sjkr_force(cohesion_energy_density, r_eff, overlap):
    """SJKR attraction [N]: k_coh A with A = 2 pi delta (2 R*) (Eq. 123-124); k_coh [J/m^3], R*, delta [m]."""
    return cohesion_energy_density * 2.0 * math.pi * overlap * 2.0 * r_eff


@njit(cache=True, inline="always", error_model="numpy")
def hertz_stiffness_damping(young_eff, shear_eff, gamma_n_factor, gamma_t_factor, r_eff, m_eff, overlap):
    """Hertz-Mindlin (k_n [N/m], k_t [N/m], gamma_n [N s/m], gamma_t [N s/m]) at overlap delta [m]:
    k_n = 4/3 Y* sqrt(R* delta) (so that k_n delta = 4/3 Y* sqrt(R*) delta^1.5, Eq. 110-111),
    k_t = 8 G* sqrt(R* delta) (Eq. 112), gamma = factor sqrt(m* sqrt(R* delta)) with the factors
    COL_GAMMA_N, COL_GAMMA_T of the pair table (Eq. 119-120); Y*, G* [Pa], R* [m], m* [kg]."""
    root = math.sqrt(r_eff * overlap)
    k_n = 4.0 / 3.0 * young_eff * root
    k_t = 8.0 * shear_eff * root
    # Eq. 119-120: gamma = -2 sqrt(5/6) beta sqrt(S m*) with S_n = 2 Y* root, S_t = k_t = 8 G* root.
    damp = math.sqrt(m_eff * root)
    return k_n, k_t, gamma_n_factor * damp, gamma_t_factor * damp


@njit(cache=True, inline="always", error_model="numpy")
def hooke_stiffness_damping(k_n, k_t, beta, m_eff):
    """Linear spring-dashpot (k_n, k_t [N/m], gamma_n, gamma_t [N s/m]): constant stiffnesses and
    gamma = -2 beta sqrt(k m*) (beta of Eq. 121, m* [kg])."""
    return k_n, k_t, -2.0 * beta * math.sqrt(k_n * m_eff), -2.0 * beta * math.sqrt(k_t * m_eff)


@njit(cache=True, inline="always", error_model="numpy")
def normal_stiffness_damping(normal_model, table, mi, mj, r_eff, m_eff, overlap):
    """(k_n, k_t, gamma_n, gamma_t) of the pair (mi, mj) of the pair table under `normal_model`
    (NORMAL_HERTZ or NORMAL_HOOKE); R* [m], m* [kg], overlap [m]. The one branch on the normal model."""
    if normal_model == NORMAL_HERTZ:
        return hertz_stiffness_damping(table[mi, mj, COL_YOUNG], table[mi, mj, COL_SHEAR],
                                       table[mi, mj, COL_GAMMA_N], table[mi, mj, COL_GAMMA_T],
                                       r_eff, m_eff, overlap)
    return hooke_stiffness_damping(table[mi, mj, COL_KN_HOOKE], table[mi, mj, COL_KT_HOOKE],
                                   table[mi, mj, COL_BETA], m_eff)


@njit(cache=True, inline="always")
def normal_force(k_n, gamma_n, overlap, vn, limit_normal_force):
    """Normal force [N], positive pushing apart: k_n delta - gamma_n v_n (Eq. 110, 119; gamma_n <= 0,
    v_n [m/s] the normal relative velocity, negative approaching); clamped at zero when
    `limit_normal_force` (LIGGGHTS' limitForce)."""
    f_normal = k_n * overlap - gamma_n * vn
    if limit_normal_force and f_normal < 0.0:
        f_normal = 0.0
    return f_normal


@njit(cache=True, inline="always")
def pressing_force(f_normal, friction_convention):
    """The normal force [N] the Coulomb and rolling limits see: max(F_n, 0) (FRICTION_DEMBODY) or
    |F_n| (FRICTION_LIGGGHTS: a grain on a receding wall, where the damping pulls, still feels friction).
    Cohesion is not part of it."""
    if friction_convention == FRICTION_LIGGGHTS:
        return abs(f_normal)
    return f_normal if f_normal > 0.0 else 0.0


@njit(cache=True, inline="always")
def _keep_in_tangent_plane(hist, h, k0, nx, ny, nz):
    """Rotate the 3-vector hist[h, k0:k0+3] into the plane normal to n, keeping its length (the
    contact frame turns as the particles roll over each other)."""
    ax, ay, az = hist[h, k0], hist[h, k0 + 1], hist[h, k0 + 2]
    old2 = ax * ax + ay * ay + az * az
    if old2 == 0.0:
        return
    an = ax * nx + ay * ny + az * nz
    ax -= an * nx
    ay -= an * ny
    az -= an * nz
    new2 = ax * ax + ay * ay + az * az
    if new2 > 0.0:
        s = math.sqrt(old2 / new2)
        ax *= s
        ay *= s
        az *= s
    hist[h, k0], hist[h, k0 + 1], hist[h, k0 + 2] = ax, ay, az


@njit(cache=True, inline="always", error_model="numpy")
def coulomb_cap(fx, fy, fz, f_max):
    """(fx, fy, fz, sliding): the vector f [N] scaled to length f_max [N] when longer (Eq. 113),
    sliding True then. Compared squared: the root only when sliding."""
    f2 = fx * fx + fy * fy + fz * fz
    if f2 > f_max * f_max:
        scale = f_max / math.sqrt(f2)
        return fx * scale, fy * scale, fz * scale, True
    return fx, fy, fz, False


@njit(cache=True, inline="always", error_model="numpy")
def tangential_force(hist, h, nx, ny, nz, vtx, vty, vtz, k_t, gamma_t, friction, f_press, dt,
                     friction_convention):
    """Tangential force [N] on i with history (Eq. 112-113): the spring hist[h, 0:3] [m] (turned into
    the tangent plane of n) grows by v_t dt; F_t = -k_t s - gamma_t v_t, capped at mu f_press
    (`coulomb_cap`; friction mu, f_press from `pressing_force`). FRICTION_DEMBODY caps spring plus
    damping; FRICTION_LIGGGHTS caps the spring alone and adds the damping only while sticking (|F_t|
    may then exceed mu |F_n|). Sliding rescales the spring so that it alone carries the capped force.
    v_t [m/s] the tangential relative velocity, k_t [N/m], gamma_t [N s/m], dt [s]; hist updated."""
    _keep_in_tangent_plane(hist, h, 0, nx, ny, nz)
    sx = hist[h, 0] + vtx * dt
    sy = hist[h, 1] + vty * dt
    sz = hist[h, 2] + vtz * dt
    ft_max = friction * f_press
    ftx = -k_t * sx
    fty = -k_t * sy
    ftz = -k_t * sz
    liggghts = friction_convention == FRICTION_LIGGGHTS
    if not liggghts:  # the limit holds spring plus damping; LIGGGHTS tests the spring alone
        ftx -= gamma_t * vtx
        fty -= gamma_t * vty
        ftz -= gamma_t * vtz
    ftx, fty, ftz, sliding = coulomb_cap(ftx, fty, ftz, ft_max)
    if sliding:
        # Sliding: the spring alone carries the limited force.
        if k_t > 0.0:
            sx = -ftx / k_t
            sy = -fty / k_t
            sz = -ftz / k_t
    elif liggghts:  # sticking: LIGGGHTS adds the damping on top (|F_t| may exceed mu |F_n|)
        ftx -= gamma_t * vtx
        fty -= gamma_t * vty
        ftz -= gamma_t * vtz
    hist[h, 0] = sx
    hist[h, 1] = sy
    hist[h, 2] = sz
    return ftx, fty, ftz


@njit(cache=True, inline="always", error_model="numpy")
def cdt_torque(wtx, wty, wtz, m_max):
    """Constant directional torque (type A, section 3.2.3.2) [N m]: m_max [N m] against the tangential
    relative spin w_t [rad/s]; zero without spin."""
    mx = 0.0
    my = 0.0
    mz = 0.0
    wt = math.sqrt(wtx * wtx + wty * wty + wtz * wtz)
    if wt > 0.0:
        mx = -m_max * wtx / wt
        my = -m_max * wty / wt
        mz = -m_max * wtz / wt
    return mx, my, mz


@njit(cache=True, inline="always", error_model="numpy")
def epsd_torque(hist, h, nx, ny, nz, wtx, wty, wtz, k_r, m_max, viscous, rolling_inertia,
                epsd_damping_ratio, dt):
    """Elastic-plastic spring-dashpot rolling torque (type C) [N m]: the elastic torque hist[h, 3:6]
    (turned into the tangent plane of n) grows by -k_r w_t dt (Eq. 125; k_r [N m/rad], w_t [rad/s],
    dt [s]) and is capped at m_max [N m]; `viscous` (EPSD, not EPSD2) adds -2 eta_r sqrt(I_r k_r) w_t
    while below the cap (eta_r = epsd_damping_ratio, I_r = rolling_inertia [kg m^2]). hist updated."""
    _keep_in_tangent_plane(hist, h, 3, nx, ny, nz)
    rx = hist[h, 3] - k_r * wtx * dt  # Eq. 125
    ry = hist[h, 4] - k_r * wty * dt
    rz = hist[h, 5] - k_r * wtz * dt
    rx, ry, rz, at_limit = coulomb_cap(rx, ry, rz, m_max)
    hist[h, 3] = rx
    hist[h, 4] = ry
    hist[h, 5] = rz
    mx, my, mz = rx, ry, rz
    if viscous and not at_limit:
        c_r = epsd_damping_ratio * 2.0 * math.sqrt(rolling_inertia * k_r)
        mx -= c_r * wtx
        my -= c_r * wty
        mz -= c_r * wtz
    return mx, my, mz


@njit(cache=True, inline="always", error_model="numpy")
def rolling_torque(rolling_model, hist, h, nx, ny, nz, wx, wy, wz, rolling_friction, r_eff, f_press, k_t,
                   rolling_inertia, epsd_damping_ratio, dt):
    """Rolling-resistance torque [N m] on i (section 3.2.3.2) on the part of the relative spin w
    [rad/s] perpendicular to n, limited to mu_r R* f_press (rolling_friction mu_r, R* [m], f_press [N]
    from `pressing_force`): ROLLING_NONE zero, ROLLING_CDT `cdt_torque`, ROLLING_EPSD / ROLLING_EPSD2
    `epsd_torque` with k_r = R*^2 k_t (Eq. 126; k_t [N/m])."""
    if rolling_model == ROLLING_NONE:
        return 0.0, 0.0, 0.0
    wn = wx * nx + wy * ny + wz * nz
    wtx = wx - wn * nx
    wty = wy - wn * ny
    wtz = wz - wn * nz
    m_max = rolling_friction * r_eff * f_press
    if rolling_model == ROLLING_CDT:
        return cdt_torque(wtx, wty, wtz, m_max)
    k_r = r_eff * r_eff * k_t  # Eq. 126
    return epsd_torque(hist, h, nx, ny, nz, wtx, wty, wtz, k_r, m_max, rolling_model == ROLLING_EPSD,
                       rolling_inertia, epsd_damping_ratio, dt)


@njit(cache=True, inline="always", error_model="numpy")
def contact_response(nx, ny, nz, overlap, r_eff, m_eff, rolling_inertia,
                     vx, vy, vz, wx, wy, wz, table, mi, mj, hist, h, dt, model):
    """Force [N] and rolling torque [N m] on particle i of one contact with overlap > 0 [m].

    n: unit normal from the partner towards i; r_eff R* [m], m_eff m* [kg]; rolling_inertia [kg m^2]
    (EPSD viscous part only); v: velocity of i relative to the partner at the contact point [m/s];
    w: angular velocity of i relative to the partner [rad/s]; table[mi, mj]: the pair's row of the
    pair table (indexed here rather than sliced by the caller: a slice per contact costs reference
    counting that threads contend for);
    hist[h]: this contact's history, updated in place; dt [s]; model: the contact-model bundle
    (`contact_model_bundle`). The sub-laws: normal (`normal_stiffness_damping`, `normal_force`),
    cohesion (`sjkr_force`), tangential (`tangential_force`), rolling (`rolling_torque`).
    Returns (fx, fy, fz, mx, my, mz).
    """
    normal_model, rolling_model, limit_normal_force, friction_convention, epsd_damping_ratio = model
    vn = vx * nx + vy * ny + vz * nz
    vtx = vx - vn * nx
    vty = vy - vn * ny
    vtz = vz - vn * nz

    k_n, k_t, gamma_n, gamma_t = normal_stiffness_damping(normal_model, table, mi, mj, r_eff, m_eff, overlap)
    f_normal = normal_force(k_n, gamma_n, overlap, vn, limit_normal_force)
    f_normal_total = f_normal - sjkr_force(table[mi, mj, COL_COHESION], r_eff, overlap)
    # Coulomb and rolling limits use the compressive part of the contact force (see pressing_force).
    f_press = pressing_force(f_normal, friction_convention)

    ftx, fty, ftz = tangential_force(hist, h, nx, ny, nz, vtx, vty, vtz, k_t, gamma_t,
                                     table[mi, mj, COL_FRICTION], f_press, dt, friction_convention)
    mx, my, mz = rolling_torque(rolling_model, hist, h, nx, ny, nz, wx, wy, wz, table[mi, mj, COL_ROLLING],
                                r_eff, f_press, k_t, rolling_inertia, epsd_damping_ratio, dt)

    fx = f_normal_total * nx + ftx
    fy = f_normal_total * ny + fty
    fz = f_normal_total * nz + ftz
    return fx, fy, fz, mx, my, mz


@njit(cache=True, inline="always", error_model="numpy")
def surface_contact(x, v, w, i, radius, mass, inertia, nx, ny, nz, overlap, cx, cy, cz, sv, sw,
                    table, mi, mj, hist, h, dt, model):
    """One contact of particle i with a moving surface (analytic wall or mesh triangle).

    n: unit normal from the surface towards the particle; overlap [m]; (cx, cy, cz) a point the
    surface moves with and sv [m/s], sw [rad/s] its velocity and angular velocity (3-tuples), so that
    the surface velocity at the contact point p is sv + sw x (p - c). The wall counts as infinitely
    large and heavy (R* = R, m* = m). model: the contact-model bundle (`contact_model_bundle`).
    Returns the force [N] and torque [N m] on the particle, the contact point [m] and the part of the
    torque that is not the moment of the contact force about the centre, the rolling resistance
    [N m] (the surface's body takes it with the opposite sign):
    (fx, fy, fz, tx, ty, tz, px, py, pz, mx, my, mz)."""
    li = radius - 0.5 * overlap
    px = x[i, 0] - li * nx
    py = x[i, 1] - li * ny
    pz = x[i, 2] - li * nz
    ox = px - cx
    oy = py - cy
    oz = pz - cz
    wwx, wwy, wwz = sw
    vwx = sv[0] + wwy * oz - wwz * oy
    vwy = sv[1] + wwz * ox - wwx * oz
    vwz = sv[2] + wwx * oy - wwy * ox
    vix = v[i, 0] - li * (w[i, 1] * nz - w[i, 2] * ny)
    viy = v[i, 1] - li * (w[i, 2] * nx - w[i, 0] * nz)
    viz = v[i, 2] - li * (w[i, 0] * ny - w[i, 1] * nx)
    # Rolling resistance acts on the spin relative to the surface; LIGGGHTS 3.8 hands its rolling model
    # the particle's spin alone (surface_model_default.h), so a turning mesh's own spin is not seen.
    if model[MODEL_FRICTION] == FRICTION_LIGGGHTS:
        rwx, rwy, rwz = w[i, 0], w[i, 1], w[i, 2]
    else:
        rwx, rwy, rwz = w[i, 0] - wwx, w[i, 1] - wwy, w[i, 2] - wwz
    fx, fy, fz, mx, my, mz = contact_response(
        nx, ny, nz, overlap, radius, mass, inertia + mass * radius * radius,
        vix - vwx, viy - vwy, viz - vwz, rwx, rwy, rwz,
        table, mi, mj, hist, h, dt, model)
    tx = -li * (ny * fz - nz * fy) + mx
    ty = -li * (nz * fx - nx * fz) + my
    tz = -li * (nx * fy - ny * fx) + mz
    return fx, fy, fz, tx, ty, tz, px, py, pz, mx, my, mz
