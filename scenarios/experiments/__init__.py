"""Experiments: one module per scenario, each declaring its command, config and ``run()``.

Every scenario runs the same typed stages (``scenarios.experiments.pipeline``):
simulate → MeasurementLog (+ frames), estimate → {label: EstimateLog}, score → metrics,
to_result → ScenarioResult.
"""
