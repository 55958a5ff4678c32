"""How well the sensors observe the tip wrench: the sensor noise propagated through an estimator.

An estimator's static map takes raw sensor readings — end-disc position p (3,) m, end-disc
orientation R (3, 3), gauge tensions F (3,) N — to a wrench ŵ (6,) [N, N·m]. With
independent Gaussian sensor noise (σ_p per axis; an orientation error R·exp([δω]×) with
δω ~ N(0, σ_o² I₃) rad in the disc frame; σ_F per gauge) its first-order covariance is

    Σ_ŵ = A Σ_s Aᵀ,   A = ∂ŵ/∂s (6, 9) by central differences,   s = (δp, δω, δF),
    Σ_s = diag(σ_p² I₃, σ_o² I₃, σ_F² I₃).

The eigenvector of the force block with the largest variance names the poorly observed
direction (for the paper's set-up: the backbone's axial direction, through the stiff axial
row E·A/L0 of K). numpy only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from models import validation

__all__ = ["ObservabilityReport", "predicted_wrench_covariance", "observability"]

_STEPS = (1e-7, 1e-7, 1e-5)  # central-difference steps: m, rad, N


def _rotvec_matrix(w: np.ndarray) -> np.ndarray:
    """exp([w]×) (3, 3) by Rodrigues, w (3,) rad."""
    a = float(np.linalg.norm(w))
    k = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if a < 1e-12:
        return np.eye(3) + k + 0.5 * k @ k
    return np.eye(3) + np.sin(a) / a * k + (1.0 - np.cos(a)) / a**2 * (k @ k)


def sensitivity(wrench_fn: Callable, position, rotation, tensions) -> np.ndarray:
    """A = ∂ŵ/∂(δp, δω, δF), (6, 9), by central differences around the readings."""
    p = validation.array("position", position, (3,))
    r = validation.array("rotation", rotation, (3, 3))
    f = validation.array("tensions", tensions, (3,))
    cols = []
    for block in range(3):
        h = _STEPS[block]
        for i in range(3):
            e = np.zeros(3)
            e[i] = h
            out = []
            for s in (1.0, -1.0):
                args = [p, r, f]
                if block == 0:
                    args[0] = p + s * e
                elif block == 1:
                    args[1] = r @ _rotvec_matrix(s * e)
                else:
                    args[2] = f + s * e
                out.append(np.asarray(wrench_fn(*args), dtype=float).reshape(6))
            cols.append((out[0] - out[1]) / (2 * h))
    return np.column_stack(cols)


def predicted_wrench_covariance(wrench_fn: Callable, position, rotation, tensions, *,
                                position_noise: float, orientation_noise: float,
                                tension_noise: float) -> np.ndarray:
    """Σ_ŵ (6, 6) of ``wrench_fn(p (3,), R (3, 3), F (3,)) -> (6,)`` at these readings.

    Noise σs: ``position_noise`` m per axis, ``orientation_noise`` rad per axis (disc
    frame), ``tension_noise`` N per gauge.
    """
    sig = [validation.number(n, v, 0.0, 1e3) for n, v in (
        ("position_noise", position_noise), ("orientation_noise", orientation_noise),
        ("tension_noise", tension_noise))]
    a = sensitivity(wrench_fn, position, rotation, tensions)
    var = np.repeat(np.square(sig), 3)
    return (a * var) @ a.T


@dataclass(frozen=True)
class ObservabilityReport:
    """Predicted spread of a wrench estimate.

    Attributes:
        covariance: (6, 6) [N², N²·m, N²·m²].
        force_sigma: (3,) N, σ of Fx, Fy, Fz.
        weakest_direction: (3,) unit vector (base frame) of the largest force variance.
        weakest_sigma: N, σ along it. strongest_sigma: N, σ along the best observed direction.
    """

    covariance: np.ndarray
    force_sigma: np.ndarray
    weakest_direction: np.ndarray
    weakest_sigma: float
    strongest_sigma: float

    def to_dict(self) -> dict:
        return {"force_sigma_N": self.force_sigma.tolist(), "weakest_direction": self.weakest_direction.tolist(),
                "weakest_sigma_N": self.weakest_sigma, "strongest_sigma_N": self.strongest_sigma}


def observability(covariance) -> ObservabilityReport:
    """The force block's σs and principal directions of a wrench covariance (6, 6)."""
    cov = validation.array("covariance", covariance, (6, 6))
    val, vec = np.linalg.eigh(0.5 * (cov[:3, :3] + cov[:3, :3].T))
    val = np.maximum(val, 0.0)
    d = vec[:, -1] * (1.0 if vec[np.argmax(np.abs(vec[:, -1])), -1] >= 0 else -1.0)
    return ObservabilityReport(cov, np.sqrt(np.maximum(np.diag(cov)[:3], 0.0)), d,
                               float(np.sqrt(val[-1])), float(np.sqrt(val[0])))
