"""Shared fixtures (session-scoped where a twin must settle) and the ``slow`` tier.

``python -m pytest -q -m "not slow"`` is the fast inner loop; ``slow`` marks the long twin
runs (settling and ring-downs of whole experiments, subprocess CLIs, process-pool sweeps).
"""

import os

import pytest

from estimators import AnalyticModel, MeasurementLog
from models import load_robot
from scenarios.experiments import calibration_cache, push_pipeline
from scenarios.experiments.lab import to_log
from twin import Twin


@pytest.fixture(scope="session", autouse=True)
def calibration_cache_dir(tmp_path_factory):
    """A fresh on-disk calibration cache for the session (inherited by CLI subprocesses): a
    clean checkout's tests never read a cache they did not write."""
    path = tmp_path_factory.mktemp("ctwin-cache")
    saved = os.environ.get(calibration_cache.CACHE_ENV)
    os.environ[calibration_cache.CACHE_ENV] = str(path)
    yield path
    if saved is None:
        os.environ.pop(calibration_cache.CACHE_ENV, None)
    else:
        os.environ[calibration_cache.CACHE_ENV] = saved


@pytest.fixture(scope="session")
def robot7():
    """The paper's 7-disc robot (RobotParams)."""
    return load_robot("paper-7disc")


@pytest.fixture(scope="session")
def model7(robot7):
    """The estimators' default AnalyticModel of the 7-disc robot."""
    return AnalyticModel(robot7)


@pytest.fixture(scope="session", params=[0.5, 1.0], ids=["Fx0.5N", "Fx1.0N"])
def settled_push_log(request, robot7) -> tuple[float, MeasurementLog]:
    """(Fx N, 1 s lab log) of the 7-disc twin at rest under 500 g on cable 1 and a static
    tip force Fx along +X (seed 0, default lab noise)."""
    tw = Twin.from_robot(robot7, hanging_masses=(0.5, 0, 0), seed=0)
    tw.set_tip_wrench([request.param, 0, 0, 0, 0, 0])
    tw.settle()
    return request.param, to_log(tw.run(1.0))


@pytest.fixture(scope="session")
def short_push(robot7):
    """A short x-push through the typed stages: (config, PushRun, law, estimates, scores).

    0.1 s pre-roll, 0.3 s ramp to 1.5 N, every estimator × Lc mode, no analytic simulation.
    """
    config = push_pipeline.PushConfig(preroll_s=0.1, ramp_s=0.3, hold_s=0.0, simulate_model=False)
    run = push_pipeline.simulate(config, robot=robot7, seed=0)
    law, model = push_pipeline.estimator_model(config, robot7)
    estimates = push_pipeline.estimate(run.log, push_pipeline.observers(config, model))
    return config, run, law, estimates, push_pipeline.score(run, estimates)
