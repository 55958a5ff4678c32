"""Analytic constant-curvature model and sensorless tip-force estimators (numpy/scipy only)."""

from .measurement import Measurement, MeasurementLog, Truth

__all__ = ["Measurement", "MeasurementLog", "Truth"]
