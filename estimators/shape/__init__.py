"""Shape-aware tip-force estimation on a discretised rod (numpy/scipy only)."""

from models.jit_cache import clear_stale_cache

clear_stale_cache(__file__)  # numba caches stale after a change in another kernel file

from .observer import FORCE_PRIOR, SAFE, CovEstimate, CovEstimateLog
from .rod import DiscreteRod, RodState

__all__ = ["DiscreteRod", "RodState", "SAFE", "CovEstimate", "CovEstimateLog", "FORCE_PRIOR"]
