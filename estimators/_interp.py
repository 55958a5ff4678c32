"""``np.interp`` of several columns at once, compiled: the same numbers, one pass over the times.

:func:`interp_columns` (times (S,), xp (N,), fp (N, K)) → (S, K) equals
``np.stack([np.interp(times, xp, fp[:, k]) for k in range(K)], axis=1)`` bit for bit:
numpy's arithmetic (slope (fp[j+1] − fp[j]) / (xp[j+1] − xp[j]) once per interval, value
slope·(x − xp[j]) + fp[j], the other end if that is NaN, fp[j] at x = xp[j], the end values
outside [xp[0], xp[-1]], NaN for a NaN time), with the interval found by a pointer that moves
forward for increasing times (a binary search only when a time goes back). The simulated Lc's forcing at the RK4's
stage times (:mod:`estimators.lc_simulated`) was 9 such interpolations of ~10⁵ times each,
plus their stacking.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["interp_columns"]


def interp_columns(times, xp, fp) -> np.ndarray:
    """(S, K) linear interpolation of the columns of fp (N, K) at times (S,), xp (N,) increasing."""
    t = np.ascontiguousarray(times, dtype=float)
    x = np.ascontiguousarray(xp, dtype=float)
    f = np.ascontiguousarray(fp, dtype=float)
    if t.ndim != 1 or x.ndim != 1 or f.ndim != 2 or f.shape[0] != x.size or x.size == 0:
        raise ValueError(f"interp_columns: times (S,), xp (N,) and fp (N, K) expected, got {t.shape}, {x.shape}, "
                         f"{f.shape}")
    if not np.all(np.diff(x) >= 0.0):   # NaN fails too
        raise ValueError("interp_columns: xp must be non-decreasing and free of NaN (as np.interp assumes)")
    # a column of +0.0 throughout interpolates to +0.0 at every time but NaN (slope 0,
    # 0·(x − xp[j]) + 0): left as zeros
    zero = np.all(f == 0.0, axis=0) & ~np.signbit(f).any(axis=0) & ~np.isnan(t).any()
    live = np.flatnonzero(~zero)
    out = np.zeros((t.size, f.shape[1]))
    if live.size:
        _interp_into(t, x, f, live, np.empty((max(x.size - 1, 0), f.shape[1])), out)
    return out


@njit(cache=True, error_model="numpy", _nrt=False)
def _search(x, xp, j):
    """j with xp[j] <= x < xp[j + 1] (numpy's binary_search_with_guess): −1 below xp[0], N above
    xp[-1], N − 1 at xp[-1]; ``j`` a guess (the previous time's interval)."""
    n = xp.size
    if x < xp[0]:
        return -1
    if x > xp[n - 1]:
        return n
    if x == xp[n - 1]:
        return n - 1
    if j < 0 or j >= n - 1 or x < xp[j]:   # back (or no guess): bisect
        lo, hi = 0, n - 1                   # xp[lo] <= x < xp[hi]
        while hi - lo > 1:
            mid = (lo + hi) >> 1
            if xp[mid] <= x:
                lo = mid
            else:
                hi = mid
        return lo
    while xp[j + 1] <= x:                   # forward: x < xp[n - 1] stops it
        j += 1
    return j


@njit(cache=True, error_model="numpy", _nrt=False)
def _interp_into(t, xp, fp, live, slopes, out):
    """out[:, live] (S, K) at the times t (S,) (the other columns untouched); slopes (N − 1, K):
    workspace for each interval's slope (numpy's own expression, computed once per interval as
    np.interp does for N <= S)."""
    n = xp.size
    for j in range(n - 1):
        for c in live:
            slopes[j, c] = (fp[j + 1, c] - fp[j, c]) / (xp[j + 1] - xp[j])
    j = 0
    for i in range(t.size):
        x = t[i]
        if n == 1:                          # one knot: fp[0] at every time, NaN included (numpy's branch)
            for c in live:
                out[i, c] = fp[0, c]
            continue
        if x != x:                          # NaN time: NaN
            for c in live:
                out[i, c] = x
            continue
        j = _search(x, xp, j)
        if j < 0:
            for c in live:
                out[i, c] = fp[0, c]
            j = 0
        elif j >= n - 1:
            for c in live:
                out[i, c] = fp[n - 1, c]
            j = n - 2
        elif xp[j] == x:
            for c in live:
                out[i, c] = fp[j, c]
        else:
            for c in live:
                slope = slopes[j, c]
                v = slope * (x - xp[j]) + fp[j, c]
                if v != v:                  # NaN from one end: try the other (numpy's order)
                    v = slope * (x - xp[j + 1]) + fp[j + 1, c]
                    if v != v and fp[j, c] == fp[j + 1, c]:
                        v = fp[j, c]
                out[i, c] = v
