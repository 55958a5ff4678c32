"""``ctwin calibrate`` on an as-built twin: the lab's true gauge offsets and gains come back.

Every cable is loaded in turn (``cables = [1, 2, 3]``), so every gauge sees a range of known
tensions m·g; the identified offset and gain must lie within 3 reported standard errors of
the as-built lab's (``AsBuiltRobot.gauge_offset``, ``gauge_gain``), for every seed.
"""

import numpy as np
import pytest

from models import load_robot
from models.as_built import as_built
from scenarios.experiments.calibrate import CalibrateConfig, run

ROBOT = load_robot("paper-7disc")


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_calibration_recovers_the_as_built_gauges(seed):
    config = CalibrateConfig(weights_g=(200.0, 400.0, 600.0, 800.0, 1000.0, 1200.0, 1400.0), cables=(1, 2, 3),
                             as_built=seed, measure_s=0.25)
    result = run(config, robot=ROBOT, seed=seed)
    truth = as_built(ROBOT, seed)
    assert result.summary["as_built"] == truth.to_dict()
    header, rows = result.tables["parameters"]
    table = {row[0]: row[1:] for row in rows}
    for k in range(3):
        for name, true in ((f"gauge {k + 1} offset (N)", truth.gauge_offset[k]),
                           (f"gauge {k + 1} gain", truth.gauge_gain[k])):
            value, se, reported_true = table[name]
            assert reported_true == true
            assert np.isfinite(se) and se > 0
            assert abs(value - true) < 3 * se, (name, value, true, se)
    assert table["E(0) (Pa)"][2] == truth.params.backbone_youngs_modulus
