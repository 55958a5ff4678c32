"""Compiled tip terms of the one-pose model (numba, cached on disk): J_ep (eq 2–3) and J_epᵀ Fe,
with the series of (x − sin x)/x³ they share with the chord routing of :mod:`estimators._kernels`
(which re-exports them; the reference tests are in tests/test_fast_paths.py and
tests/test_rhs_pieces.py)."""

from __future__ import annotations

import math

from numba import njit

from .kinematics import _S1_COEF

__all__ = ["jacobian", "jacobian_cs", "wrench_force"]


@njit(cache=True, error_model="numpy", _nrt=False)
def _sinc(x):
    return math.sin(x) / x if x != 0.0 else 1.0


@njit(cache=True, error_model="numpy", _nrt=False)
def _s1(x):
    """(x − sin x)/x³; Σ_k (−1)^k x^{2k}/(2k+3)! (k ≤ 9) for |x| < 1, as kinematics._s1_s."""
    if abs(x) >= 1.0:
        return (x - math.sin(x)) / x ** 3
    x2, acc = x * x, 0.0
    for c in _S1_COEF:
        acc = acc * x2 + c
    return acc


@njit(cache=True, error_model="numpy", _nrt=False)
def jacobian(b, trig, lc):
    """J_ep (6, 3) of eq 2–3 as an 18-tuple, row-major (as kinematics._jacobian_scalar);
    trig: :func:`cable_trig` of γ."""
    return jacobian_cs(b, trig[6], trig[7], lc)


@njit(cache=True, error_model="numpy", inline="always")
def jacobian_cs(b, cg, sg, lc):
    """:func:`jacobian` from cos γ, sin γ (18-tuple, row-major)."""
    sb, shb = math.sin(b), math.sin(0.5 * b)
    sinc_b = sb / b if b != 0.0 else 1.0
    sh = shb / (0.5 * b) if b != 0.0 else 1.0
    f1 = 0.5 * b * sh * sh
    df1 = sinc_b - 0.5 * sh * sh
    df2 = b * _s1(b) - f1
    vb = 2 * shb ** 2
    return (lc * df1 * cg, -lc * f1 * sg, f1 * cg, lc * df1 * sg, lc * f1 * cg, f1 * sg,
            lc * df2, 0.0, sinc_b, -sg, -sb * cg, 0.0, cg, -sb * sg, 0.0, 0.0, vb, 0.0)


@njit(cache=True, error_model="numpy", _nrt=False)
def wrench_force(b, trig, lc, wrench):
    """J_epᵀ Fe (3-tuple) for a tip wrench Fe (6,) = Σ_k Fe_k J_ep[k, :] summed over k in order,
    J_ep as :func:`jacobian`; the rows k with Fe_k = 0 are skipped (their terms ±0 leave a sum
    begun at +0.0 as it is: the same numbers), the series of (β − sin β)/β³ only for Fe_2 ≠ 0."""
    cg, sg = trig[6], trig[7]
    sb, shb = math.sin(b), math.sin(0.5 * b)
    sinc_b = sb / b if b != 0.0 else 1.0
    sh = shb / (0.5 * b) if b != 0.0 else 1.0
    f1 = 0.5 * b * sh * sh
    a0 = a1 = a2 = 0.0
    w = wrench[0]
    if w != 0.0:
        df1 = sinc_b - 0.5 * sh * sh
        a0, a1, a2 = a0 + w * (lc * df1 * cg), a1 + w * (-lc * f1 * sg), a2 + w * (f1 * cg)
    w = wrench[1]
    if w != 0.0:
        df1 = sinc_b - 0.5 * sh * sh
        a0, a1, a2 = a0 + w * (lc * df1 * sg), a1 + w * (lc * f1 * cg), a2 + w * (f1 * sg)
    w = wrench[2]
    if w != 0.0:
        df2 = b * _s1(b) - f1
        a0, a1, a2 = a0 + w * (lc * df2), a1 + w * 0.0, a2 + w * sinc_b
    w = wrench[3]
    if w != 0.0:
        a0, a1, a2 = a0 + w * -sg, a1 + w * (-sb * cg), a2 + w * 0.0
    w = wrench[4]
    if w != 0.0:
        a0, a1, a2 = a0 + w * cg, a1 + w * (-sb * sg), a2 + w * 0.0
    w = wrench[5]
    if w != 0.0:
        a0, a1, a2 = a0 + w * 0.0, a1 + w * (2 * shb ** 2), a2 + w * 0.0
    return a0, a1, a2
