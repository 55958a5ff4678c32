"""Failures of the analytic model's solvers (numpy/scipy only, like the rest of estimators/)."""

from __future__ import annotations

__all__ = ["NoEquilibrium", "BETA_LIMIT"]

BETA_LIMIT = 3.141592653589793  # rad: the static solvers' domain, 0 ≤ β ≤ π (arc up to a half circle)


class NoEquilibrium(RuntimeError):
    """No static equilibrium of the analytic model under the given load (or none in the
    physical domain Lc > 0, β ≤ :data:`BETA_LIMIT`).

    Attributes:
        load: text naming the load (tensions N, wrench N / N·m) the solve was asked for.
    """

    def __init__(self, message: str, load: str = "") -> None:
        self.load = load
        super().__init__(f"{message}{f' (load: {load})' if load else ''}")
