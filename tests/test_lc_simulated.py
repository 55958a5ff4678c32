"""The `simulated` Lc mode (the paper's real-time Lc): the analytic model run from the gauges and the known push."""

import numpy as np
import pytest

from estimators import AnalyticModel, MeasurementLog
from estimators.calibration import G
from estimators.lc_modes import LcSelector
from scenarios.experiments import push_pipeline

MASS = 0.5


@pytest.fixture(scope="module")
def ramp(robot7):
    """A noise-free x-push as the lab sees it at rest on the gauges: (config, log, model)."""
    config = push_pipeline.PushConfig(preroll_s=0.2, ramp_s=2.0, hold_s=0.3, material="linear", modulus="constant")
    t = np.arange(0.0, 2.5, 1.0 / config.mocap_rate)
    n = len(t)
    wrench = np.zeros((n, 6))
    wrench[:, 0] = push_pipeline.push_profile(config, t)
    tensions = np.tile([MASS * G, 0.0, 0.0], (n, 1))
    log = MeasurementLog(time=t, tip_position=np.tile([0.0, 0.0, robot7.length], (n, 1)),
                         tip_rotation=np.tile(np.eye(3), (n, 1, 1)), tensions=tensions, true_wrench=wrench)
    return config, log, AnalyticModel(robot7, modulus="constant", friction=False)


def test_equals_the_scenarios_analytic_simulation_fed_the_same_inputs(ramp, robot7):
    """The reference integrates the same model as push_pipeline.simulate_model does (RK4, 0.1 ms,
    the push profile as a continuous function of time) with the gauge tension m·g as input; the
    mode sees only the 120 Hz samples, interpolated linearly (exact on the ramp but at its kinks)."""
    config, log, model = ramp
    lc = LcSelector(model, lc_mode="simulated").q_batch(log)[:, 2]

    def wrench(t):
        return np.concatenate([push_pipeline.push_profile(config, t)[:, None] * [1.0, 0, 0], np.zeros((len(t), 3))],
                              axis=1)

    q0 = model.solve_static(log.tensions[0])
    ref = model.simulate(log.time, q0, np.zeros(3), log.tensions[0], wrench, method="RK4", step=1e-4,
                         vectorized=True).q[:, 2]
    change = abs(lc[-1] - lc[0])
    assert change > 1e-7   # the push changes Lc by ~0.6 µm: the comparison can fail
    assert np.max(np.abs(lc - ref)) < 1e-3 * change


def test_online_equals_batch(ramp):
    _, log, model = ramp
    sel = LcSelector(model, lc_mode="simulated")
    batch = sel.q_batch(log)
    sel.reset()
    online = np.array([sel.q(log[i]) for i in range(0, 60)])
    assert np.allclose(online[:, 2], batch[:60, 2], rtol=0, atol=1e-12)


def test_static_limit_is_the_static_equilibrium(ramp):
    """Held at the peak push, the simulation settles on solve_static(tensions, push)."""
    _, log, model = ramp
    lc = LcSelector(model, lc_mode="simulated").q_batch(log)[-1, 2]
    static = model.solve_static(log.tensions[-1], log.true_wrench[-1])[2]
    assert abs(lc - static) < 0.02 * abs(static - model.solve_static(log.tensions[-1])[2])


def test_needs_the_known_push(ramp):
    _, log, model = ramp
    bare = MeasurementLog(time=log.time, tip_position=log.tip_position, tip_rotation=log.tip_rotation,
                          tensions=log.tensions)
    with pytest.raises(ValueError, match="known push"):
        LcSelector(model, lc_mode="simulated").q_batch(bare)


def test_shared_batches_compute_once_per_model_and_inputs(ramp, monkeypatch):
    """Inside shared_batches, observers sharing a model and log get the one simulation's q
    (the same numbers as alone); another model simulates again; nothing is kept after the block."""
    from estimators import lc_simulated

    config, log, model = ramp
    alone = LcSelector(model, lc_mode="simulated").q_batch(log)
    calls = []
    simulate = type(model).simulate
    monkeypatch.setattr(type(model), "simulate", lambda self, *a, **k: calls.append(self) or simulate(self, *a, **k))
    other = AnalyticModel(model.params, modulus="constant", friction=False)
    with lc_simulated.shared_batches():
        first = LcSelector(model, lc_mode="simulated").q_batch(log)
        second = LcSelector(model, lc_mode="simulated").q_batch(log)
        LcSelector(other, lc_mode="simulated").q_batch(log)
    assert len(calls) == 2 and calls[1] is other
    np.testing.assert_array_equal(first, alone)
    np.testing.assert_array_equal(second, alone)
    assert lc_simulated._SHARED == []
    LcSelector(model, lc_mode="simulated").q_batch(log)    # outside the block: simulated again
    assert len(calls) == 3


def test_shared_batches_solve_each_static_start_once(ramp, monkeypatch):
    """The simulated and constant modes' static solve of the first sample: once per model and
    inputs inside shared_batches (the same q as alone), again for other tensions or another
    model, and per call outside the block."""
    from estimators import lc_simulated

    _, log, model = ramp
    alone = {m: LcSelector(model, lc_mode=m).q_batch(log) for m in ("simulated", "constant")}
    calls = []
    solve = type(model).solve_static
    monkeypatch.setattr(type(model), "solve_static",
                        lambda self, *a, **k: calls.append((self, len(a) + len(k))) or solve(self, *a, **k))
    other = AnalyticModel(model.params, modulus="constant", friction=False)
    heavier = MeasurementLog(time=log.time, tip_position=log.tip_position, tip_rotation=log.tip_rotation,
                             tensions=log.tensions + 0.5, true_wrench=log.true_wrench)
    with lc_simulated.shared_batches():
        for mode in ("simulated", "constant"):
            for _ in range(3):
                np.testing.assert_array_equal(LcSelector(model, lc_mode=mode).q_batch(log), alone[mode])
        LcSelector(model, lc_mode="constant").q_batch(heavier)
        LcSelector(other, lc_mode="constant").q_batch(log)
    assert [n for _, n in calls] == [2, 1, 1, 1] and calls[3][0] is other
    for _ in range(2):
        LcSelector(model, lc_mode="constant").q_batch(log)
    assert len(calls) == 6
