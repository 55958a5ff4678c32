"""Robot parameters and presets: values, derived quantities, validation."""

import math
import subprocess
import sys

import pytest

from models import RobotParams, available_robots, load_robot


def test_presets_exist():
    assert {"paper-3disc", "paper-7disc"} <= set(available_robots())


@pytest.mark.parametrize("name, n, length", [("paper-3disc", 3, 0.34), ("paper-7disc", 7, 0.37)])
def test_preset_values(name, n, length):
    r = load_robot(name)
    assert r.n_discs == n and r.n_sections == n - 1 and r.length == length
    assert r.backbone_diameter == 0.003 and r.cable_diameter == 0.0012
    assert r.pitch_radius == 0.025 and r.backbone_youngs_modulus == 4.8e10
    assert r.validity_beta == pytest.approx(0.2 * (n - 1))


@pytest.mark.parametrize("name", ["paper-3disc", "paper-7disc"])
def test_diameter_reading_matches_measured_slope(name):
    """§4 prints radii; read as diameters, d / (EIp/L0 + 3 EsIs/L0) ~ 0.0345 rad/N."""
    r = load_robot(name)
    k = (r.backbone_youngs_modulus * r.backbone_second_moment
         + 3 * r.cable_youngs_modulus * r.cable_second_moment) / r.length
    assert 0.034 / 1.1 < r.pitch_radius / k < 0.0345 * 1.1
    # the radius reading is ~16x stiffer: the paper's "radius" must be a diameter
    k_radius = 16 * k
    assert r.pitch_radius / k_radius < 0.0345 / 10


def test_section_properties():
    r = load_robot("paper-7disc")
    assert r.backbone_second_moment == pytest.approx(math.pi * 0.003**4 / 64)
    assert r.backbone_polar_moment == pytest.approx(2 * r.backbone_second_moment)
    assert r.backbone_shear_modulus == pytest.approx(4.8e10 / 2.66)


@pytest.mark.parametrize("field, value, words", [
    ("length", -0.1, "length"), ("length", float("nan"), "length"), ("n_discs", 1, "n_discs"),
    ("pitch_radius", 0.001, "pitch_radius"), ("backbone_poisson_ratio", 0.6, "backbone_poisson_ratio"),
    ("disc_radius", 0.02, "disc_radius"), ("friction_coefficient", -1.0, "friction_coefficient"),
    ("n_discs", 2.5, "n_discs"),
])
def test_invalid_params_raise(field, value, words):
    r = load_robot("paper-7disc")
    with pytest.raises(ValueError, match=words):
        r.replace(**{field: value})


def test_unknown_preset_and_bad_file(tmp_path):
    with pytest.raises(ValueError, match="not a preset"):
        load_robot("no-such-robot")
    bad = tmp_path / "bad.toml"
    bad.write_text('n_discs = 3\nlenght = 0.3\n')
    with pytest.raises(ValueError, match="unknown key"):
        load_robot(bad)
    with pytest.raises(ValueError, match="does not exist"):
        load_robot(tmp_path / "missing.toml")


def test_models_import_without_mujoco():
    code = "import sys, models; models.load_robot('paper-7disc'); assert 'mujoco' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)
