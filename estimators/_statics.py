"""Static equilibrium K(q) = D(q) F + J_epᵀ(q) Fe, solved in coordinates that are regular at β = 0.

At β = 0 the γ-row of every generalized force vanishes like β (∂/∂γ of a function that is
smooth in the bending vector (u, v) = β (cos γ, sin γ)). Dividing that row by β gives the
"reduced" generalized force r̃ = (r_β, r_γ/β, r_L), and (Q_u, Q_v) = rotation(γ)·(r_β, r_γ/β)
is the force conjugate to (u, v). The γ-row is evaluated at β_eff = ±max(|β|, 1e-150), where
the closed forms are exact, so r_γ/β is its limit at β = 0 to rounding. Eq 30 (tensions from
r̃) is :meth:`estimators._routing.Routing.tensions`; K and D come from the model, so both
routings (arc, chord) are solved by the same code.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import root

from .errors import BETA_LIMIT, NoEquilibrium

__all__ = ["BETA_EFF", "reduced_residual", "solve_equilibrium"]

BETA_EFF = 1e-150


def _with_beta_eff(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    b = q[..., 0]
    be = np.where(np.abs(b) < BETA_EFF, np.where(b < 0, -BETA_EFF, BETA_EFF), b)
    qe = q.copy()
    qe[..., 0] = be
    return qe, be


def reduced_residual(model, q, tensions_total, wrench) -> np.ndarray:
    """r̃ = K − D F − J_epᵀ Fe with the γ-row divided by β; (..., 3) [N·m, N·m, N].

    tensions_total: (..., 3) N, all cable tensions (incl. hanging weights).
    wrench: (..., 6) or None.
    """
    qe, be = _with_beta_eff(np.asarray(q, dtype=float))
    r = model._stiffness(qe) - np.einsum("...ij,...j->...i", model._actuation(qe), tensions_total)
    if wrench is not None:
        r = r - np.einsum("...ki,...k->...i", model._jacobian(qe), wrench)
    r[..., 1] /= be
    return r


def solve_equilibrium(model, tensions_total, wrench, q0) -> np.ndarray:
    """q (3,) with r̃(q) = 0, by MINPACK hybrid Powell in x = [β cγ, β sγ, Lc − L0].

    The residual is scaled by the linear stiffnesses (k_b for bending, k_a axially) so x and
    the residual are O(rad, m) and the Jacobian is ~identity. Raises :class:`NoEquilibrium`
    (a RuntimeError) if no root is found to 1e-10 of the scaled residual (e.g. a load inside a
    jump of E(β)), or if the root lies outside the physical domain Lc > 0, β ≤ π (BETA_LIMIT).
    """
    p = model.params
    l0, d = p.length, p.pitch_radius
    kb = (p.backbone_youngs_modulus * p.backbone_second_moment
          + 3 * p.cable_youngs_modulus * p.cable_second_moment) / l0
    ka = p.backbone_youngs_modulus * p.backbone_area / l0
    f = np.asarray(tensions_total, dtype=float)

    def q_of(x):
        return np.array([math.hypot(x[0], x[1]), math.atan2(x[1], x[0]), l0 + x[2]])

    def fun(x):
        q = q_of(x)
        r = reduced_residual(model, q, f, wrench)
        c, s = math.cos(q[1]), math.sin(q[1])
        return np.array([(c * r[0] - s * r[1]) / kb, (s * r[0] + c * r[1]) / kb, r[2] / ka])

    phi = 2 * np.pi * np.arange(3) / 3
    w = np.zeros(6) if wrench is None else wrench
    linear = np.array([(d * f @ np.cos(phi) + l0 / 2 * w[0] + w[4]) / kb,
                       (d * f @ np.sin(phi) + l0 / 2 * w[1] - w[3]) / kb,
                       (w[2] - f.sum()) / ka])
    starts = [linear] if q0 is None else [
        np.array([q0[0] * math.cos(q0[1]), q0[0] * math.sin(q0[1]), q0[2] - l0]), linear]
    best = None
    for x0 in starts:
        sol = root(fun, x0, method="hybr", options={"xtol": 1e-14})
        res = float(np.max(np.abs(fun(sol.x))))
        if best is None or res < best[1]:
            best = (sol.x, res)
        if res <= 1e-10:
            break
    load = f"total tensions {np.array2string(f, precision=4)} N" + (
        "" if wrench is None else f", wrench {np.array2string(np.asarray(wrench), precision=4)}")
    if best[1] > 1e-10:
        raise NoEquilibrium(f"no static equilibrium found (scaled residual {best[1]:.3g}); the load may "
                            "fall inside a jump of the modulus law or beyond a softening limit", load)
    q = q_of(best[0])
    if not q[2] > 0.0 or q[0] > BETA_LIMIT:
        raise NoEquilibrium(f"the static solution beta = {q[0]:.4g} rad, Lc = {q[2]:.4g} m is outside the "
                            f"physical domain Lc > 0, beta <= {BETA_LIMIT:.4g} rad", load)
    if q[0] == 0.0:
        q[1] = 0.0
    return q
