"""What the calibration error costs in force: the push estimators again with other parameters.

With calibrated parameters (the default) the cheap estimators (:data:`ATTRIBUTED`) run a second
time on the same lab log with ``config.attribution_params`` ("true": the twin's own law and μ on
the nominal preset; "nominal": the nominal preset), without gauge correction; the difference of
the two MAE tables is the calibration's share of the error.
"""

from __future__ import annotations

import dataclasses

from scenarios.experiments.push_pipeline import PushConfig, PushRun, estimate, estimator_parameters, observers, score

__all__ = ["ATTRIBUTED", "attribution_scores"]

ATTRIBUTED = ("IFS", "EIFS", "EFOGM")  # cheap to run twice; SAFE's second run would double the estimate stage


def attribution_scores(config: PushConfig, run: PushRun, *, robot, seed: int) -> dict | None:
    """MAE of :data:`ATTRIBUTED` estimators on ``run``'s raw log with ``config.attribution_params``
    (no gauge correction): {"params": source, "mae_N": {estimator: {mode: MAE dict}}}; None if
    skipped or no such estimator is configured."""
    names_ = tuple(e for e in config.estimators if e in ATTRIBUTED)
    if config.attribution_params == "none" or not names_:
        return None
    cfg = dataclasses.replace(config, estimator_params=config.attribution_params, estimators=names_)
    params = estimator_parameters(cfg, robot, run.material, seed)
    scores = score(run, estimate(run.log, observers(cfg, params.model)))
    mae: dict = {}
    for key, sc in scores.items():
        mae.setdefault(key.estimator, {})[key.lc_mode] = sc.as_dict()
    return {"params": params.source, "modulus": params.law, "mae_N": mae}
