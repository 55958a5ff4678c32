"""Causal velocity estimate q̇ from sampled q: a low-passed backward difference.

    v_k = (q_k − q_{k−1}) / Δt_k          (γ difference wrapped to (−π, π])
    q̇_k = a_k q̇_{k−1} + (1 − a_k) v_k,   a_k = exp(−2π f_c Δt_k),   q̇_0 = 0

A first-order low-pass of cut-off f_c (Hz) on the backward difference: the exact
discretisation of τ ẏ + y = v with τ = 1/(2π f_c) for v held over the sample. Its
lag is ≈ 1/(2π f_c) (the backward difference's Δt/2 is part of a·Δt/(1 − a)); white
noise σ on q gives q̇ noise σ (1 − a) √(2/(1 + a)) / Δt.
"""

from __future__ import annotations

import math

import numpy as np

from . import _observer_kernels as ok

__all__ = ["VelocityFilter", "velocity_batch"]


class VelocityFilter:
    """Causal q̇ filter (see module docstring); one compiled step
    (:func:`estimators._observer_kernels.velocity_step`, shared with EFOGM and
    :func:`velocity_batch`).

    Args:
        cutoff_hz: f_c > 0, Hz.
    """

    def __init__(self, cutoff_hz: float = 10.0) -> None:
        if not (isinstance(cutoff_hz, (int, float)) and math.isfinite(cutoff_hz) and cutoff_hz > 0):
            raise ValueError(f"cutoff_hz = {cutoff_hz!r} is out of range: must be finite, > 0")
        self.cutoff_hz = float(cutoff_hz)
        self._state = np.zeros(ok.VELOCITY_STATE_SIZE)

    def reset(self) -> None:
        self._state[:] = 0.0

    def update(self, t: float, q: np.ndarray) -> np.ndarray:
        """Feed q (3,) at time t (s); returns q̇ (3,) [rad/s, rad/s, m/s]."""
        qa = np.asarray(q, dtype=float)
        if qa.shape != (3,):
            raise ValueError(f"q must have shape (3,) = [beta, gamma, Lc], got {qa.shape}")
        t_prev = self._state[ok.T_PREV]
        if ok.velocity_step(self._state, float(t), qa, self.cutoff_hz) != ok.OK:
            raise ValueError(f"time must increase: got t = {t!r} after {t_prev!r}")
        return self._state[ok.QD:ok.QD + 3].copy()


def velocity_batch(time: np.ndarray, q: np.ndarray, cutoff_hz: float = 10.0) -> np.ndarray:
    """The same filter over a whole series: time (N,) s, q (N, 3) → q̇ (N, 3)."""
    f = VelocityFilter(cutoff_hz)  # validates cutoff_hz
    time = np.ascontiguousarray(time, dtype=float)
    q = np.ascontiguousarray(q, dtype=float)
    if q.shape != (time.size, 3):
        raise ValueError(f"q must have shape ({time.size}, 3), got {q.shape}")
    qd = np.empty((time.size, 3))
    code, _ = ok.velocity_series(time, q, f.cutoff_hz, f._state, qd)
    if code != ok.OK:
        raise ValueError("time must be strictly increasing")
    return qd
