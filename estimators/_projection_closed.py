"""Closed forms of eq 31 for a diagonal Se (the common priors), batched.

With x = F − Wse the problem is min xᵀ Se x s.t. J x = r, r = τ̂e − J Wse. Split x into the
free components U (weight 0) and the weighted ones P (weight s_P > 0):

* |U| = m (as many free components as equations; the "force" and IFS priors):
  x_P = 0 and J_U x_U = r, a square solve (Cramer's rule);
* |U| = m − 1 = 2 (the paper's prior, free Fx, Fz): with u = c₁ × c₂ ⟂ range(J_U),
  only uᵀ J_P x_P = uᵀ r constrains x_P, so x_P = S_P⁻¹ a (uᵀr)/(aᵀ S_P⁻¹ a), a = J_Pᵀ u,
  and x_U solves the remaining 2×2 normal equations exactly.

``solve`` returns the wrench and a mask of the samples where these forms are ill-posed
(a rank-deficient J_U, or a prior the null space cannot satisfy); the caller sends
those to the regularised KKT solve.
"""

from __future__ import annotations

import numpy as np

__all__ = ["applicable", "solve"]

_EPS = 1e-10


def applicable(prior, m: int) -> bool:
    """True if ``prior`` (Se diagonal, non-negative) and m rows have a closed form here."""
    se = prior.selection
    if np.count_nonzero(se - np.diag(np.diag(se))) or np.any(np.diag(se) < 0):
        return False
    k = int(np.sum(np.diag(se) == 0))
    return (k == m and m in (2, 3)) or (m == 3 and k == 2)


def _dot(a, b):
    return np.einsum("...i,...i->...", a, b)


def solve(js: np.ndarray, ts: np.ndarray, prior) -> tuple[np.ndarray, np.ndarray]:
    """js (..., m, 6) row-scaled J_epᵀ, ts (..., m) scaled τ̂e → F̂e (..., 6), bad mask (...)."""
    s = np.diag(prior.selection)
    w = prior.target
    free, weighted = np.flatnonzero(s == 0), np.flatnonzero(s > 0)
    m = js.shape[-2]
    r = ts - np.einsum("...ij,j->...i", js, w)
    c = [js[..., :, i] for i in free]
    x = np.zeros(js.shape[:-2] + (6,))
    if len(free) == m:
        if m == 3:
            c23 = np.cross(c[1], c[2])
            det = _dot(c[0], c23)
            scale = np.linalg.norm(c[0], axis=-1) * np.linalg.norm(c23, axis=-1)
            bad = ~(np.abs(det) > _EPS * scale)
            det = np.where(bad, 1.0, det)
            x[..., free[0]] = _dot(r, c23) / det
            x[..., free[1]] = _dot(c[0], np.cross(r, c[2])) / det
            x[..., free[2]] = _dot(c[0], np.cross(c[1], r)) / det
        else:
            det = c[0][..., 0] * c[1][..., 1] - c[0][..., 1] * c[1][..., 0]
            scale = np.linalg.norm(c[0], axis=-1) * np.linalg.norm(c[1], axis=-1)
            bad = ~(np.abs(det) > _EPS * scale)
            det = np.where(bad, 1.0, det)
            x[..., free[0]] = (r[..., 0] * c[1][..., 1] - r[..., 1] * c[1][..., 0]) / det
            x[..., free[1]] = (c[0][..., 0] * r[..., 1] - c[0][..., 1] * r[..., 0]) / det
        return x + w, bad
    u = np.cross(c[0], c[1])  # ⟂ range(J_U)
    jp = js[..., :, weighted]
    a = np.einsum("...ip,...i->...p", jp, u)
    sinv = 1.0 / s[weighted]
    denom = np.sum(sinv * a * a, axis=-1)
    uu = _dot(u, u)
    bad = ~((uu > _EPS * _dot(c[0], c[0]) * _dot(c[1], c[1])) & (denom > _EPS * uu * sinv.max()))
    xp = sinv * a * (_dot(u, r) / np.where(bad, 1.0, denom))[..., None]
    res = r - np.einsum("...ip,...p->...i", jp, xp)
    g11, g12, g22 = _dot(c[0], c[0]), _dot(c[0], c[1]), _dot(c[1], c[1])
    b1, b2 = _dot(c[0], res), _dot(c[1], res)
    det = np.where(bad, 1.0, g11 * g22 - g12 * g12)
    x[..., free[0]] = (g22 * b1 - g12 * b2) / det
    x[..., free[1]] = (g11 * b2 - g12 * b1) / det
    x[..., weighted] = xp
    return x + w, bad

