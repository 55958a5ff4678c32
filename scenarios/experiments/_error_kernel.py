"""A segment's force error and its running-statistics sums in one compiled pass.

:func:`error_sums` is, for one observer's segment, what ``push_stream`` computes with numpy:
e = F̂ − F (n, 3), :func:`~scenarios.experiments.push_stream.error_columns` (|e_x|, |e_y|, |e_z|,
|e| as ``np.linalg.norm``: √((e_x² + e_y²) + e_z²)) and, per mask, the sums that
``ErrorStats.add_columns`` adds: Σ|·| and Σ|·|² of each column over the masked samples in numpy's
pairwise order (:func:`pairwise_sum`, ``ndarray.sum`` of a contiguous row), their maxima (NaN
propagating, as ``ndarray.max``) and count. The same numbers bit for bit (tests/test_push_stream.py).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["pairwise_sum", "error_sums"]

_BLOCK = 128   # numpy's PW_BLOCKSIZE: longer sums are split in halves


@numba.njit(cache=True, _nrt=False)
def _block_sum(a, lo, n):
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
    """Σ a[lo:lo + n] in numpy's order for a contiguous float64 sum: :func:`_block_sum` up to 128
    terms, longer sums split at n/2 rounded down to a multiple of 8 (left + right), recursively; the
    tree walked with explicit stacks (nodes (64, 3) int64 and partial (64,) float64 workspaces) since
    numba's on-disk cache does not keep a recursive function."""
    if n <= _BLOCK:
        return _block_sum(a, lo, n)
    top, filled = 0, 0
    nodes[0, 0], nodes[0, 1], nodes[0, 2] = lo, n, 0
    while top >= 0:
        start, m, visits = nodes[top, 0], nodes[top, 1], nodes[top, 2]
        if m <= _BLOCK:
            partial[filled] = _block_sum(a, start, m)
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


@numba.njit(cache=True)
def error_sums(estimate, truth, masks, err, cols, abs_sum, sq_sum, peak, count):
    """estimate (n, ≥3) N (the estimated wrench), truth (n, 3) N, masks (k, n) bool.

    Out: err (n, 3) = estimate[:, :3] − truth; cols (4, n) the error columns; per mask j, over its
    samples: abs_sum[j], sq_sum[j] (4,) the pairwise sums of the columns and of their squares,
    peak[j] (4,) their maxima, count[j] the number of samples (nothing else written when 0).
    """
    n = truth.shape[0]
    for i in range(n):
        e0 = estimate[i, 0] - truth[i, 0]
        e1 = estimate[i, 1] - truth[i, 1]
        e2 = estimate[i, 2] - truth[i, 2]
        err[i, 0], err[i, 1], err[i, 2] = e0, e1, e2
        cols[0, i], cols[1, i], cols[2, i] = abs(e0), abs(e1), abs(e2)
        cols[3, i] = math.sqrt((e0 * e0 + e1 * e1) + e2 * e2)
    packed = np.empty(n)
    nodes, partial = np.empty((64, 3), dtype=np.int64), np.empty(64)
    for j in range(masks.shape[0]):
        m = 0
        for i in range(n):
            if masks[j, i]:
                m += 1
        count[j] = m
        if m == 0:
            continue
        for c in range(4):
            k = 0
            top = 0.0
            for i in range(n):
                if masks[j, i]:
                    v = cols[c, i]
                    packed[k] = v
                    if k == 0 or (top == top and (v != v or v > top)):
                        top = v
                    k += 1
            abs_sum[j, c] = pairwise_sum(packed, 0, m, nodes, partial)
            for i in range(m):
                packed[i] = packed[i] * packed[i]
            sq_sum[j, c] = pairwise_sum(packed, 0, m, nodes, partial)
            peak[j, c] = top
