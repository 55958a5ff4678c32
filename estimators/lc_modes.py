"""Which q an estimator uses: β, γ from the mocap pose, Lc by one of four modes.

* ``constant``: the nominal Lc under the first sample's tensions and no external wrench
  (the paper's "theoretical constant Lc"), or a value given by the user;
* ``measured``: Lc from the mocap tip pose (σ = 0.2 mm on the tip gives σ(Lc) of the
  same order: far too coarse, as the paper found, §4.2);
* ``model``: Lc from the tensions alone through the axial equilibrium
  ∂V/∂Lc(β, γ, Lc) = (D F)₃ at the measured β, γ (i.e. assuming no external axial load);
* ``simulated``: the paper's real-time Lc, the analytic model simulated online from the
  gauges and the *known* push (``truth.wrench``; :mod:`estimators.lc_simulated`), flagged
  as using the known push (:data:`USES_KNOWN_PUSH`);
* ``oracle``: the twin's true Lc (attribution only: it needs the simulation's truth).
"""

from __future__ import annotations

import numpy as np

from . import _observer_kernels as _ok
from .lc_simulated import SimulatedLc, static_equilibrium
from .measurement import Measurement, MeasurementLog
from .modulus import PiecewiseLinearModulus

__all__ = ["LC_MODES", "Q_SOURCES", "USES_KNOWN_PUSH", "LcSelector", "axial_equilibrium_lc"]

LC_MODES = ("constant", "measured", "model", "simulated", "oracle")
USES_KNOWN_PUSH = ("simulated",)  # Lc modes fed the applied push (comparison with the paper only)
Q_SOURCES = ("position", "orientation")


def axial_equilibrium_lc(model, beta_gamma: np.ndarray, tensions: np.ndarray, *,
                         iterations: int = 4) -> np.ndarray:
    """Lc solving K₃(β, γ, Lc) = (D(q) F)₃ (no external axial load), by Newton's method.

    Args:
        model: an :class:`~estimators.analytic_model.AnalyticModel`.
        beta_gamma: (..., 2) [β rad, γ rad].
        tensions: (..., 3) N.
    Returns:
        (...,) Lc, m.
    """
    bg = np.asarray(beta_gamma, dtype=float)
    f = np.asarray(tensions, dtype=float)
    if isinstance(model.modulus, PiecewiseLinearModulus):  # compiled, the same iteration
        shape = np.broadcast_shapes(bg.shape[:-1], f.shape[:-1])
        rows = np.ascontiguousarray(np.broadcast_to(bg, shape + (2,)).reshape(-1, 2))
        out = np.empty(rows.shape[0])
        _ok.axial_equilibrium(model.record.packed, rows,
                              np.ascontiguousarray(np.broadcast_to(f, shape + (3,)).reshape(-1, 3)), iterations, out)
        return out.reshape(shape)
    lc = np.full(bg.shape[:-1], model.params.length)
    h = 1e-9 * model.params.length
    for _ in range(iterations):
        q = np.concatenate([bg, lc[..., None]], axis=-1)
        qh = q.copy()
        qh[..., 2] += h
        g = model.stiffness_force(q)[..., 2] - np.einsum("...j,...j->...", model.actuation_matrix(q)[..., 2, :], f)
        gh = model.stiffness_force(qh)[..., 2] - np.einsum("...j,...j->...", model.actuation_matrix(qh)[..., 2, :], f)
        lc = lc - g * h / (gh - g)  # Newton step, slope ≈ E·A/L0
    return lc


class LcSelector:
    """Builds the q an estimator uses from a :class:`Measurement` (or a whole log).

    Args:
        model: AnalyticModel (for the ``constant`` and ``model`` modes).
        lc_mode: one of :data:`LC_MODES`.
        q_source: ``position`` (β, γ from the tip position, as the paper) or
            ``orientation`` (from the end-disc orientation).
        nominal_lc: m, fixes the ``constant`` mode's Lc; default: from the first sample.
    """

    def __init__(self, model, *, lc_mode: str, q_source: str = "position",
                 nominal_lc: float | None = None) -> None:
        if lc_mode not in LC_MODES:
            raise ValueError(f"lc_mode = {lc_mode!r} is not one of {LC_MODES}")
        if q_source not in Q_SOURCES:
            raise ValueError(f"q_source = {q_source!r} is not one of {Q_SOURCES}")
        if nominal_lc is not None and not (np.isfinite(nominal_lc) and 0 < nominal_lc):
            raise ValueError(f"nominal_lc = {nominal_lc!r} is out of range: must be finite, > 0")
        self.model, self.lc_mode, self.q_source = model, lc_mode, q_source
        self.nominal_lc = nominal_lc
        self._last_nominal = (b"", 0.0)  # (first tensions' bytes, their static Lc): kept across resets
        self.reset()

    def reset(self) -> None:
        self._constant_lc = self.nominal_lc
        self._simulation = SimulatedLc(self.model) if self.lc_mode == "simulated" else None

    def _nominal(self, tensions: np.ndarray) -> float:
        if self._constant_lc is None:
            # gauge noise may read a slack cable slightly negative: at rest it pulls 0
            f = np.clip(tensions, 0.0, None)
            key = f.tobytes()
            if key != self._last_nominal[0]:  # a log starting from the same tensions: the same static solve
                self._last_nominal = (key, float(static_equilibrium(self.model, f)[2]))
            self._constant_lc = self._last_nominal[1]
        return self._constant_lc

    def q(self, m: Measurement) -> np.ndarray:
        """(3,) [β, γ, Lc] for one sample."""
        q = np.array(m.q_position if self.q_source == "position" else m.q_orientation)
        if self.lc_mode == "constant":
            q[2] = self._nominal(m.tensions)
        elif self.lc_mode == "model":
            q[2] = axial_equilibrium_lc(self.model, q[:2], m.tensions)
        elif self.lc_mode == "simulated":
            if m.truth is None or m.truth.wrench is None:
                raise ValueError("lc_mode = 'simulated' needs the known push (truth.wrench)")
            q[2] = self._simulation.update(m.time, m.tensions, m.truth.wrench)[2]
        elif self.lc_mode == "oracle":
            if m.truth is None or m.truth.q is None:
                raise ValueError("lc_mode = 'oracle' needs the true q (truth.q; simulation only)")
            q[2] = m.truth.q[2]
        return q

    def q_batch(self, log: MeasurementLog, *, reset: bool = True) -> np.ndarray:
        """(N, 3) for a whole log; the same numbers as :meth:`q` sample by sample.

        ``reset=False``: ``log`` continues the samples already seen (the ``simulated`` mode's
        integration goes on from the last of them instead of starting at rest)."""
        q = np.array(log.q_position if self.q_source == "position" else log.q_orientation)
        if self.lc_mode == "constant":
            q[:, 2] = self._nominal(log.tensions[0])
        elif self.lc_mode == "model":
            q[:, 2] = axial_equilibrium_lc(self.model, q[:, :2], log.tensions)
        elif self.lc_mode == "simulated":
            if log.true_wrench is None:
                raise ValueError("lc_mode = 'simulated' needs the known push (true_wrench)")
            q[:, 2] = self._simulation.batch(log.time, log.tensions, log.true_wrench, reset=reset)[:, 2]
        elif self.lc_mode == "oracle":
            if log.true_q is None:
                raise ValueError("lc_mode = 'oracle' needs the true q (truth.q; simulation only)")
            q[:, 2] = log.true_q[:, 2]
        return q
