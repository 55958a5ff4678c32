"""Independent 3D reference for the twin's statics: a Kirchhoff rod solved with ``solve_bvp``.

Clamped at s = 0 (r = 0, d3 = e_z), free at s = L. State along s: position r, orientation
quaternion q (R = R(q), d3 = R e_z), internal force n and moment m (world frame; the action
of the part beyond s on the part before it). Balance and constitutive laws:

    n' = −f,   m' = −r' × n,   r' = (1 + n·d3/(EA))·d3,
    R' = R [κ]×,  κ = K⁻¹ Rᵀ m,  K = diag(EI, EI, GJ),   q' = ½ q ⊗ (0, κ),

with f = λ·g the distributed weight. Tip: n(L) = F, m(L) = M; a point wrench (Fp, Mp) at
s_p: n(s_p⁻) = n(s_p⁺) + Fp, m(s_p⁻) = m(s_p⁺) + Mp. The two spans are mapped onto [0, 1]
and solved as one 26-dimensional boundary-value problem.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_bvp


def _rot(q):   # (4, M) -> (M, 3, 3)
    w, x, y, z = q
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def _rhs(y, ei, gj, ea, f):
    q, n, m = y[3:7], y[7:10], y[10:13]
    rot = _rot(q / np.linalg.norm(q, axis=0))
    d3 = rot[:, :, 2].T                                        # (3, M)
    kap = np.einsum("mji,jm->im", rot, m) / np.array([ei, ei, gj])[:, None]
    dr = (1.0 + np.einsum("im,im->m", n, d3) / ea) * d3
    w, x, yy, z = q
    kx, ky, kz = kap
    dq = 0.5 * np.stack([-x * kx - yy * ky - z * kz, w * kx + yy * kz - z * ky,
                         w * ky + z * kx - x * kz, w * kz + x * ky - yy * kx])
    dn = -np.broadcast_to(f[:, None], n.shape)
    dm = -np.cross(dr, n, axis=0)
    return np.vstack([dr, dq, dn, dm])


def solve_rod(length, ei, gj, ea, *, line_weight=(0, 0, 0), tip=(0, 0, 0, 0, 0, 0),
              point=(0, 0, 0, 0, 0, 0), s_point=None, steps=4, tol=1e-9):
    """Tip position (3,) m and rotation (3, 3) of the clamped rod; loads SI, base frame.

    ``line_weight`` (3,) N/m, ``tip`` and ``point`` wrenches (6,) [N, N·m], ``s_point`` m
    (default L/2). Loads are ramped in ``steps`` continuation steps.
    """
    sp = 0.5 * length if s_point is None else s_point
    spans = np.array([sp, length - sp])
    f, ft, fp = (np.asarray(v, dtype=float) for v in (line_weight, tip, point))
    t = np.linspace(0.0, 1.0, 41)
    y = np.zeros((26, t.size))
    for k in range(2):
        y[13 * k + 2] = spans[0] * k + spans[k] * t
        y[13 * k + 3] = 1.0
    for scale in np.linspace(1.0 / steps, 1.0, steps):
        g, wt, wp = scale * f, scale * ft, scale * fp

        def ode(_, yy):
            return np.vstack([spans[k] * _rhs(yy[13 * k:13 * k + 13], ei, gj, ea, g) for k in range(2)])

        def bc(a, b):
            return np.concatenate([a[0:3], a[3:7] - [1, 0, 0, 0],
                                   a[13:16] - b[0:3], a[16:20] - b[3:7],
                                   b[7:10] - a[20:23] - wp[:3], b[10:13] - a[23:26] - wp[3:],
                                   b[20:23] - wt[:3], b[23:26] - wt[3:]])

        sol = solve_bvp(ode, bc, t, y, tol=tol, max_nodes=200000)
        if sol.status != 0:
            raise RuntimeError(f"solve_bvp: {sol.message}")
        t, y = sol.x, sol.y
    end = y[13:, -1]
    return end[:3], _rot((end[3:7] / np.linalg.norm(end[3:7]))[:, None])[0]
