"""As-built robots: seeded, inside their tolerance bands, filling them, nominal when drawn ideal."""

import json

import numpy as np
import pytest

from models import load_robot
from models.as_built import AsBuiltRobot, Tolerances, as_built, as_drawn

ROBOT = load_robot("paper-7disc")


def test_same_seed_same_robot_other_seed_other_robot():
    a, b, c = as_built(ROBOT, 3), as_built(ROBOT, 3), as_built(ROBOT, 4)
    assert a.to_dict() == b.to_dict() and a.to_dict() != c.to_dict()
    json.dumps(a.to_dict())


def test_every_quantity_inside_and_filling_its_band():
    tol = Tolerances()
    draws = [as_built(ROBOT, s) for s in range(400)]
    n = ROBOT.n_sections
    checks = [
        (np.array([d.hole_pitch_radii for d in draws]) - ROBOT.pitch_radius, tol.pitch_radius),
        (np.array([d.disc_positions for d in draws]) - ROBOT.length * np.arange(1, n + 1) / n, tol.disc_position),
        (np.array([d.params.backbone_diameter for d in draws]) / ROBOT.backbone_diameter - 1, tol.diameter_rel),
        (np.array([d.params.cable_youngs_modulus for d in draws]) / ROBOT.cable_youngs_modulus - 1, tol.modulus_rel),
        (np.array([d.disc_masses for d in draws]) / ROBOT.disc_mass - 1, tol.disc_mass_rel),
        (np.array([d.gauge_offset for d in draws]), tol.gauge_offset),
        (np.array([d.gauge_gain for d in draws]) - 1, tol.gauge_gain_rel),
        (np.array([d.time_skew for d in draws]), tol.time_skew),
    ]
    for dev, band in checks:
        assert np.all(np.abs(dev) <= band)
        assert np.max(np.abs(dev)) > 0.95 * band          # uniform: the band is reached
        assert abs(np.mean(dev)) < 0.1 * band             # and centred on the nominal
    d = draws[0]
    assert d.params.length == d.disc_positions[-1] and np.isclose(d.section_lengths.sum(), d.params.length)


def test_as_drawn_is_the_preset():
    d = as_drawn(ROBOT)
    assert d.params == ROBOT and np.allclose(d.section_lengths, ROBOT.length / ROBOT.n_sections)
    assert np.all(d.hole_pitch_radii == ROBOT.pitch_radius) and d.time_skew == 0.0 and d.seed is None
    zero = as_built(ROBOT, 5, Tolerances(**{k: 0.0 for k in Tolerances.__dataclass_fields__}))
    assert np.allclose(zero.disc_positions, d.disc_positions, rtol=0, atol=1e-15)
    for k, v in vars(ROBOT).items():     # means of equal values: equal to rounding
        if isinstance(v, str):
            assert getattr(zero.params, k) == v
        else:
            assert getattr(zero.params, k) == pytest.approx(v, rel=1e-14), k


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="as_built = -1 is out of range"):
        as_built(ROBOT, -1)
    with pytest.raises(ValueError, match="tolerances.modulus_rel = 0.9 is out of range"):
        Tolerances(modulus_rel=0.9)
    d = as_drawn(ROBOT)
    with pytest.raises(ValueError, match="disc_positions .* must increase"):
        AsBuiltRobot(ROBOT, ROBOT, d.disc_positions[::-1].copy(), d.hole_pitch_radii, d.disc_masses)
    with pytest.raises(ValueError, match="gauge_gain .* must be > 0"):
        AsBuiltRobot(ROBOT, ROBOT, d.disc_positions, d.hole_pitch_radii, d.disc_masses, gauge_gain=[1, 0, 1])
