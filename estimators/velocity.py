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
from ._recurrence import first_order_recurrence

__all__ = ["VelocityFilter", "velocity_batch"]


def _wrapped_difference(q_new: np.ndarray, q_old: np.ndarray) -> np.ndarray:
    dq = q_new - q_old
    dq[..., 1] = (dq[..., 1] + math.pi) % (2 * math.pi) - math.pi
    return dq


class VelocityFilter:
    """Causal q̇ filter (see module docstring).

    Args:
        cutoff_hz: f_c > 0, Hz.
    """

    def __init__(self, cutoff_hz: float = 10.0) -> None:
        if not (isinstance(cutoff_hz, (int, float)) and math.isfinite(cutoff_hz) and cutoff_hz > 0):
            raise ValueError(f"cutoff_hz = {cutoff_hz!r} is out of range: must be finite, > 0")
        self.cutoff_hz = float(cutoff_hz)
        self.reset()

    def reset(self) -> None:
        self._t: float | None = None
        self._q: list[float] | None = None
        self._qd = [0.0, 0.0, 0.0]

    def update(self, t: float, q: np.ndarray) -> np.ndarray:
        """Feed q (3,) at time t (s); returns q̇ (3,) [rad/s, rad/s, m/s]."""
        return np.array(self.step(t, q))

    def step(self, t: float, q) -> list[float]:
        """:meth:`update` returning q̇ as 3 Python floats (the observers' fast path)."""
        qa = np.asarray(q, dtype=float)
        if qa.shape != (3,):
            raise ValueError(f"q must have shape (3,) = [beta, gamma, Lc], got {qa.shape}")
        qn = qa.tolist()  # Python floats: numpy costs µs per (3,) op
        if self._t is None:
            self._t, self._q = t, qn
            return list(self._qd)
        dt = t - self._t
        if not dt > 0:
            raise ValueError(f"time must increase: got t = {t!r} after {self._t!r}")
        a = math.exp(-2 * math.pi * self.cutoff_hz * dt)
        q0 = self._q
        dq = [qn[0] - q0[0], qn[1] - q0[1], qn[2] - q0[2]]
        dq[1] = (dq[1] + math.pi) % (2 * math.pi) - math.pi  # as _wrapped_difference
        # q̇_k = a q̇_{k−1} + (1 − a) v_k, v_k = Δq/Δt
        self._qd = [a * qd + (1 - a) * (d / dt) for qd, d in zip(self._qd, dq)]
        self._t, self._q = t, qn
        return list(self._qd)


def velocity_batch(time: np.ndarray, q: np.ndarray, cutoff_hz: float = 10.0) -> np.ndarray:
    """The same filter over a whole series: time (N,) s, q (N, 3) → q̇ (N, 3)."""
    VelocityFilter(cutoff_hz)  # validates cutoff_hz
    time = np.asarray(time, dtype=float)
    q = np.asarray(q, dtype=float)
    n = time.size
    qd = np.zeros((n, 3))
    if n < 2:
        return qd
    dt = np.diff(time)
    if np.any(dt <= 0):
        raise ValueError("time must be strictly increasing")
    v = _wrapped_difference(q[1:].copy(), q[:-1]) / dt[:, None]
    a = np.exp(-2 * math.pi * cutoff_hz * dt)
    qd[1:] = first_order_recurrence(a, (1 - a)[:, None] * v, np.zeros(3))
    return qd
