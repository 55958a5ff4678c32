"""Dynamic-load comparison: one twin run per profile, EIFS and EFOGM per Kp on the same log."""

import math

import pytest

from scenarios.experiments import dynamic_loads


def test_run_case_scores_eifs_and_each_efogm_gain(robot7):
    out = dynamic_loads.run_case({"push_profile": "sine", "push_frequency_hz": 2.0, "ramp_s": 0.5}, robot=robot7, seed=0, kps=(3.0, 48.0))
    assert set(out) == {"EIFS", "EFOGM Kp=3", "EFOGM Kp=48"}
    assert all(math.isfinite(v["x"]) and v["norm"] >= v["x"] for v in out.values())
    assert out["EFOGM Kp=3"] != out["EFOGM Kp=48"]   # the gain reaches the observer


def test_cases_cover_the_frequency_range():
    freqs = [o["push_frequency_hz"] for o in dynamic_loads.CASES.values() if o["push_profile"] == "sine"]
    assert min(freqs) == 0.5 and max(freqs) == 5.0
    assert {o["push_profile"] for o in dynamic_loads.CASES.values()} == {"step", "sine", "impact"}


@pytest.mark.slow
def test_step_response_inertia_reduces_efogm_impact_error(robot7):
    """EFOGM (Kp = 3, oracle Lc) on the 50 ms impact, with the nominal model vs the nominal model
    with the inertia and damping of a twin step response (calibrate.step_response, twin noise
    seed 1000 + seed). Measured Fx MAE, N, seeds 0 / 1 / 2: nominal 0.2429 / 0.2483 / 0.2395,
    with the step's inertia 0.0950 / 0.0855 / 0.0942 (ratio 0.391 / 0.344 / 0.393); Kp = 12:
    0.2680 / 0.2745 / 0.2647 vs 0.1495 / 0.1457 / 0.1519. Thresholds: seeds' max × 1.25."""
    from estimators.step_fit import step_model
    from scenarios.experiments import calibrate
    from scenarios.experiments import push_pipeline as pp
    from twin import Twin
    twin = Twin.from_robot(robot7, as_built=0, material="niti", friction=True, seed=1000)
    step, _ = calibrate.step_response(twin, calibrate.CalibrateConfig(), robot7)
    config = pp.PushConfig(preroll_s=0.5, hold_s=0.5, simulate_model=False, estimators=("EFOGM",), kp=3.0,
                           lc_modes=("oracle",), frame_interval_s=100.0, **dynamic_loads.CASES["impact 50 ms"])
    run = pp.simulate(config, robot=robot7, seed=0)
    _, nominal = pp.estimator_model(config, robot7)
    stepped = step_model(robot7, step, modulus=nominal.modulus, friction=config.friction, routing=config.routing)
    (plain,), (with_step,) = (pp.score(run, pp.estimate(run.log, pp.observers(config, m))).values()
                              for m in (nominal, stepped))
    print(f"EFOGM impact Fx MAE: nominal {plain.mae[0]:.4f} N, step inertia {with_step.mae[0]:.4f} N")
    assert with_step.mae[0] < 0.0950 * 1.25
    assert with_step.mae[0] < 0.393 * 1.25 * plain.mae[0]
