"""The digital twin: a MuJoCo multi-disc NiTi backbone standing in for the real robot and its lab."""

from models.jit_cache import clear_stale_cache

clear_stale_cache(__file__)  # numba caches stale after a change in another kernel file

from .errors import SettleTimeout, SimulationDiverged
from .options import MATERIALS, TwinOptions
from .twin import Twin

__all__ = ["Twin", "TwinOptions", "SimulationDiverged", "SettleTimeout", "MATERIALS"]
