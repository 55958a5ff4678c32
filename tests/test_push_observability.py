"""The push summary's observability report: structure, and the simulated-Lc shortcut it takes."""

import numpy as np

from estimators import AnalyticModel
from estimators.observability import noisy_log, stationary_log
from estimators.observers import EFOGM, EIFS
from scenarios.experiments import push_pipeline
from scenarios.experiments.push_observability import (_oracle_kwargs, _SimulatedAsOracle, observability_summary,
                                                      peak_inputs, peak_mask)


def test_simulated_mode_as_oracle_fed_the_simulation_is_the_same_observer(model7):
    """estimators.lc_modes: 'simulated' sets Lc from SimulatedLc, 'oracle' from truth.q; the report
    feeds the first into the second (one simulation shared by the estimators): same numbers."""
    model = AnalyticModel(model7.params)
    w = np.array([1.0, 0, 0, 0, 0, 0])
    q = AnalyticModel(model7.params, hanging_masses=(0.5, 0, 0)).solve_static(np.zeros(3), w)
    still = stationary_log(model.tip_position(q), model.tip_rotation(q), model.static_tensions(q, w), rate=120.0,
                           duration=0.5, wrench=w, q=q)
    log = noisy_log(still, position_noise=2e-4, orientation_noise=5e-3, tension_noise=0.01, seed=3)
    cache: dict = {}
    for obs in (EIFS(model, lc_mode="simulated", q_source="position"),
                EFOGM(model, lc_mode="simulated", q_source="orientation", gain=20.0)):
        shortcut = _SimulatedAsOracle(type(obs)(model, **_oracle_kwargs(obs)), model, cache)
        assert np.array_equal(shortcut.batch(log).wrench, obs.batch(log).wrench)
    assert len(cache) == 1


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
