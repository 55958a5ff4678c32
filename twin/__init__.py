"""The digital twin: a MuJoCo multi-disc NiTi backbone standing in for the real robot and its lab."""

from .errors import SettleTimeout, SimulationDiverged
from .options import MATERIALS, TwinOptions
from .twin import Twin

__all__ = ["Twin", "TwinOptions", "SimulationDiverged", "SettleTimeout", "MATERIALS"]
