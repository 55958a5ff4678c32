"""The push summary's observability report: structure, and independence of the observers' history."""

import numpy as np

from estimators.observability import noisy_log
from scenarios.experiments import push_pipeline
from scenarios.experiments.push_observability import observability_summary, peak_inputs, peak_mask


def test_report_is_the_same_with_observers_that_ran_before(short_push, robot7):
    """The job hands the report the estimate stage's observers (state left by the last segment):
    every number equals the report with fresh observers (each observer is reset before use)."""
    config, run, law, estimates, scores = short_push
    model = push_pipeline.estimator_model(config, robot7)[1]
    peak_error, peak_cov = peak_inputs(estimates, scores, peak_mask(run.window, run.log.true_wrench[:, :3]))
    fresh = observability_summary(config, run, push_pipeline.observers(config, model), peak_error, peak_cov,
                                  model=model, seed=0)
    used = push_pipeline.observers(config, model)
    log = noisy_log(run.log, position_noise=2e-4, orientation_noise=5e-3, tension_noise=0.01, seed=2)
    for obs in used.values():
        obs.batch(log)
    assert observability_summary(config, run, used, peak_error, peak_cov, model=model, seed=0) == fresh


def test_summary_names_a_direction_for_every_observer(short_push, robot7):
    config, run, law, estimates, scores = short_push
    model = push_pipeline.estimator_model(config, robot7)[1]
    peak_error, peak_cov = peak_inputs(estimates, scores, peak_mask(run.window, run.log.true_wrench[:, :3]))
    out = observability_summary(config, run, push_pipeline.observers(config, model), peak_error, peak_cov,
                                model=model, seed=0)
    keys = {(k.estimator, k.lc_mode) for k in estimates}
    assert {(e, m) for e, modes in out.items() for m in modes} == keys
    for est, modes in out.items():
        for mode, entry in modes.items():
            assert entry["poorly_observed"].startswith(("Fx", "Fy", "Fz"))
            assert ("sigma_monte_carlo_N" in entry) == (est in ("IFS", "EIFS", "EFOGM") and mode != "simulated")
            assert entry["weakest_sigma_N"] >= entry["strongest_sigma_N"] >= 0.0
    assert out["IFS"]["constant"]["sigma_predicted_N"]["z"] == 0.0   # IFS's prior: Fz = 0
    share = out["EIFS"]["constant"]["variance_share"]
    assert abs(sum(share.values()) - 1.0) < 1e-9
