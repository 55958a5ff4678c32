"""Analytic constant-curvature model and sensorless tip-force estimators (numpy/scipy only).

The public API: the model (:class:`AnalyticModel`), the observers (:class:`IFS`,
:class:`EIFS`, :class:`EFOGM`, :func:`estimate_batch`, ``ESTIMATORS`` by name), the eq 31
prior (:class:`Prior`, ``PAPER_PRIOR``), the measurement types (:class:`Measurement`,
:class:`MeasurementLog`, :class:`Truth`) and the lab-log files (:func:`load_log`,
:func:`save_log`; schema in :mod:`estimators.log_file`).
"""

from models.jit_cache import clear_stale_cache

clear_stale_cache(__file__)  # numba caches stale after a change in another kernel file

from .measurement import Measurement, MeasurementLog, Truth
from .analytic_model import AnalyticModel, Trajectory
from .modulus import MODULUS_LAWS, ModulusLaw, modulus_law
from .projection import PAPER_PRIOR, Prior
from .observers import EFOGM, EIFS, ESTIMATORS, IFS, Estimate, EstimateLog, estimate_batch
from .log_file import load_log, save_log
from .errors import NoEquilibrium

__all__ = ["Measurement", "MeasurementLog", "Truth"]
__all__ += ["AnalyticModel", "Trajectory", "MODULUS_LAWS", "ModulusLaw", "modulus_law"]
__all__ += ["Prior", "PAPER_PRIOR"]
__all__ += ["IFS", "EIFS", "EFOGM", "ESTIMATORS", "Estimate", "EstimateLog", "estimate_batch"]
__all__ += ["load_log", "save_log"]
__all__ += ["NoEquilibrium"]
