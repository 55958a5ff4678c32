"""A segment's force error and its running-statistics sums in one compiled pass.

:func:`error_sums` is, for one observer's segment, what ``push_stream`` computes with numpy:
e = F̂ − F (n, 3), :func:`~scenarios.experiments.push_stream.error_columns` (|e_x|, |e_y|, |e_z|,
|e| as ``np.linalg.norm``: √((e_x² + e_y²) + e_z²)) and, per mask, the sums that
``ErrorStats.add_columns`` adds: Σ|·| and Σ|·|² of each column over the masked samples in numpy's
pairwise order (:func:`models.numpy_sum.pairwise_sum`, ``ndarray.sum`` of a contiguous row), their maxima (NaN
propagating, as ``ndarray.max``) and count. The same numbers bit for bit (tests/test_push_stream.py).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from models.numpy_sum import pairwise_sum

__all__ = ["error_sums"]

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
