"""Shape-aware tip-force estimation on a discretised rod (numpy/scipy only)."""

from .observer import FORCE_PRIOR, SAFE, CovEstimate, CovEstimateLog
from .rod import DiscreteRod, RodState

__all__ = ["DiscreteRod", "RodState", "SAFE", "CovEstimate", "CovEstimateLog", "FORCE_PRIOR"]
