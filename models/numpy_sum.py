"""Sums in numpy's order, compiled: Σ a[lo:lo + n] as ``ndarray.sum`` adds a float64 row.

numpy sums pairwise (``PW_BLOCKSIZE`` = 128): up to 128 terms in one block (below 8 in turn from
0.0, else 8 interleaved partial sums added as a tree, ((r0 + r1) + (r2 + r3)) + ((r4 + r5) +
(r6 + r7)), then the remainder in turn), longer rows split at n/2 rounded down to a multiple of 8,
left + right, recursively. Compiled code that must give numpy's numbers bit for bit (the twin's
Lc, SAFE's Lc, the push scores) calls these. Infrastructure, not physics: the twin and the
estimators both use it.
"""

from __future__ import annotations

import numba

__all__ = ["BLOCK", "block_sum", "pairwise_sum"]

BLOCK = 128   # numpy's PW_BLOCKSIZE: longer sums are split in halves


@numba.njit(cache=True, _nrt=False)
def block_sum(a, lo, n):
    """Σ a[lo:lo + n], n <= 128, in numpy's order: below 8 terms in turn from 0.0, else 8 interleaved
    partial sums added as a tree, then the remainder in turn."""
    if n < 8:
        s = 0.0
        for i in range(lo, lo + n):
            s += a[i]
        return s
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = lo + 8
    end = lo + n - n % 8
    while i < end:
        r0 += a[i]
        r1 += a[i + 1]
        r2 += a[i + 2]
        r3 += a[i + 3]
        r4 += a[i + 4]
        r5 += a[i + 5]
        r6 += a[i + 6]
        r7 += a[i + 7]
        i += 8
    s = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < lo + n:
        s += a[i]
        i += 1
    return s


@numba.njit(cache=True, _nrt=False)
def pairwise_sum(a, lo, n, nodes, partial):
    """Σ a[lo:lo + n] in numpy's order for a contiguous float64 sum: :func:`block_sum` up to 128
    terms, longer sums split at n/2 rounded down to a multiple of 8 (left + right), recursively; the
    tree walked with explicit stacks (nodes (64, 3) int64 and partial (64,) float64 workspaces) since
    numba's on-disk cache does not keep a recursive function."""
    if n <= BLOCK:
        return block_sum(a, lo, n)
    top, filled = 0, 0
    nodes[0, 0], nodes[0, 1], nodes[0, 2] = lo, n, 0
    while top >= 0:
        start, m, visits = nodes[top, 0], nodes[top, 1], nodes[top, 2]
        if m <= BLOCK:
            partial[filled] = block_sum(a, start, m)
            filled += 1
            top -= 1
            continue
        half = m // 2
        half -= half % 8
        if visits < 2:                       # the left child, then the right one
            nodes[top, 2] = visits + 1
            top += 1
            nodes[top, 0] = start if visits == 0 else start + half
            nodes[top, 1] = half if visits == 0 else m - half
            nodes[top, 2] = 0
        else:                                # both children summed: left + right
            partial[filled - 2] = partial[filled - 2] + partial[filled - 1]
            filled -= 1
            top -= 1
    return partial[0]
