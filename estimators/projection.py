"""Wrench from generalized force by null-space projection with a priori knowledge (eq 31).

Given τ̂e (3,) and J = J_epᵀ (3, 6), eq 31 picks, among all wrenches with J F = τ̂e,
the one closest to the prior Wse in the Se-weighted norm:

    F̂e = J⁺τ̂e + N η,  N = I − J⁺J,  Ω = Nᵀ Se N,  η = Ω⁺ Nᵀ Se (Wse − J⁺τ̂e).

That is the equality-constrained least-squares problem

    min ½ (F − Wse)ᵀ Se (F − Wse)   s.t.   J F = τ̂e,

solved in closed form for diagonal priors with two or three free components (the paper's,
"no moments", IFS: :mod:`estimators._projection_closed`), otherwise — and for samples where
the closed form is ill-posed — by its KKT system, one LAPACK gesv per sample (a single
sample always takes this route: it is cheaper than numpy's per-call overhead of the
closed form). The KKT matrix is solved as it is first (exact, so single and batched
results agree to rounding); only where it is singular do two regularisations make it
well defined (docs/model.md, "Null-space projection"):

* each row of J (and of τ̂e) is scaled by its norm. The γ row of J_epᵀ and τ̂e both
  vanish like β as β → 0; scaling keeps their ratio, so poses near β = 0 are ordinary.
  A row whose norm is below ``ROW_FLOOR`` times the largest (β = 0 exactly: γ is
  undefined) carries no information and is dropped (a zero row, zero right-hand side);
* ``delta`` (added to Se) and ``rho`` (on the multipliers), both 1e-12 by default, turn a
  rank-deficient KKT matrix (a dropped row, or a prior that leaves part of the null
  space unweighted) into the minimum-norm answer instead of an exception.

``project_reference`` is eq 31 written literally with ``np.linalg.pinv``: the slow
reference the fast path is tested against.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import lapack

from . import _projection_closed as _closed

__all__ = ["Prior", "PAPER_PRIOR", "project_wrench", "project_reference"]

ROW_FLOOR = 1e-13


def _as_prior_arrays(selection, target) -> tuple[np.ndarray, np.ndarray]:
    se = np.asarray(selection, dtype=float)
    if se.shape == (6,):
        se = np.diag(se)
    if se.shape != (6, 6):
        raise ValueError(f"Se must have shape (6,) (a diagonal) or (6, 6), got {se.shape}")
    wse = np.asarray(target, dtype=float)
    if wse.shape != (6,):
        raise ValueError(f"Wse must have shape (6,), got {wse.shape}")
    if not (np.all(np.isfinite(se)) and np.all(np.isfinite(wse))):
        raise ValueError("Se and Wse must be finite")
    if not np.allclose(se, se.T, rtol=0, atol=1e-12 * max(1.0, np.abs(se).max())):
        raise ValueError("Se must be symmetric")
    if np.linalg.eigvalsh(se).min() < -1e-12 * max(1.0, np.abs(se).max()):
        raise ValueError("Se must be positive semi-definite")
    return se, wse


@dataclass(frozen=True)
class Prior:
    """A priori wrench knowledge of eq 31.

    Attributes:
        selection: Se, (6, 6) symmetric PSD weight (or its (6,) diagonal) on the wrench
            [Fx, Fy, Fz, Mx, My, Mz]; a zero weight leaves that component free.
        target: Wse, (6,) the prior wrench, N and N·m, base frame (only components with
            weight matter).
    """

    selection: np.ndarray = field(default_factory=lambda: np.diag([0.0, 1, 0, 1, 1, 1]))
    target: np.ndarray = field(default_factory=lambda: np.array([1.0, 0, 1, 0, 0, 0]))

    def __post_init__(self) -> None:
        se, wse = _as_prior_arrays(self.selection, self.target)
        object.__setattr__(self, "selection", se)
        object.__setattr__(self, "target", wse)
        object.__setattr__(self, "_templates", {})
        object.__setattr__(self, "_closed", {})

    def closed_form(self, m: int) -> bool:
        """Whether eq 31 with m equations has a closed form for this prior (cached)."""
        if m not in self._closed:
            self._closed[m] = _closed.applicable(self, m)
        return self._closed[m]

    def kkt_template(self, m: int, delta: float, rho: float) -> tuple[np.ndarray, np.ndarray]:
        """(6+m, 6+m) KKT matrix with the constant blocks filled, and Se·Wse (6,) (cached)."""
        key = (m, delta, rho)
        if key not in self._templates:
            kkt = np.zeros((6 + m, 6 + m))
            kkt[:6, :6] = self.selection + delta * np.eye(6)
            kkt[6:, 6:] = -rho * np.eye(m)
            self._templates[key] = (kkt, self.selection @ self.target)
        return self._templates[key]


# The paper's experiments (§4.2): Fy = 0 and no moments; Fx, Fz free.
PAPER_PRIOR = Prior()


def project_wrench(jac_ep: np.ndarray, tau: np.ndarray, prior: Prior = PAPER_PRIOR, *,
                   delta: float = 1e-12, rho: float = 1e-12) -> np.ndarray:
    """Eq 31: closed form for diagonal priors with 2–3 free components (batched, see
    :mod:`estimators._projection_closed`), else (and where that is ill-posed) the KKT system.

    Args:
        jac_ep: (..., 6, m) J_ep, [ṗ; ω] = J_ep q̇ (m = 3; fewer columns = fewer
            generalized coordinates, as the IFS baseline uses).
        tau: (..., m) τ̂e, generalized external force [N·m, N·m, N].
        prior: Se, Wse.
    Returns:
        (..., 6) F̂e = [F (N), M (N·m)], base frame, with J_epᵀ F̂e = τ̂e (rows kept).
    """
    jac_ep = np.asarray(jac_ep, dtype=float)
    tau = np.asarray(tau, dtype=float)
    m = jac_ep.shape[-1]
    if jac_ep.ndim == 2:  # one sample: the exact KKT solve costs less than numpy's overhead
        return _project_one(jac_ep, tau, prior, delta, rho)
    if prior.closed_form(m):
        jt = np.swapaxes(jac_ep, -1, -2)  # eq 28: τe = J_epᵀ Fe
        norms = np.sqrt(np.einsum("...ij,...ij->...i", jt, jt))
        f, bad = _closed.solve(jt / np.where(norms > 0, norms, 1.0)[..., None],
                               tau / np.where(norms > 0, norms, 1.0), prior)
        # a row the single-sample route would drop (β ≈ 0: γ undefined) goes the same way
        bad |= np.any(norms <= ROW_FLOOR * norms.max(axis=-1, keepdims=True), axis=-1)
        if np.any(bad):
            f[bad] = _project_kkt(jac_ep[bad], tau[bad], prior, delta, rho)
        return f
    return _project_kkt(jac_ep, tau, prior, delta, rho)


def _project_kkt(jac_ep, tau, prior, delta, rho):
    """The KKT route sample by sample (priors without a closed form, degenerate samples):
    identical numbers to the single-sample call."""
    flat_j = jac_ep.reshape((-1,) + jac_ep.shape[-2:])
    flat_t = tau.reshape((-1, tau.shape[-1]))
    out = np.array([_project_one(jk, tk, prior, delta, rho) for jk, tk in zip(flat_j, flat_t)])
    return out.reshape(jac_ep.shape[:-2] + (6,))


def _project_one(jac_ep, tau, prior, delta, rho):
    """project_wrench for one sample (6, m), (m,): the same arithmetic, less overhead."""
    jt = jac_ep.T
    norms = np.sqrt((jt * jt).sum(axis=1))
    if norms.min() > ROW_FLOOR * norms.max():
        scale = 1.0 / norms
    else:
        keep = norms > ROW_FLOOR * norms.max()
        scale = np.where(keep, 1.0 / np.where(keep, norms, 1.0), 0.0)
    js = jt * scale[:, None]
    m = js.shape[0]
    rhs = np.concatenate([prior.kkt_template(m, 0.0, 0.0)[1], tau * scale])
    # unregularised first (exact, so it equals the batched closed form to rounding);
    # the regularised system only where that one is singular
    for d, r in ((0.0, 0.0), (delta, rho)):
        kkt = prior.kkt_template(m, d, r)[0].copy()
        kkt[:6, 6:] = js.T
        kkt[6:, :6] = js
        *_, x, info = lapack.dgesv(kkt, rhs)
        if info == 0 and np.all(np.isfinite(x)) and (d or np.abs(x).max() < 1e12):
            return x[:6]
    raise np.linalg.LinAlgError(f"eq 31 KKT system singular (LAPACK info {info})")


def project_reference(jac_ep: np.ndarray, tau: np.ndarray, prior: Prior = PAPER_PRIOR) -> np.ndarray:
    """Eq 31 literally (pinv), one sample: (6, 3), (3,) → (6,). Slow reference for tests."""
    j = np.asarray(jac_ep, dtype=float).T
    j_pinv = np.linalg.pinv(j)
    null = np.eye(6) - j_pinv @ j  # N = I − J⁺J
    omega = null.T @ prior.selection @ null  # Ω = Nᵀ Se N
    eta = np.linalg.pinv(omega) @ null.T @ prior.selection @ (prior.target - j_pinv @ tau)
    return j_pinv @ tau + null @ eta  # eq 31
