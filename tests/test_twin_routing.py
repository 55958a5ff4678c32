"""Twin (MuJoCo chain, cables straight between disc holes) vs AnalyticModel with both routings.

Calibration weights on cable 1 (paper Fig 2). The twin's cables are polylines through the
disc holes, so the analytic model with routing="chord" (eq 5) must reproduce its β to 2 %
while β ≤ 0.2n; routing="arc" (eq 7, the paper's model) misses by up to 10.8 % (3 discs,
1 kg). Measured numbers: docs/model.md, "Discrete routing (eq 5)".
"""

import numpy as np
import pytest

from estimators.analytic_model import AnalyticModel
from models import load_robot
from twin import Twin

CASES = [("paper-3disc", g) for g in (100, 500, 1000, 1500)] + [("paper-7disc", g) for g in (100, 500, 1000, 1500)]


def _twin_q(preset, mass, **options):
    tw = Twin.from_robot(preset, hanging_masses=(mass, 0.0, 0.0), **options)
    tw.settle()
    truth = tw.truth()
    return truth.q, truth.tip_position


def _model_q(params, mass, routing):
    model = AnalyticModel(params, routing=routing, hanging_masses=(mass, 0.0, 0.0))
    q = model.solve_static(np.zeros(3))
    return q, model.tip_position(q)


@pytest.mark.parametrize("preset, grams", CASES)
def test_twin_bending_matches_chord_routing(preset, grams):
    params, m = load_robot(preset), grams / 1000
    q_twin, tip_twin = _twin_q(preset, m)
    q_chord, tip_chord = _model_q(params, m, "chord")
    q_arc, _ = _model_q(params, m, "arc")
    dev_chord, dev_arc = q_twin[0] / q_chord[0] - 1, q_twin[0] / q_arc[0] - 1
    assert abs(q_twin[1]) < 1e-9 and abs(q_chord[1]) < 1e-9    # bends toward cable 1
    assert q_twin[2] == pytest.approx(q_chord[2], rel=1e-6)     # axial compression alike
    if q_chord[0] <= params.validity_beta:
        assert abs(dev_chord) <= 0.02                           # measured +0.05 … +0.99 %
        assert np.linalg.norm(tip_twin - tip_chord) <= 0.01 * params.length
    else:  # 3 discs, 1.5 kg: β = 0.58 > 0.4; chord +1.37 %, arc +16.9 %
        assert abs(dev_chord) < abs(dev_arc) / 5
    # the twin sits above both models (its chord levers are what eq 7 misses), the arc further
    assert 0 < dev_chord < dev_arc


def test_arc_routing_misses_the_twin_as_the_finding_says():
    """3 discs, 1 kg: the paper's model (eq 7) is 10.8 % short of the twin although β < 0.2n."""
    params = load_robot("paper-3disc")
    q_twin, _ = _twin_q("paper-3disc", 1.0)
    q_arc, _ = _model_q(params, 1.0, "arc")
    assert q_arc[0] < params.validity_beta
    assert q_twin[0] / q_arc[0] - 1 == pytest.approx(0.108, abs=0.005)


def test_remaining_deviation_is_mostly_the_twin_discretisation():
    """Refining the twin's chain (k elements per section, error ~ 1/N²) moves it onto the chord
    model: 3 discs, 1 kg: +0.77 % (k = 6, default) → +0.26 % (k = 24); what is left is the
    curvature varying within each section (straight cable lever d at the discs, longer mid-section)."""
    params = load_robot("paper-3disc")
    q_chord, _ = _model_q(params, 1.0, "chord")
    dev = {k: _twin_q("paper-3disc", 1.0, elements_per_section=k)[0][0] / q_chord[0] - 1 for k in (6, 24)}
    assert dev[24] < 0.4 * dev[6]
    assert 0 < dev[24] < 0.004
