"""EFOGM's friction term under the default lab noise: the sliding direction from a slow trend."""

import numpy as np
import pytest

from estimators.observers import EFOGM, NOISE_TREND_CUTOFF_HZ, NOISE_TREND_DEADBAND
from estimators.projection import PAPER_PRIOR
from scenarios.experiments import push_pipeline

pytestmark = pytest.mark.slow  # the default 20 s x-push (no analytic simulation)


@pytest.fixture(scope="module")
def xpush(robot7):
    config = push_pipeline.PushConfig(simulate_model=False, estimators=("EFOGM",), lc_modes=("oracle",))
    run = push_pipeline.simulate(config, robot=robot7, seed=0)
    _, model = push_pipeline.estimator_model(config, robot7)
    return run, model


TREND = {"friction_cutoff_hz": NOISE_TREND_CUTOFF_HZ, "friction_deadband": NOISE_TREND_DEADBAND}


def _mae_x(xpush, **kwargs):
    run, model = xpush
    out = EFOGM(model, lc_mode="oracle", q_source="orientation", prior=PAPER_PRIOR, **kwargs).batch(run.log)
    return float(np.mean(np.abs(out.wrench[run.window, 0] - run.log.true_wrench[run.window, 0])))


def test_friction_term_beats_no_friction_under_noise(xpush):
    with_friction, without = _mae_x(xpush, **TREND), _mae_x(xpush, friction=False)
    print(f"EFOGM oracle Fx MAE: friction {with_friction:.4f} N, no friction {without:.4f} N")
    assert with_friction < 0.7 * without


def test_trend_beats_the_noisy_velocity(xpush):
    """Q_f's sign from the 10 Hz-filtered q̇ itself (7 mm/s noise on a ~0.7 mm/s sliding speed)."""
    trend, raw = _mae_x(xpush, **TREND), _mae_x(xpush)
    print(f"EFOGM oracle Fx MAE: trend {trend:.4f} N, raw q-dot {raw:.4f} N")
    assert trend < raw
