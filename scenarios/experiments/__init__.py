"""Experiments: one module per scenario, each declaring its command, config and ``run()``.

Every scenario runs the same typed stages (``scenarios.experiments.pipeline``):
simulate → MeasurementLog (+ frames), estimate → {label: EstimateLog}, score → metrics,
to_result → ScenarioResult.
"""

from models.jit_cache import clear_stale_cache

clear_stale_cache(__file__)  # numba caches stale after a change in another kernel file (models.numpy_sum)
