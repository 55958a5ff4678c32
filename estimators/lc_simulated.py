"""The paper's real-time Lc (§4.2): the analytic dynamic model simulated online from the
gauge tensions and the known push.

The state [q, q̇] of eq 29, M(q) q̈ + C q̇ + K(q) = D(q) F + Jᵀ Fe (+ Q_f), starts at rest in
the static equilibrium under the first sample's tensions and push, and is integrated by the
model's fixed-step RK4 from one sample to the next with the inputs interpolated linearly
between the two samples (causal: both are known when the later arrives). Gauge readings
below 0 (noise on a slack cable) are taken as 0. It uses the *known* push Fe: the
applied force the estimators are meant to find, so the mode is for comparison with the
paper's real-time numbers, flagged as such in every output.
"""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np

from ._interp import interp_columns

__all__ = ["SimulatedLc", "DEFAULT_STEP", "shared_batches", "static_equilibrium"]

DEFAULT_STEP = 1e-4  # s, RK4 step (the x-push analytic simulation's)

# per open shared_batches() block: {(id(model), step): (model, inputs, q, q̇, end state)}
_SHARED: list[dict] = []


@contextmanager
def shared_batches():
    """Inside the block, :meth:`SimulatedLc.batch` computes the simulation once per model, step
    and inputs: observers that share a model run the same one on the same log (IFS, EIFS,
    EFOGM in mode "simulated"); so does :func:`static_equilibrium` its static solve. The
    inputs must not change inside the block."""
    _SHARED.append({})
    try:
        yield
    finally:
        _SHARED.pop()


def static_equilibrium(model, tensions: np.ndarray, wrench: np.ndarray | None = None) -> np.ndarray:
    """``model.solve_static(tensions, wrench)``, q (3,); inside :func:`shared_batches` solved once
    per model and inputs (the same bytes) and copied to every caller."""
    def solve():
        return model.solve_static(tensions) if wrench is None else model.solve_static(tensions, wrench)

    shared = _SHARED[-1] if _SHARED else None
    if shared is None:
        return solve()
    key = ("static", id(model), tensions.tobytes(), None if wrench is None else wrench.tobytes())
    hit = shared.get(key)
    if hit is None or hit[0] is not model:
        hit = shared[key] = (model, solve())
    return hit[1].copy()


def _interp(t0: float, t1: float, a: np.ndarray, b: np.ndarray):
    """Vectorised input t (S,) → (S, n), linear between a at t0 and b at t1."""
    def fn(times):
        s = ((np.asarray(times, dtype=float) - t0) / (t1 - t0))[:, None]
        return a[None, :] + s * (b - a)[None, :]
    return fn


class SimulatedLc:
    """Online simulation of the analytic model; q per sample, (3,) [β rad, γ rad, Lc m].

    Args:
        model: the estimators' :class:`~estimators.analytic_model.AnalyticModel`.
        step: s, RK4 step (> 0).
    """

    def __init__(self, model, *, step: float = DEFAULT_STEP) -> None:
        if not (isinstance(step, (int, float)) and 0 < step < np.inf):
            raise ValueError(f"step = {step!r} is out of range: must be a finite time > 0 s")
        self.model, self.step = model, float(step)
        self.reset()

    def reset(self) -> None:
        self._t = None
        self._q = self._qd = self._f = self._w = self._state = None

    def update(self, time: float, tensions, wrench) -> np.ndarray:
        """q (3,) at ``time`` s given the gauge tensions (3,) N and the known push wrench (6,)."""
        f = np.clip(np.asarray(tensions, dtype=float), 0.0, None)
        w = np.asarray(wrench, dtype=float)
        if f.shape != (3,) or w.shape != (6,):
            raise ValueError(f"tensions (3,) and wrench (6,) expected, got {f.shape} and {w.shape}")
        if self._t is None:
            self._q, self._qd = static_equilibrium(self.model, f, w), np.zeros(3)
        else:
            if not time > self._t:
                raise ValueError(f"time = {time!r} must be after the previous sample's {self._t!r}")
            traj = self.model.simulate(np.array([self._t, time]), self._q, self._qd,
                                       _interp(self._t, time, self._f, f), _interp(self._t, time, self._w, w),
                                       method="RK4", step=self.step, vectorized=True)
            self._q, self._qd, self._state = traj.q[-1], traj.qd[-1], traj.end_state
        self._t, self._f, self._w = float(time), f, w
        return self._q.copy()

    def batch(self, time, tensions, wrench, *, reset: bool = True) -> np.ndarray:
        """q (N, 3) for a whole log: time (N,) s, tensions (N, 3) N, wrench (N, 6); as :meth:`update`.

        ``reset=False`` after earlier samples: the integration continues from the last of them
        (the integrator's own state and the inputs), so consecutive segments give exactly the
        numbers of one batch."""
        t = np.asarray(time, dtype=float)
        f = np.clip(np.asarray(tensions, dtype=float), 0.0, None)
        w = np.asarray(wrench, dtype=float)
        resume = not reset and self._t is not None
        if resume:
            if not t[0] > self._t:
                raise ValueError(f"time[0] = {t[0]!r} must be after the previous sample's {self._t!r}")
            t, f, w = np.r_[self._t, t], np.vstack([self._f, f]), np.vstack([self._w, w])
            q0, qd0, start = self._q, self._qd, self._state
        else:
            self.reset()
            q0, qd0, start = self.update(t[0], f[0], w[0]), np.zeros(3), None
            if len(t) == 1:
                return q0[None, :]
        q, qd, end = self._simulate_log(t, f, w, q0, qd0, start)
        self._t, self._q, self._qd, self._f, self._w = float(t[-1]), q[-1], qd[-1], f[-1], w[-1]
        self._state = end
        return q[1:] if resume else q

    def _simulate_log(self, t, f, w, q0, qd0, start):
        """q, q̇ (N, 3) and the integrator's end state over the log (segment); inside
        :func:`shared_batches`, the last batch's of the same model and step if its inputs and
        start state are the same (one entry per model and step: memory stays flat in segments)."""
        shared = _SHARED[-1] if _SHARED else None
        key = (t, f, w, q0, qd0, start)
        hit = shared.get((id(self.model), self.step)) if shared is not None else None
        if hit is not None and hit[0] is self.model and all(map(_same, hit[1], key)):
            return hit[2].copy(), hit[3].copy(), None if hit[4] is None else hit[4].copy()

        def of(x):  # np.interp of each column at the stage times, in one compiled pass
            return lambda times: interp_columns(times, t, x)

        traj = self.model.simulate(t, q0, qd0, of(f), of(w), method="RK4", step=self.step, vectorized=True,
                                   start_state=start)
        end = traj.end_state
        if shared is not None:
            shared[(id(self.model), self.step)] = (self.model, key, traj.q, traj.qd, end)
        return traj.q.copy(), traj.qd.copy(), None if end is None else end.copy()


def _same(a, b) -> bool:
    return a is b or (a is not None and b is not None and np.array_equal(a, b))
