"""Dynamic-load comparison: one twin run per profile, EIFS and EFOGM per Kp on the same log."""

import math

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
