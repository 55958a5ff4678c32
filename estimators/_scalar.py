"""One-pose kernels in Python floats: K(q) and the observers' ``update`` fast path.

For a single sample numpy's per-call overhead (~1 µs per (3,) operation) dominates the
arithmetic, so K (``AnalyticModel.stiffness_force`` at one q), eq 33 and the EFOGM drift
are evaluated here on floats; batches use the vectorised model methods. Both evaluate the
same sums (agreement to rounding: tests/test_fast_paths.py, tests/test_observers.py).
"""

from __future__ import annotations

import math

from ._dynamics import friction_scalar
from .kinematics import CABLE_PHASES

__all__ = ["stiffness", "static_tau", "drift"]

_PHASES = tuple(CABLE_PHASES.tolist())


def stiffness(model, b: float, g: float, lc: float) -> list[float]:
    """K = ∇V of one pose (eq 15 corrected, see ``AnalyticModel.stiffness_force``), 3 floats:
    K_β = I_p E(β) β/L0 + Σ Es I_s [β/L_j + d β² cos α_j/(2L_j²)], K_γ = −Σ Es I_s d β³ sin α_j/(2L_j²),
    K_L = −Σ Es I_s β²/(2L_j²) + E A_p (Lc − L0)/L0, L_j = Lc − d β cos α_j (eq 4)."""
    e = model.modulus.scalar(b)[0]
    d, esis = model._d, model._esis
    kb, kg, kl = model._ip_l0 * e * b, 0.0, 0.0
    for phi in _PHASES:
        ca, sa = math.cos(g - phi), math.sin(g - phi)
        lj = lc - d * b * ca
        t = esis * b * b / (2 * lj * lj)
        kb += esis * b / lj + t * d * ca
        kg -= t * d * b * sa
        kl -= t
    return [kb, kg, kl + model._ka * (lc - model._l0)]


def _static(model, q, f, d):
    k = stiffness(model, *q)
    # eq 33 (sign per discrepancy 2): τ̂e = K(q) − D(q) F
    return [k[i] - (d[3 * i] * f[0] + d[3 * i + 1] * f[1] + d[3 * i + 2] * f[2]) for i in range(3)]


def static_tau(model, q, tensions) -> list[float]:
    """τ̂e = K(q) − D(q) F, 3 floats; q [β rad, γ rad, Lc m], tensions F (3,) N as floats."""
    return _static(model, q, tensions, model._routing.rows(*q))


def drift(model, q, qd, tensions, friction: bool) -> tuple[list[float], list[float]]:
    """p = M q̇ (eq 34) and u = Cᵀq̇ − K − Q_f + D F (discrepancy 5), 3 floats each.

    q, qd, tensions: 3 floats each (rad, rad, m; per second; N). friction: include Q_f
    (capstan loss of the total tensions F + m_j g, as ``AnalyticModel.friction_force``).
    """
    b, g, lc = q
    d = model._routing.rows(b, g, lc)
    p, rate = model._inertia.momentum_and_rate(b, g, lc, *qd)
    tau = _static(model, q, tensions, d)
    u = [r - t for r, t in zip(rate, tau)]
    if friction and model.friction_coefficient != 0.0:
        f_tot = [t + w for t, w in zip(tensions, model._weight_list)]
        u = [x - y for x, y in zip(u, friction_scalar(model, q, qd, f_tot, d))]
    return p, u
