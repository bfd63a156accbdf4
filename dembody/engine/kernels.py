"""Compiled step kernels: pair forces, gathering with wall contacts and gravity, integration.

All loops run over particles (or owned pairs) in `numba.prange` and write only their own rows, so
results do not depend on the thread count and the loops map one-to-one onto GPU kernels later.
"""

from __future__ import annotations

import math

from numba import njit, prange

from dembody.engine.walls import MAX_FILTERED_WALLS, wall_contact_geometry
from dembody.physics.contact import MODEL_ROLLING, ROLLING_EPSD, contact_response, surface_contact


@njit(cache=True, parallel=True, error_model="numpy", fastmath={"contract", "nsz"})
def pair_forces(x, v, w, radius, mass, inertia, material, gravity, offsets, partners, hist, table, dt, model,
                block_rows, rev_slot, partner_loads, pair_active, owner_contacts, owner_max_overlap, force,
                torque):
    """Loads of every listed pair p (owner i, partner j) in contact; `pair_active` flags the pairs in
    contact, and a pair that leaves contact has its history and loads cleared. `model`: the
    contact-model bundle (`physics.contact.contact_model_bundle`).

    The rows run in blocks of `block_rows` (`neighbours.pair_block_rows`), one block per task, each
    in row order. `force` [N] and `torque` [N m] of a block's rows start as gravity; the owner's share
    of each pair is added to its own rows, and so is the partner's when j is in the same block
    (rev_slot[p] = -1). A pair across blocks leaves the partner's share, force on i [N] and torque on
    j [N m], in `partner_loads` [P', 6] at row rev_slot[p] (`neighbours.reverse_index`) for
    `gather_forces`. Every sum runs in an order fixed by the rows alone, whatever the thread count."""
    n = offsets.shape[0] - 1
    n_blocks = (n + block_rows - 1) // block_rows
    for b in prange(n_blocks):
        first = b * block_rows
        last = min(n, first + block_rows)
        for i in range(first, last):
            for k in range(3):
                force[i, k] = mass[i] * gravity[k]
                torque[i, k] = 0.0
        for i in range(first, last):
            _owner_pairs(i, x, v, w, radius, mass, inertia, material, offsets, partners, hist, table, dt,
                         model, rev_slot, partner_loads, pair_active, owner_contacts, owner_max_overlap,
                         force, torque)


@njit(cache=True, inline="always", error_model="numpy", fastmath={"contract", "nsz"})
def _owner_pairs(i, x, v, w, radius, mass, inertia, material, offsets, partners, hist, table, dt, model,
                 rev_slot, partner_loads, pair_active, owner_contacts, owner_max_overlap, force, torque):
    """The pairs owned by row i (see `pair_forces`)."""
    contacts = 0
    max_ratio = 0.0
    sfx = 0.0
    sfy = 0.0
    sfz = 0.0
    stx = 0.0
    sty = 0.0
    stz = 0.0
    ri = radius[i]
    xi0, xi1, xi2 = x[i, 0], x[i, 1], x[i, 2]
    for p in range(offsets[i], offsets[i + 1]):
        j = partners[p]
        rj = radius[j]
        dx = xi0 - x[j, 0]
        dy = xi1 - x[j, 1]
        dz = xi2 - x[j, 2]
        dist2 = dx * dx + dy * dy + dz * dz
        rsum = ri + rj
        if dist2 >= rsum * rsum or dist2 == 0.0:
            if pair_active[p]:
                pair_active[p] = 0
                for s in range(hist.shape[1]):
                    hist[p, s] = 0.0
                q = rev_slot[p]
                if q >= 0:
                    for s in range(6):  # a pair out of contact carries zero loads (gathered unflagged)
                        partner_loads[q, s] = 0.0
            continue
        pair_active[p] = 1
        dist = math.sqrt(dist2)
        overlap = rsum - dist  # Eq. 109
        inv = 1.0 / dist
        nx = dx * inv
        ny = dy * inv
        nz = dz * inv
        # Lever arms from the centres to the middle of the overlap.
        li = ri - 0.5 * overlap
        lj = rj - 0.5 * overlap
        # Contact-point velocities: v + w x (-li n) for i, v + w x (lj n) for j.
        vix = v[i, 0] - li * (w[i, 1] * nz - w[i, 2] * ny)
        viy = v[i, 1] - li * (w[i, 2] * nx - w[i, 0] * nz)
        viz = v[i, 2] - li * (w[i, 0] * ny - w[i, 1] * nx)
        vjx = v[j, 0] + lj * (w[j, 1] * nz - w[j, 2] * ny)
        vjy = v[j, 1] + lj * (w[j, 2] * nx - w[j, 0] * nz)
        vjz = v[j, 2] + lj * (w[j, 0] * ny - w[j, 1] * nx)
        r_eff = ri * rj / rsum
        m_eff = mass[i] * mass[j] / (mass[i] + mass[j])
        rolling_inertia = 0.0
        if model[MODEL_ROLLING] == ROLLING_EPSD:
            inv_ri = 1.0 / (inertia[i] + mass[i] * ri * ri)
            inv_rj = 1.0 / (inertia[j] + mass[j] * rj * rj)
            rolling_inertia = 1.0 / (inv_ri + inv_rj)
        fx, fy, fz, mx, my, mz = contact_response(
            nx, ny, nz, overlap, r_eff, m_eff, rolling_inertia,
            vix - vjx, viy - vjy, viz - vjz,
            w[i, 0] - w[j, 0], w[i, 1] - w[j, 1], w[i, 2] - w[j, 2],
            table, material[i], material[j], hist, p, dt, model)
        # Torque on i: (-li n) x F + M; on j: (lj n) x (-F) - M.
        cx = ny * fz - nz * fy
        cy = nz * fx - nx * fz
        cz = nx * fy - ny * fx
        ti_x = -li * cx + mx
        ti_y = -li * cy + my
        ti_z = -li * cz + mz
        sfx += fx
        sfy += fy
        sfz += fz
        stx += ti_x
        sty += ti_y
        stz += ti_z
        q = rev_slot[p]
        if q < 0:  # j in this block: its rows are this task's
            force[j, 0] -= fx
            force[j, 1] -= fy
            force[j, 2] -= fz
            torque[j, 0] += -lj * cx - mx
            torque[j, 1] += -lj * cy - my
            torque[j, 2] += -lj * cz - mz
        else:
            partner_loads[q, 0] = fx
            partner_loads[q, 1] = fy
            partner_loads[q, 2] = fz
            partner_loads[q, 3] = -lj * cx - mx
            partner_loads[q, 4] = -lj * cy - my
            partner_loads[q, 5] = -lj * cz - mz
        contacts += 1
        r_min = min(ri, rj)
        if overlap > max_ratio * r_min:  # divide only for a new largest ratio
            ratio = overlap / r_min
            if ratio > max_ratio:
                max_ratio = ratio
    owner_contacts[i] = contacts
    owner_max_overlap[i] = max_ratio
    force[i, 0] += sfx
    force[i, 1] += sfy
    force[i, 2] += sfz
    torque[i, 0] += stx
    torque[i, 1] += sty
    torque[i, 2] += stz


@njit(cache=True, parallel=True, error_model="numpy")
def gather_forces(x, v, w, radius, mass, inertia, material, rev_offsets,
                  partner_loads, wall_kind, wall_geometry, wall_motion,
                  wall_material, wall_hist, wall_active, table, dt, model, force, torque, wall_contacts,
                  wall_max_overlap, finish, x_ref, displacement2, wall_near):
    """Total force [N] and torque [N m] on every particle: to what `pair_forces` left (gravity and
    the pairs inside its block) add the pairs across blocks owned by others (i's shares are the
    `partner_loads` rows rev_offsets[i] ... rev_offsets[i + 1] - 1, written there by `pair_forces`) and the wall contacts,
    in a fixed order; only the walls in each particle's `wall_near` mask (`walls.near_wall_masks`)
    are tested. `model`: the contact-model bundle (`physics.contact.contact_model_bundle`).

    `finish` fuses the integration into this kernel (one launch less per step, see `finish_particle`):
    FINISH_NONE, FINISH_KICK (second half kick), FINISH_KICK_DRIFT (second half kick, then the next
    step's half kick and drift; `x_ref`, `displacement2` as in `kick_drift`)."""
    n = rev_offsets.shape[0] - 1
    n_walls = wall_kind.shape[0]
    wall_hist = wall_hist.reshape(-1, wall_hist.shape[2])  # row i * n_walls + k: particle i, wall k
    for i in prange(n):
        fx = force[i, 0]
        fy = force[i, 1]
        fz = force[i, 2]
        tx = torque[i, 0]
        ty = torque[i, 1]
        tz = torque[i, 2]
        # Pairs out of contact hold zero loads (pair_forces clears them when a contact ends): no
        # test of the flag, adding zero changes nothing. The rows of i's pairs are contiguous.
        for q in range(rev_offsets[i], rev_offsets[i + 1]):
            fx -= partner_loads[q, 0]
            fy -= partner_loads[q, 1]
            fz -= partner_loads[q, 2]
            tx += partner_loads[q, 3]
            ty += partner_loads[q, 4]
            tz += partner_loads[q, 5]
        contacts = 0
        max_ratio = 0.0
        ri = radius[i]
        near = wall_near[i]
        for k in range(n_walls if near != 0 or n_walls > MAX_FILTERED_WALLS else 0):
            if k < MAX_FILTERED_WALLS and not (near >> k) & 1:
                continue  # a fixed plane out of reach until the next rebuild (near_wall_masks)
            overlap, nx, ny, nz = wall_contact_geometry(wall_kind[k], wall_geometry, k, x[i, 0], x[i, 1],
                                                        x[i, 2], ri)
            if overlap <= 0.0:
                if wall_active[i, k]:
                    wall_active[i, k] = 0
                    for s in range(wall_hist.shape[1]):
                        wall_hist[i * n_walls + k, s] = 0.0
                continue
            wall_active[i, k] = 1
            c = surface_contact(
                x, v, w, i, ri, mass[i], inertia[i], nx, ny, nz, overlap,
                wall_geometry[k, 0], wall_geometry[k, 1], wall_geometry[k, 2],
                (wall_motion[k, 0], wall_motion[k, 1], wall_motion[k, 2]),
                (wall_motion[k, 3], wall_motion[k, 4], wall_motion[k, 5]),
                table, material[i], wall_material[k], wall_hist, i * n_walls + k, dt, model)
            fx, fy, fz, tx, ty, tz, contacts, max_ratio = add_surface_contact(
                fx, fy, fz, tx, ty, tz, contacts, max_ratio, c, overlap, ri)
        force[i, 0] = fx
        force[i, 1] = fy
        force[i, 2] = fz
        torque[i, 0] = tx
        torque[i, 1] = ty
        torque[i, 2] = tz
        wall_contacts[i] = contacts
        wall_max_overlap[i] = max_ratio
        if finish != FINISH_NONE:
            finish_particle(i, x, v, w, force, torque, mass, inertia, dt, finish, x_ref, displacement2)


@njit(cache=True, inline="always", error_model="numpy")
def add_surface_contact(fx, fy, fz, tx, ty, tz, contacts, max_ratio, c, overlap, radius):
    """A particle's running sums after one more surface contact (wall or mesh): force f [N] and torque
    t [N m] plus the contact's c[0:6] (`surface_contact`'s result), the contact count plus one and the
    largest overlap ratio overlap / radius [-]. The sums run in call order, so the particle's total
    does not depend on the thread count."""
    ratio = overlap / radius
    return (fx + c[0], fy + c[1], fz + c[2], tx + c[3], ty + c[4], tz + c[5], contacts + 1,
            ratio if ratio > max_ratio else max_ratio)


FINISH_NONE = 0        # loads only
FINISH_KICK = 1        # loads, then the second half kick (the end of a step)
FINISH_KICK_DRIFT = 2  # loads, second half kick, then the next step's half kick and drift


@njit(cache=True, inline="always", error_model="numpy")
def finish_particle(i, x, v, w, force, torque, mass, inertia, dt, finish, x_ref, displacement2):
    """Velocity Verlet for particle i once its loads are complete: the second half kick (Eq. 95-105)
    and, for FINISH_KICK_DRIFT, the next step's first half kick and drift with the same loads. The
    operations and their order are those of `kick` followed by `kick_drift`, so fusing them into a
    load kernel gives the same numbers."""
    a = 0.5 * dt / mass[i]
    b = 0.5 * dt / inertia[i]
    for k in range(3):
        v[i, k] += a * force[i, k]
        w[i, k] += b * torque[i, k]
    if finish == FINISH_KICK_DRIFT:
        d2 = 0.0
        for k in range(3):
            v[i, k] += a * force[i, k]
            w[i, k] += b * torque[i, k]
            x[i, k] += dt * v[i, k]
            d = x[i, k] - x_ref[i, k]
            d2 += d * d
        displacement2[i] = d2


@njit(cache=True, parallel=True, error_model="numpy")
def finish_step(x, v, w, force, torque, mass, inertia, dt, finish, x_ref, displacement2):
    """`finish_particle` for all particles (used when mesh contacts come after `gather_forces`)."""
    for i in prange(x.shape[0]):
        finish_particle(i, x, v, w, force, torque, mass, inertia, dt, finish, x_ref, displacement2)


@njit(cache=True, parallel=True, error_model="numpy")
def kick_drift(x, v, w, force, torque, mass, inertia, dt, x_ref, displacement2):
    """First half of velocity Verlet (Eq. 95-105): half kick with the old loads, then drift.
    Writes each particle's squared displacement [m^2] since the last neighbour build."""
    n = x.shape[0]
    h = 0.5 * dt
    for i in prange(n):
        a = h / mass[i]
        b = h / inertia[i]
        d2 = 0.0
        for k in range(3):
            v[i, k] += a * force[i, k]
            w[i, k] += b * torque[i, k]
            x[i, k] += dt * v[i, k]
            d = x[i, k] - x_ref[i, k]
            d2 += d * d
        displacement2[i] = d2


@njit(cache=True, parallel=True, error_model="numpy")
def kick(v, w, force, torque, mass, inertia, dt):
    """Second half kick of velocity Verlet with the new loads."""
    n = v.shape[0]
    h = 0.5 * dt
    for i in prange(n):
        a = h / mass[i]
        b = h / inertia[i]
        for k in range(3):
            v[i, k] += a * force[i, k]
            w[i, k] += b * torque[i, k]
