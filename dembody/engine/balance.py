"""Load balance of parallel loops whose work clusters in index.

Particles are sorted by cell, so those near a mesh or a wall sit in a few contiguous index ranges,
and numba's prange gives each thread one contiguous range: one thread would get all their work.
Loops that are uneven in this way run over blocks of BALANCE_BLOCK particles, taken in the order
k -> (k * stride) mod n_blocks with a stride coprime to the block count (a permutation that spreads
any index range over all threads). Each particle still writes only its own rows, so the results do
not depend on the order or the thread count.
"""

from __future__ import annotations

from numba import njit

BALANCE_BLOCK = 16   # particles per block: small against a cluster of mesh contacts, large against a cache line


@njit(cache=True)
def spread_stride(n_blocks):
    """Odd stride near 0.618 n_blocks (the golden section spreads consecutive k farthest) coprime to
    n_blocks, so that k -> (k * stride) mod n_blocks permutes 0 ... n_blocks - 1."""
    s = max(1, int(0.6180339887498949 * n_blocks)) | 1
    while True:
        a, b = s, n_blocks
        while b:
            a, b = b, a % b
        if a == 1:
            return s
        s += 2
