"""Neighbour search: a cell grid over the particles' bounding box and a Verlet list with a skin.

The list holds each pair once, owned by the particle with the smaller persistent id (so a pair keeps
its orientation across reorderings), as compressed rows (`offsets`, `partners`). The pair kernel runs
over blocks of contiguous rows; a reverse index lets every particle gather the loads of the pairs
across blocks that it does not own, without atomics. Contact history is
carried across rebuilds by partner id. Particles are stored in cell order after each rebuild, which
keeps neighbours close in memory.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

# Particle rows in the Verlet list and the reverse index (int32: half the bytes of int64 per pair;
# limits a simulation to 2^31 - 1 particles and pairs).
INDEX = np.int32

MAX_CELLS_PER_PARTICLE = 16  # the grid grows coarser rather than exceed this many cells per particle


def grid_for(positions: np.ndarray, cell_size: float) -> tuple[np.ndarray, float, np.ndarray]:
    """(origin [m], cell size [m], dims) of a grid over the bounding box of `positions`.

    Cells are at least `cell_size`; coordinates outside are clamped to the edge cells, which keeps
    every pair within CELL_REACH cells of each other when cell_size is the cutoff / CELL_REACH."""
    n = len(positions)
    if n == 0:
        return grid_for_box(np.zeros(3), np.zeros(3), 0, cell_size)
    return grid_for_box(positions.min(axis=0), positions.max(axis=0), n, cell_size)


def grid_for_box(lo: np.ndarray, hi: np.ndarray, n: int, cell_size: float) -> tuple[np.ndarray, float, np.ndarray]:
    """`grid_for` of n particles whose centres span the box lo ... hi [m]."""
    if n == 0:
        return np.zeros(3), cell_size, np.ones(3, dtype=np.int64)
    size = cell_size
    while True:
        dims = np.maximum(1, np.floor((hi - lo) / size).astype(np.int64) + 1)
        if np.prod(dims) <= MAX_CELLS_PER_PARTICLE * n + 64:
            return lo, size, dims
        size *= 1.26


@njit(cache=True)
def inside_box(x, lo, hi):
    """(mask [N] of the centres x inside lo ... hi [m], boundary included; lower and upper corner [m]
    of the box those centres span). One compiled pass for the rebuild, where numpy's reductions over
    [N, 3] were serial and slow."""
    n = x.shape[0]
    inside = np.empty(n, np.bool_)
    box_lo = np.full(3, np.inf)
    box_hi = np.full(3, -np.inf)
    for i in range(n):
        ok = True
        for a in range(3):
            if not (x[i, a] >= lo[a] and x[i, a] <= hi[a]):
                ok = False
        inside[i] = ok
        if ok:
            for a in range(3):
                box_lo[a] = min(box_lo[a], x[i, a])
                box_hi[a] = max(box_hi[a], x[i, a])
    return inside, box_lo, box_hi


@njit(cache=True)
def cell_indices(x, origin, cell_size, dims):
    """Cell index of each particle [N] (clamped to the grid)."""
    n = x.shape[0]
    out = np.empty(n, np.int64)
    for i in range(n):
        c = 0
        for a in range(2, -1, -1):
            k = int((x[i, a] - origin[a]) / cell_size)
            if k < 0:
                k = 0
            elif k >= dims[a]:
                k = dims[a] - 1
            c = c * dims[a] + k
        out[i] = c
    return out


@njit(cache=True)
def counting_sort(cells, keep, n_cells):
    """Stable order of the kept particles by cell, and the start row of each cell [n_cells + 1]."""
    counts = np.zeros(n_cells + 1, np.int64)
    for i in range(cells.shape[0]):
        if keep[i]:
            counts[cells[i] + 1] += 1
    for c in range(n_cells):
        counts[c + 1] += counts[c]
    start = counts.copy()
    fill = counts[:-1].copy()
    n_keep = start[n_cells]
    order = np.empty(n_keep, np.int64)
    for i in range(cells.shape[0]):
        if keep[i]:
            order[fill[cells[i]]] = i
            fill[cells[i]] += 1
    return order, start


CELL_REACH = 2  # cells are half the cutoff wide; a particle scans two cells each way (5^3 cells)


@njit(cache=True, parallel=True)
def _scan_pairs(x, radius, ids, clump, cells, cell_start, dims, skin, buffer, counts):
    """Partners of each particle (larger id, closer than r_i + r_j + skin, not a member of the same
    multisphere grain) into buffer[i, :]; counts[i] is the true number even when it exceeds the
    buffer (the caller then retries larger)."""
    n = x.shape[0]
    width = buffer.shape[1]
    for i in prange(n):
        c = cells[i]
        cx = c % dims[0]
        cy = (c // dims[0]) % dims[1]
        cz = c // (dims[0] * dims[1])
        k = 0
        idi = ids[i]
        grain = clump[i]
        xi0, xi1, xi2 = x[i, 0], x[i, 1], x[i, 2]
        ri = radius[i] + skin
        for jz in range(max(cz - CELL_REACH, 0), min(cz + CELL_REACH + 1, dims[2])):
            for jy in range(max(cy - CELL_REACH, 0), min(cy + CELL_REACH + 1, dims[1])):
                row = (jz * dims[1] + jy) * dims[0]
                first = cell_start[row + max(cx - CELL_REACH, 0)]
                last = cell_start[row + min(cx + CELL_REACH + 1, dims[0])]
                # Cells along x are contiguous in the sorted order: one run of particles.
                for j in range(first, last):
                    ddx = x[j, 0] - xi0
                    ddy = x[j, 1] - xi1
                    ddz = x[j, 2] - xi2
                    cut = ri + radius[j]
                    # Distance first: it rejects most candidates and is well predicted, the id
                    # test (half of the candidates either way) is not.
                    if ddx * ddx + ddy * ddy + ddz * ddz < cut * cut and ids[j] > idi:
                        if grain >= 0 and clump[j] == grain:
                            continue
                        if k < width:
                            buffer[i, k] = j
                        k += 1
        counts[i] = k


@njit(cache=True, parallel=True)
def _compact(buffer, counts, offsets, partners):
    """Rows of the buffer into the compressed list, each row sorted by partner row (a deterministic
    order; insertion sort: rows hold a handful of partners)."""
    n = counts.shape[0]
    for i in prange(n):
        o = offsets[i]
        for k in range(counts[i]):
            value = buffer[i, k]
            pos = o + k
            while pos > o and partners[pos - 1] > value:
                partners[pos] = partners[pos - 1]
                pos -= 1
            partners[pos] = value


_buffer_width = [32]


def build_pairs(x: np.ndarray, radius: np.ndarray, ids: np.ndarray, clump: np.ndarray, cells: np.ndarray,
                cell_start: np.ndarray, dims: np.ndarray, skin: float) -> tuple[np.ndarray, np.ndarray]:
    """Verlet list of particles already in cell order (cells half the cutoff wide): pairs closer
    than r_i + r_j + skin [m], except pairs of members of one grain (`clump` ids, -1: free)."""
    n = len(radius)
    counts = np.zeros(n, np.int64)
    while True:
        buffer = np.empty((n, _buffer_width[0]), INDEX)
        _scan_pairs(x, radius, ids, clump, cells, cell_start, dims, skin, buffer, counts)
        needed = int(counts.max(initial=0))
        if needed <= _buffer_width[0]:
            break
        _buffer_width[0] = needed + 8
    offsets = np.zeros(n + 1, np.int64)
    np.cumsum(counts, out=offsets[1:])
    if n >= np.iinfo(INDEX).max or offsets[-1] >= np.iinfo(INDEX).max:
        raise ValueError(f"neighbour list: {n} particles with {offsets[-1]} pairs exceed the int32 index "
                         "(2^31 - 1); allowed: fewer particles per simulation")
    partners = np.empty(offsets[-1], INDEX)
    _compact(buffer, counts, offsets, partners)
    return offsets, partners


PAIR_BLOCK_TARGET = 2048  # rows per pair block: the partners of a row lie a few hundred rows away


def pair_block_rows(n: int) -> int:
    """Rows per block of the pair kernel for n particles (blocks are contiguous row ranges).

    Pairs whose two particles share a block add the partner's loads straight into its rows; only the
    pairs across blocks go through the reverse index. The count of blocks is a power of two (2, 4,
    ...) so that 2, 4, ... threads get equal shares, and it depends on n alone, never on the thread
    count, so the order of every sum and hence the result does not either."""
    if n < 2 * 512:
        return max(n, 1)
    blocks = 2
    while blocks * 2 * PAIR_BLOCK_TARGET <= n:
        blocks *= 2
    return -(-n // blocks)


@njit(cache=True)
def reverse_index(offsets, partners, n, block_rows):
    """For each particle, the pairs across pair blocks (of `block_rows` rows, `pair_block_rows`) in
    which it is the partner: (rev_offsets [n + 1], rev_slot [P]). Partner j's pairs take the slots
    rev_offsets[j] ... rev_offsets[j + 1] - 1, in pair order, and pair p sits in slot rev_slot[p]:
    the pair kernel writes the partner's load there, so that the gathering reads each particle's
    share as one contiguous run. rev_slot[p] is -1 for a pair inside one block (the kernel adds
    those loads to the partner directly). block_rows = 1 puts every pair in the reverse index."""
    rev_offsets = np.zeros(n + 1, np.int64)
    for i in range(n):
        for p in range(offsets[i], offsets[i + 1]):
            j = partners[p]
            if j // block_rows != i // block_rows:
                rev_offsets[j + 1] += 1
    for i in range(n):
        rev_offsets[i + 1] += rev_offsets[i]
    fill = rev_offsets[:-1].copy()
    rev_slot = np.empty(partners.shape[0], np.int32)
    for i in range(n):
        for p in range(offsets[i], offsets[i + 1]):
            j = partners[p]
            if j // block_rows != i // block_rows:
                rev_slot[p] = fill[j]
                fill[j] += 1
            else:
                rev_slot[p] = -1
    return rev_offsets, rev_slot


@njit(cache=True, parallel=True)
def transfer_history(old_row_of, offsets, partners, ids, old_offsets, old_partner_ids, old_hist, hist):
    """Copy each new pair's history from the old list, matched by owner row and partner id."""
    n = offsets.shape[0] - 1
    slots = hist.shape[1]
    for i in prange(n):
        o = old_row_of[i]
        for p in range(offsets[i], offsets[i + 1]):
            for s in range(slots):
                hist[p, s] = 0.0
            if o < 0:
                continue
            pid = ids[partners[p]]
            for q in range(old_offsets[o], old_offsets[o + 1]):
                if old_partner_ids[q] == pid:
                    for s in range(slots):
                        hist[p, s] = old_hist[q, s]
                    break
