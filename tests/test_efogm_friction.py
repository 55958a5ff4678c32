"""EFOGM's friction term under the default lab noise: the sliding direction from a slow trend.

Measured on the default noisy x-push (as-built robot, NiTi twin, per-hole friction, nominal
estimator parameters, 20 s ramp), EFOGM Fx MAE in N for seeds 0 / 1 / 2:

    Lc mode    | trend (0.2 Hz, 0.08 mm/s)  | plain q̇                | no friction term
    oracle     | 0.0047 / 0.0046 / 0.0053   | 0.0112 / 0.0110 / 0.0119 | 0.0122 / 0.0118 / 0.0130
    simulated  | 0.0218 / 0.0213 / 0.0225   | 0.0292 / 0.0290 / 0.0298 | 0.0303 / 0.0299 / 0.0309

Thresholds: the seeds' maximum × 1.25, for the value and for its ratio to the run without the
friction term (oracle 0.385 / 0.390 / 0.408 → 0.51; simulated 0.719 / 0.712 / 0.728 → 0.91).
With the sensorless Lc modes (constant, model) the trend makes Fx worse (docs/estimators.md),
so those are not asserted.
"""

import numpy as np
import pytest

from estimators.observers import EFOGM, NOISE_TREND_CUTOFF_HZ, NOISE_TREND_DEADBAND
from estimators.projection import PAPER_PRIOR
from scenarios.experiments import push_pipeline

pytestmark = pytest.mark.slow  # the default 20 s x-push (no analytic simulation)

TREND = {"friction_cutoff_hz": NOISE_TREND_CUTOFF_HZ, "friction_deadband": NOISE_TREND_DEADBAND}
# Lc mode: (max Fx MAE with the trend, N; max ratio to no friction term), seeds 0–2 max × 1.25
THRESHOLDS = {"oracle": (0.0053 * 1.25, 0.408 * 1.25), "simulated": (0.0225 * 1.25, 0.728 * 1.25)}


@pytest.fixture(scope="module")
def xpush(robot7):
    config = push_pipeline.PushConfig(simulate_model=False, estimators=("EFOGM",), lc_modes=("oracle",))
    run = push_pipeline.simulate(config, robot=robot7, seed=0)
    _, model = push_pipeline.estimator_model(config, robot7)
    return run, model


def _mae_x(xpush, lc_mode, **kwargs):
    run, model = xpush
    out = EFOGM(model, lc_mode=lc_mode, q_source="orientation", prior=PAPER_PRIOR, **kwargs).batch(run.log)
    return float(np.mean(np.abs(out.wrench[run.window, 0] - run.log.true_wrench[run.window, 0])))


@pytest.mark.parametrize("lc_mode", sorted(THRESHOLDS))
def test_friction_term_beats_no_friction_under_noise(xpush, lc_mode):
    with_friction, without = _mae_x(xpush, lc_mode, **TREND), _mae_x(xpush, lc_mode, friction=False)
    print(f"EFOGM {lc_mode} Fx MAE: friction {with_friction:.4f} N, no friction {without:.4f} N")
    top, ratio = THRESHOLDS[lc_mode]
    assert with_friction < top
    assert with_friction < ratio * without


@pytest.mark.parametrize("lc_mode", sorted(THRESHOLDS))
def test_trend_beats_the_noisy_velocity(xpush, lc_mode):
    """Q_f's sign from the 10 Hz-filtered q̇ itself (7 mm/s noise on a ~0.7 mm/s sliding speed)."""
    trend, raw = _mae_x(xpush, lc_mode, **TREND), _mae_x(xpush, lc_mode)
    print(f"EFOGM {lc_mode} Fx MAE: trend {trend:.4f} N, raw q-dot {raw:.4f} N")
    assert trend < raw
