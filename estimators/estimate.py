"""Observer outputs shared by every tip-wrench observer (constant-curvature and shape-aware)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Estimate", "EstimateLog"]


@dataclass(frozen=True)
class Estimate:
    """One observer output.

    Attributes:
        time: s.  wrench: (6,) [N, N·m] base frame.  tau: (3,) τ̂e.  q: (3,) q used.
    """

    time: float
    wrench: np.ndarray
    tau: np.ndarray
    q: np.ndarray


@dataclass(frozen=True)
class EstimateLog:
    """Observer outputs over a log: time (N,), wrench (N, 6), tau (N, 3), q (N, 3)."""

    time: np.ndarray
    wrench: np.ndarray
    tau: np.ndarray
    q: np.ndarray
