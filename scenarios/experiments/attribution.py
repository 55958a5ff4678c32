"""What the calibration error costs in force: the push estimators again with other parameters.

With calibrated parameters (the default) the cheap estimators (:data:`ATTRIBUTED`) run a second
time on the same lab log with ``config.attribution_params`` ("true": the twin's own law and μ on
the nominal preset; "nominal": the nominal preset), without gauge correction; the difference of
the two MAE tables is the calibration's share of the error.
"""

from __future__ import annotations

import dataclasses

from scenarios.experiments.push_stream import stream_scores

__all__ = ["ATTRIBUTED", "attribution_scores"]

ATTRIBUTED = ("IFS", "EIFS", "EFOGM")  # cheap to run twice; SAFE's second run would double the estimate stage


def attribution_scores(config, run, *, parameters, observers) -> dict | None:
    """MAE of :data:`ATTRIBUTED` estimators on ``run``'s raw log with ``config.attribution_params``.

    Args:
        config: the PushConfig; run: its PushRun (log, window, phases).
        parameters: (PushConfig) -> EstimatorParams, the push pipeline's parameter stage.
        observers: (PushConfig, AnalyticModel) -> {ObserverKey: observer}.

    Returns {"params": source, "modulus": law, "mae_N": {estimator: {mode: MAE dict}}}, or None
    if skipped or no such estimator is configured.
    """
    names = tuple(e for e in config.estimators if e in ATTRIBUTED)
    if config.attribution_params == "none" or not names:
        return None
    cfg = dataclasses.replace(config, estimator_params=config.attribution_params, estimators=names)
    params = parameters(cfg)
    scores = stream_scores(run, run.log, observers(cfg, params.model))  # in segments: flat memory
    mae: dict = {}
    for key, sc in scores.items():
        mae.setdefault(key.estimator, {})[key.lc_mode] = sc.as_dict()
    return {"params": params.source, "modulus": params.law, "mae_N": mae}
