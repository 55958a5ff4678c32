"""Analytic constant-curvature model and sensorless tip-force estimators (numpy/scipy only)."""

from .measurement import Measurement, MeasurementLog, Truth
from .analytic_model import AnalyticModel, Trajectory
from .modulus import MODULUS_LAWS, ModulusLaw, modulus_law
from .errors import NoEquilibrium

__all__ = ["Measurement", "MeasurementLog", "Truth"]
__all__ += ["AnalyticModel", "Trajectory", "MODULUS_LAWS", "ModulusLaw", "modulus_law"]
__all__ += ["NoEquilibrium"]
