"""Compiled row solve of the cable step: projected Gauss–Seidel, then an exact active-set polish.

Rows per active cable j, in order: rope φ_j (weight hung), line friction (line_wrap > 0), hole
frictions k = 0..n−1 (μ > 0); x[j] = [φ, f_line, f_0..f_{n−1}] (N). Columns: the partial tendons
L_0..L_{n−1} of each active cable (col0[j] = L_0); a row on hole k acts on column col0[j] + k,
rope and line on col0[j]. vel (cols,) = l̇_free + A·x, the cable speeds after the step.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["solve_rows", "gauge"]


@numba.njit(cache=True, _nrt=False)
def gauge(pull, mass, g, h, vel0, v00, phi):
    """Gauge tension T_g = pull + m(g + (l̇_0' − l̇_0)/h) − φ, N."""
    return pull + mass * (g + (vel0 - v00) / h) - phi


@numba.njit(cache=True, _nrt=False)
def _add(vel, amat, a, d):
    for b in range(vel.shape[0]):
        vel[b] += amat[b, a] * d


@numba.njit(cache=True)
def _rows(act, n, wraps, mu, line_wrap, mass, col0):
    """Row cable rj, kind rt (0 rope, 1 line, 2 + k hole k), column rc and e^{μη} per row."""
    rj = np.empty(3 * (n + 2), dtype=np.int64)
    rt = np.empty(3 * (n + 2), dtype=np.int64)
    nr = 0
    for j in range(3):
        if not act[j]:
            continue
        if mass[j] > 0.0:
            rj[nr], rt[nr] = j, 0
            nr += 1
        if mu > 0.0 and line_wrap > 0.0:
            rj[nr], rt[nr] = j, 1
            nr += 1
        if mu > 0.0:
            for k in range(n):
                rj[nr], rt[nr] = j, 2 + k
                nr += 1
    rc = np.empty(nr, dtype=np.int64)
    ec = np.ones(nr)
    for r in range(nr):
        rc[r] = col0[rj[r]] + (rt[r] - 2 if rt[r] >= 2 else 0)
        if rt[r] == 1:
            ec[r] = math.exp(mu * line_wrap)
        elif rt[r] >= 2:
            ec[r] = math.exp(mu * wraps[rj[r], rt[r] - 2])
    return rj[:nr], rt[:nr], rc, ec


@numba.njit(cache=True)
def solve_rows(act, n, wraps, mu, line_wrap, pull, mass, g, h, amat, vel, v0, col0, x, sweeps, tol):
    """Solve the rows in place (x, vel); returns the sweeps used.

    Rope: T_g ≥ 0, φ ≤ 0, φ·T_g = 0. Friction row with upstream tension T:
    f ∈ [T(1 − e^{μη}), T(1 − e^{−μη})], l̇ = 0 inside (stick), f on the bound opposing l̇ (slip).
    """
    rj, rt, rc, ec = _rows(act, n, wraps, mu, line_wrap, mass, col0)
    nr = rj.shape[0]
    xr = np.empty(nr)
    for r in range(nr):                                  # warm start: last step's x
        xr[r] = x[rj[r], rt[r]]
        _add(vel, amat, rc[r], xr[r])
    used, t = 0, 0.0
    for sweep in range(sweeps):
        used = sweep + 1
        change, scale = 0.0, 1.0
        for r in range(nr):
            j, a = rj[r], rc[r]
            if r == 0 or rj[r - 1] != j:
                t = gauge(pull[j], mass[j], g, h, vel[col0[j]], v0[col0[j]], x[j, 0])
            if rt[r] == 0:                               # rope release
                den = 1.0 - mass[j] / h * amat[a, a]
                new = min(0.0, xr[r] + t / den)
                t = max(t - den * (new - xr[r]), 0.0)
            else:                                        # friction: T_next ∈ [T e^{−μη}, T e^{μη}]
                new = min(max(xr[r] - vel[a] / amat[a, a], t * (1.0 - ec[r])), t * (1.0 - 1.0 / ec[r]))
                t -= new
            d = new - xr[r]
            if d != 0.0:
                xr[r] = new
                x[j, rt[r]] = new
                _add(vel, amat, a, d)
                change = max(change, abs(d))
            scale = max(scale, t)
        if change <= tol * scale:
            break
        if sweep % 4 == 3 and _polish(rj, rt, rc, ec, xr, x, vel, v0, amat, col0, pull, mass, g, h):
            break
    return used


@numba.njit(cache=True)
def _polish(rj, rt, rc, ec, xr, x, vel, v0, amat, col0, pull, mass, g, h):
    """Solve exactly for the active set of the current iterate; keep the result if consistent.

    Free friction rows: (l̇_free + A x)_r = 0. Rows on a bound b: x_r = b·T_up(x) with
    T_up = T_g(x) − Σ_{earlier friction rows of the cable} x_s; taut rope: φ = 0; slack rope:
    T_g(x) = 0 (T_g linear in x through l̈_0).
    """
    nr = rj.shape[0]
    vfree = vel.copy()
    for r in range(nr):
        _add(vfree, amat, rc[r], -xr[r])
    status = np.zeros(nr, dtype=np.int64)                # 0 free / taut, +1 upper, −1 lower bound, 2 slack
    t = 0.0
    for r in range(nr):
        j = rj[r]
        if r == 0 or rj[r - 1] != j:
            t = gauge(pull[j], mass[j], g, h, vel[col0[j]], v0[col0[j]], x[j, 0])
        if rt[r] == 0:
            status[r] = 2 if xr[r] < 0.0 else 0
            t = max(t, 0.0)
            continue
        band = 1e-9 * (1.0 + abs(t))
        if xr[r] >= t * (1.0 - 1.0 / ec[r]) - band:
            status[r] = 1
        elif xr[r] <= t * (1.0 - ec[r]) + band:
            status[r] = -1
        t -= xr[r]
    mat = np.zeros((nr, nr))
    rhs = np.zeros(nr)
    for r in range(nr):
        j, a0 = rj[r], col0[rj[r]]
        if status[r] == 0:
            if rt[r] == 0:
                mat[r, r] = 1.0
            else:
                for s in range(nr):
                    mat[r, s] = amat[rc[r], rc[s]]
                rhs[r] = -vfree[rc[r]]
            continue
        cg = 1.0 if rt[r] == 0 else (1.0 - 1.0 / ec[r] if status[r] == 1 else 1.0 - ec[r])
        rhs[r] = -cg * (pull[j] + mass[j] * (g + (vfree[a0] - v0[a0]) / h))
        for s in range(nr):
            mat[r, s] += cg * mass[j] / h * amat[a0, rc[s]]
            if rj[s] == j and (rt[s] == 0 or s < r):
                mat[r, s] -= cg
        if rt[r] != 0:
            mat[r, r] -= 1.0
    sol = np.linalg.solve(mat, rhs)
    tv = vfree.copy()
    for r in range(nr):
        _add(tv, amat, rc[r], sol[r])
    for r in range(nr):                                  # is the active set consistent?
        j = rj[r]
        if r == 0 or rj[r - 1] != j:
            t = gauge(pull[j], mass[j], g, h, tv[col0[j]], v0[col0[j]], sol[r] if rt[r] == 0 else 0.0)
        tol = 1e-9 * (1.0 + abs(t))
        if rt[r] == 0:
            if sol[r] > tol or t < -tol:
                return False
            t = max(t, 0.0)
            continue
        if sol[r] > t * (1.0 - 1.0 / ec[r]) + tol or sol[r] < t * (1.0 - ec[r]) - tol:
            return False
        v = tv[rc[r]]
        if (status[r] == 1 and v > 1e-12) or (status[r] == -1 and v < -1e-12):
            return False
        t -= sol[r]
    for r in range(nr):
        xr[r] = sol[r]
        x[rj[r], rt[r]] = sol[r]
    vel[:] = tv
    return True
