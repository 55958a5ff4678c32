"""Ref [6] (cited in §4.2): "up to 28 % error in Fx when axial compression is ignored", on the twin.

The x-push summary's ``relative_error`` (scenarios/experiments/push_report.py): |ΔFx|/|Fx| at
the peak and its maximum over the ramp where |Fx| ≥ 20 % of the peak. Default pipeline (as-built
NiTi twin, nominal estimators, q from the orientation), 5 s ramp, seed 0 (20 s ramp in
brackets, docs/estimators.md):

    at the peak      EIFS constant 11.6 % (11.7)   oracle 1.3 % (1.6)   simulated 1.9 % (1.5)
                     EFOGM constant 12.3 % (11.7)  oracle 0.7 % (1.5)   simulated 1.3 % (1.4)
    max over ramp    EIFS constant 15.3 % (17.4)   oracle 16.4 % (18.5)  simulated 24.9 % (23.3)
                     EFOGM constant 15.6 % (13.1)  oracle 7.1 % (5.5)    simulated 7.5 % (11.1)

What reproduces: ignoring the axial compression (constant Lc) costs a relative Fx error of
~11 % at the peak, several times the tracked Lc's. What does not, and is not asserted: the 28 %
(never reached with constant Lc in this pipeline) and a clear gap in the ramp maximum, which
the small-Fx start of the ramp sets for every Lc mode; with q from the tip position (the
paper's pipeline) every mode, tracked Lc included, is at 16–50 %.
"""

import pytest

from models import load_robot
from scenarios.experiments import x_push
from scenarios.io.config import load_config

@pytest.fixture(scope="module")
def relative():
    config = load_config(x_push.CONFIG, None, {"ramp_s": 5.0, "simulate_model": False,
                                               "estimators": ["IFS", "EIFS", "EFOGM"],
                                               "lc_modes": ["constant", "simulated", "oracle"]})
    return x_push.run(config, robot=load_robot("paper-7disc"), seed=0).summary["relative_error"]


@pytest.mark.slow  # a 7 s simulated push
@pytest.mark.parametrize("est", ["EIFS", "EFOGM"])
def test_ignoring_axial_compression_costs_relative_fx_error_at_the_peak(relative, est):
    r = relative[est]
    print(est, {m: round(100 * v["at_peak"], 2) for m, v in r.items()},
          {m: round(100 * v["max_ramp"], 2) for m, v in r.items()})
    assert r["constant"]["at_peak"] > 0.05
    for tracked in ("oracle", "simulated"):
        assert r["constant"]["at_peak"] > 3.0 * r[tracked]["at_peak"]


def test_relative_error_closed_form():
    """A constant 0.03 N Fx error on a ramp 0 → 1.5 N and a hold: 2 % at the peak, 10 % at the
    ramp's 20 % floor (0.3 N), 2 % of full scale."""
    import numpy as np

    from scenarios.experiments.pipeline import ForceScore, ObserverKey
    from scenarios.experiments.push_observability import peak_mask
    from scenarios.experiments.push_report import relative_errors

    f = np.zeros((400, 3))
    f[:, 0] = np.concatenate([np.linspace(0.0, 1.5, 301), np.full(99, 1.5)])
    err = np.zeros_like(f)
    err[:, 0] = 0.03
    window = np.ones(400, dtype=bool)
    key = ObserverKey("EIFS", "constant")
    r = relative_errors({key: ForceScore(err, np.zeros(3), 0.0)}, f, window, peak_mask(window, f))["EIFS"]["constant"]
    # the peak samples are those with |F| >= 99 % of it: their mean 0.03/|Fx| is within 1 % of 2 %
    assert r["at_peak"] == pytest.approx(0.02, rel=0.01) and r["at_peak"] > 0.02
    assert r["max_full_scale"] == pytest.approx(0.02)
    # the first ramp sample at or above the 0.3 N floor lies in [0.300, 0.305] N (5 mN grid)
    assert 0.03 / 0.305 - 1e-12 <= r["max_ramp"] <= 0.03 / 0.3 + 1e-12


def test_collector_in_segments_equals_the_whole_run():
    """The report's Collector, fed uneven segments, gives the relative errors of
    :func:`relative_errors` on the whole arrays and the same peak errors and covariance as
    :func:`peak_inputs` (the streamed push keeps no whole-run estimate)."""
    from types import SimpleNamespace

    import numpy as np

    from scenarios.experiments.pipeline import ForceScore, ObserverKey
    from scenarios.experiments.push_observability import peak_inputs, peak_mask
    from scenarios.experiments.push_report import Collector, relative_errors

    rng = np.random.default_rng(4)
    n = 997
    wrench = np.zeros((n, 6))
    wrench[:, 0] = np.concatenate([np.linspace(0.0, 1.5, 700), np.full(n - 700, 1.5)]) + 0.01 * rng.standard_normal(n)
    window = np.ones(n, dtype=bool)
    window[:50] = False
    run = SimpleNamespace(log=SimpleNamespace(true_wrench=wrench), window=window)
    keys = [ObserverKey("EIFS", "constant"), ObserverKey("SAFE", "shape")]
    err = {k: 0.05 * rng.standard_normal((n, 3)) for k in keys}
    cov = rng.standard_normal((n, 6, 6))
    est = {keys[0]: SimpleNamespace(), keys[1]: SimpleNamespace(covariance=cov)}
    col = Collector(run)
    for a, b in ((0, 13), (13, 500), (500, 501), (501, n)):
        for k in keys:
            col.add(k, a, err[k][a:b], SimpleNamespace(covariance=cov[a:b]) if k == keys[1] else SimpleNamespace())
    scores = {k: ForceScore(err[k], np.zeros(3), 0.0) for k in keys}
    peak = peak_mask(window, wrench[:, :3])
    whole = relative_errors(scores, wrench[:, :3], window, peak)
    for k in keys:
        for name, v in col.relative_errors()[k.estimator][k.lc_mode].items():
            assert v == pytest.approx(whole[k.estimator][k.lc_mode][name], rel=1e-12)
    peak_error, peak_cov = peak_inputs(est, scores, peak)
    streamed = col.errors_at_peak()
    assert all(np.array_equal(streamed[k], peak_error[k]) for k in keys)
    assert list(col.peak_covariance) == [keys[1]] and np.array_equal(col.peak_covariance[keys[1]], peak_cov[keys[1]])
