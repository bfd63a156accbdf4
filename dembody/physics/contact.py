"""Contact laws (docs/reference_dissertation.md section 2, Eq. 109-126), written once for particle-particle and
particle-wall contacts.

`contact_response` is a Numba function of one contact: the caller gives the unit normal n (pointing
from the partner to particle i), the overlap, the effective radius and mass, the relative velocity of
i against the partner at the contact point and the relative angular velocity; it returns the force on
i and the rolling-resistance torque on i, and updates the contact's history row in place
(tangential spring displacement [m] and elastic rolling torque [N m]).

Model selection is by small integer codes fixed per simulation (the branch is uniform over a whole
step, so it costs nothing measurable); all material data come from one row of the pair table built by
`pair_table`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Normal models.
NORMAL_HERTZ = 0  # Hertz-Mindlin, Eq. 110-122
NORMAL_HOOKE = 1  # linear spring-dashpot with constant stiffness (MFiX-DEM DEM-01...06, LIGGGHTS hooke)
NORMAL_MODELS = {"hertz": NORMAL_HERTZ, "hooke": NORMAL_HOOKE}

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


@njit(cache=True, inline="always")
def hertz_normal_force(young_eff, r_eff, overlap):
    """Elastic Hertz force [N]: F = 4/3 Y* sqrt(R*) delta^1.5 (Eq. 110-111 with k_n = 4/3 Y* sqrt(R* delta))."""
    return 4.0 / 3.0 * young_eff * math.sqrt(r_eff * overlap) * overlap


@njit(cache=True, inline="always")
def sjkr_force(cohesion_energy_density, r_eff, overlap):
    """SJKR attraction [N]: k_coh A with A = 2 pi delta (2 R*) (Eq. 123-124)."""
    return cohesion_energy_density * 2.0 * math.pi * overlap * 2.0 * r_eff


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
def contact_response(nx, ny, nz, overlap, r_eff, m_eff, rolling_inertia,
                     vx, vy, vz, wx, wy, wz, table, mi, mj, hist, h, dt,
                     normal_model, rolling_model, limit_normal_force, friction_convention, epsd_damping_ratio):
    """Force [N] and rolling torque [N m] on particle i of one contact with overlap > 0 [m].

    n: unit normal from the partner towards i; r_eff R* [m], m_eff m* [kg]; rolling_inertia [kg m^2]
    (EPSD viscous part only); v: velocity of i relative to the partner at the contact point [m/s];
    w: angular velocity of i relative to the partner [rad/s]; table[mi, mj]: the pair's row of the
    pair table (indexed here rather than sliced by the caller: a slice per contact costs reference
    counting that threads contend for);
    hist[h]: this contact's history, updated in place; dt [s]; friction_convention: FRICTION_DEMBODY or
    FRICTION_LIGGGHTS (how the Coulomb and rolling limits apply, see there).
    Returns (fx, fy, fz, mx, my, mz).
    """
    beta = table[mi, mj, COL_BETA]
    vn = vx * nx + vy * ny + vz * nz
    vtx = vx - vn * nx
    vty = vy - vn * ny
    vtz = vz - vn * nz

    if normal_model == NORMAL_HERTZ:
        root = math.sqrt(r_eff * overlap)
        k_n = 4.0 / 3.0 * table[mi, mj, COL_YOUNG] * root
        k_t = 8.0 * table[mi, mj, COL_SHEAR] * root
        # Eq. 119-120: gamma = -2 sqrt(5/6) beta sqrt(S m*) with S_n = 2 Y* root, S_t = k_t = 8 G* root.
        damp = math.sqrt(m_eff * root)
        gamma_n = table[mi, mj, COL_GAMMA_N] * damp
        gamma_t = table[mi, mj, COL_GAMMA_T] * damp
    else:
        k_n = table[mi, mj, COL_KN_HOOKE]
        k_t = table[mi, mj, COL_KT_HOOKE]
        gamma_n = -2.0 * beta * math.sqrt(k_n * m_eff)
        gamma_t = -2.0 * beta * math.sqrt(k_t * m_eff)

    f_normal = k_n * overlap - gamma_n * vn
    if limit_normal_force and f_normal < 0.0:
        f_normal = 0.0
    f_normal_total = f_normal - sjkr_force(table[mi, mj, COL_COHESION], r_eff, overlap)
    # Coulomb and rolling limits use the compressive part of the contact force; LIGGGHTS takes |F_n|, so a
    # grain on a receding wall (damping pulls) still feels friction there.
    if friction_convention == FRICTION_LIGGGHTS:
        f_press = abs(f_normal)
    else:
        f_press = f_normal if f_normal > 0.0 else 0.0

    # Tangential spring with history, Coulomb limit mu |F_n| (Eq. 112-113).
    _keep_in_tangent_plane(hist, h, 0, nx, ny, nz)
    sx = hist[h, 0] + vtx * dt
    sy = hist[h, 1] + vty * dt
    sz = hist[h, 2] + vtz * dt
    ft_max = table[mi, mj, COL_FRICTION] * f_press
    ftx = -k_t * sx
    fty = -k_t * sy
    ftz = -k_t * sz
    liggghts = friction_convention == FRICTION_LIGGGHTS
    if not liggghts:  # the limit holds spring plus damping; LIGGGHTS tests the spring alone
        ftx -= gamma_t * vtx
        fty -= gamma_t * vty
        ftz -= gamma_t * vtz
    ft2 = ftx * ftx + fty * fty + ftz * ftz
    if ft2 > ft_max * ft_max:  # compared squared: the root only when sliding
        scale = ft_max / math.sqrt(ft2)
        ftx *= scale
        fty *= scale
        ftz *= scale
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

    # Rolling resistance (section 3.2.3.2) on the tangential part of the relative rotation.
    mx = 0.0
    my = 0.0
    mz = 0.0
    if rolling_model != ROLLING_NONE:
        wn = wx * nx + wy * ny + wz * nz
        wtx = wx - wn * nx
        wty = wy - wn * ny
        wtz = wz - wn * nz
        m_max = table[mi, mj, COL_ROLLING] * r_eff * f_press
        if rolling_model == ROLLING_CDT:
            wt = math.sqrt(wtx * wtx + wty * wty + wtz * wtz)
            if wt > 0.0:
                mx = -m_max * wtx / wt
                my = -m_max * wty / wt
                mz = -m_max * wtz / wt
        else:
            k_r = r_eff * r_eff * k_t  # Eq. 126
            _keep_in_tangent_plane(hist, h, 3, nx, ny, nz)
            rx = hist[h, 3] - k_r * wtx * dt  # Eq. 125
            ry = hist[h, 4] - k_r * wty * dt
            rz = hist[h, 5] - k_r * wtz * dt
            rm2 = rx * rx + ry * ry + rz * rz
            at_limit = rm2 > m_max * m_max  # compared squared: the root only at the limit
            if at_limit:
                scale = m_max / math.sqrt(rm2)
                rx *= scale
                ry *= scale
                rz *= scale
            hist[h, 3] = rx
            hist[h, 4] = ry
            hist[h, 5] = rz
            mx, my, mz = rx, ry, rz
            if rolling_model == ROLLING_EPSD and not at_limit:
                c_r = epsd_damping_ratio * 2.0 * math.sqrt(rolling_inertia * k_r)
                mx -= c_r * wtx
                my -= c_r * wty
                mz -= c_r * wtz

    fx = f_normal_total * nx + ftx
    fy = f_normal_total * ny + fty
    fz = f_normal_total * nz + ftz
    return fx, fy, fz, mx, my, mz


@njit(cache=True, inline="always", error_model="numpy")
def surface_contact(x, v, w, i, radius, mass, inertia, nx, ny, nz, overlap, cx, cy, cz, sv, sw,
                    table, mi, mj, hist, h, dt, normal_model, rolling_model, limit_normal_force, friction_convention,
                    epsd_damping_ratio):
    """One contact of particle i with a moving surface (analytic wall or mesh triangle).

    n: unit normal from the surface towards the particle; overlap [m]; (cx, cy, cz) a point the
    surface moves with and sv [m/s], sw [rad/s] its velocity and angular velocity (3-tuples), so that
    the surface velocity at the contact point p is sv + sw x (p - c). The wall counts as infinitely
    large and heavy (R* = R, m* = m). Returns the force [N] and torque [N m] on the particle and the
    contact point [m]: (fx, fy, fz, tx, ty, tz, px, py, pz)."""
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
    if friction_convention == FRICTION_LIGGGHTS:
        rwx, rwy, rwz = w[i, 0], w[i, 1], w[i, 2]
    else:
        rwx, rwy, rwz = w[i, 0] - wwx, w[i, 1] - wwy, w[i, 2] - wwz
    fx, fy, fz, mx, my, mz = contact_response(
        nx, ny, nz, overlap, radius, mass, inertia + mass * radius * radius,
        vix - vwx, viy - vwy, viz - vwz, rwx, rwy, rwz,
        table, mi, mj, hist, h, dt, normal_model, rolling_model, limit_normal_force, friction_convention,
        epsd_damping_ratio)
    tx = -li * (ny * fz - nz * fy) + mx
    ty = -li * (nz * fx - nx * fz) + my
    tz = -li * (nx * fy - ny * fx) + mz
    return fx, fy, fz, tx, ty, tz, px, py, pz
