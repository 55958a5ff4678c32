"""Superelastic NiTi: fibre law, section integral, moment–curvature, dissipation, in the twin."""

import math

import numpy as np
import pytest

from models import load_robot
from twin import Twin
from twin.elastic import rotation_vectors
from twin.niti import NiTiBending, NiTiLaw, fibre_stress, loop_dissipation

R7 = load_robot("paper-7disc")
LAW = NiTiLaw.from_robot(R7)
C = 0.5 * R7.backbone_diameter


def _fresh():
    return np.array([0.0, 1.0, 0.0, 0.0])


def _bending(n=3, le=0.03):
    return NiTiBending(LAW, n_elements=n, element_length=le, radius=C)


def test_section_integral_is_e_i_kappa_in_the_linear_range():
    """Σ_fibres w·σ(ε)·(y, −x) with the fibre law = Ea·I·κ below the plateau, and the joint's
    correction (which skips virgin elastic joints) is 0 there."""
    mat = _bending()
    assert mat.second_moment == pytest.approx(math.pi * C**4 / 4, rel=1e-13)
    rng = np.random.default_rng(1)
    theta = rng.normal(0, 1.0, (3, 2))
    theta *= 0.9 * LAW.start_am / LAW.ea * 0.03 / C / np.linalg.norm(theta, axis=1)[:, None]
    x, y, w = mat._fx, mat._fy, mat._fw
    for th in theta:
        kx, ky = th / 0.03
        sig = np.array([fibre_stress(np.array([kx * yf - ky * xf]), LAW.array(), _fresh())[0]
                        for xf, yf in zip(x, y)])
        moment = np.array([np.sum(w * sig * y), -np.sum(w * sig * x)])
        assert moment == pytest.approx(LAW.ea * math.pi * C**4 / 4 * th / 0.03, rel=1e-12)
    assert np.abs(mat.correction(theta)).max() == 0.0
    assert mat.moment(theta) == pytest.approx(LAW.ea * math.pi * C**4 / 4 / 0.03 * theta, rel=1e-12)


def test_fibre_law_is_continuous_and_monotone_on_loading():
    eps = np.linspace(0.0, 0.1, 20001)
    sig = fibre_stress(eps, LAW.array(), _fresh())
    de = eps[1] - eps[0]
    step = np.diff(sig)
    assert step.min() > 0.0 and step.max() <= LAW.ea * de * (1 + 1e-9)
    start = LAW.start_am / LAW.ea
    assert sig[eps < start] == pytest.approx(LAW.ea * eps[eps < start], rel=1e-12)     # austenite
    end = LAW.finish_am / LAW.em + LAW.eps_l + LAW.eps_res
    tail = eps > end
    assert sig[tail] == pytest.approx(LAW.finish_am + LAW.em * (eps[tail] - end), rel=1e-9)   # martensite
    assert fibre_stress(-eps, LAW.array(), _fresh()) == pytest.approx(-sig, rel=1e-12)  # symmetric


def test_moment_curvature_is_continuous_and_monotone_on_loading():
    mat, le = _bending(n=1), 0.03
    direction = np.array([0.6, -0.8])
    kappa = np.linspace(0.0, 0.08 / C, 4001)                     # outer fibre to 8 % strain
    m = np.array([mat.moment((k * le * direction)[None])[0] @ direction for k in kappa])
    dk = kappa[1] - kappa[0]
    assert np.diff(m).min() > 0.0
    assert np.diff(m).max() <= LAW.ea * mat.second_moment * dk * (1 + 1e-9)
    assert m[-1] < 0.5 * LAW.ea * mat.second_moment * kappa[-1]                 # the plateau bites


@pytest.mark.parametrize("peak", [0.03, 0.1])
def test_fibre_cycle_dissipates_its_loop_area(peak):
    """∮σ dε of 0 → ε_peak → σ = 0 equals the closed form ∫(driving-force difference) dξ."""
    state = _fresh()
    eps = np.concatenate([np.linspace(0, peak, 40001), np.linspace(peak, 0, 40001)[1:]])
    sig = fibre_stress(eps, LAW.array(), state)
    end = np.argmax((sig <= 0.0) & (np.arange(sig.size) > 40000))
    area = np.trapezoid(sig[:end + 1], eps[:end + 1])
    assert 0 < state[3] <= 1.0
    assert area == pytest.approx(loop_dissipation(LAW, state[3]), rel=1e-5)
    if state[3] == 1.0:
        assert eps[end] == pytest.approx(LAW.eps_res, abs=2 * (eps[1] - eps[0]))   # residual strain


def test_section_cycle_dissipates_the_sum_of_its_fibre_loops():
    """Bend a joint to 6 % outer strain and back to zero moment: ∮M·dθ/le (per unit length) =
    Σ_fibres area · D(ξmax of that fibre)."""
    le = 0.03
    mat = _bending(n=1, le=le)
    direction = np.array([1.0, 0.0])
    up = np.linspace(0.0, 0.06 / C * le, 6001)
    work, prev_t, prev_m = 0.0, 0.0, 0.0
    path = np.concatenate([up, up[::-1][1:], -np.linspace(0, 0.002 / C * le, 2001)[1:]])
    for t in path:
        m = mat.moment((t * direction)[None])[0] @ direction
        if prev_m > 0.0 and m <= 0.0:                            # zero moment reached on unloading
            work += 0.5 * (prev_m + 0.0) * (prev_m / (prev_m - m)) * (t - prev_t)
            break
        work += 0.5 * (prev_m + m) * (t - prev_t)
        prev_t, prev_m = t, m
    xi_max = mat.state[0, :, 3]
    expect = sum(w * loop_dissipation(LAW, x) for w, x in zip(mat._fw, xi_max))
    assert xi_max.max() > 0.5 and xi_max.min() == 0.0          # partial transformation outside
    assert work / le == pytest.approx(expect, rel=5e-4)


def test_twin_with_niti_is_linear_at_the_paper_strains():
    """Measured fact: 1.5 kg on cable 1 strains the outer fibre far below σAs/Ea (1.08 %), so the
    literature plateau never starts and the NiTi twin bends exactly as the linear one."""
    niti = Twin.from_robot("paper-7disc", material="niti", hanging_masses=(1.5, 0, 0))
    lin = Twin.from_robot("paper-7disc", hanging_masses=(1.5, 0, 0))
    niti.settle()
    lin.settle()
    phi = np.zeros((niti.layout.n_elements, 3))
    rotation_vectors(niti.data.qpos, niti._ball_q, phi)
    theta = phi[:, :2]                                          # bending part φ⊥ of each ball joint
    strain = np.hypot(theta[:, 0], theta[:, 1]).max() / niti.layout.element_length * C
    assert strain < 0.5 * LAW.start_am / LAW.ea
    assert niti.truth().q == pytest.approx(lin.truth().q, abs=1e-10)
    assert niti._material.state[..., 0].max() == 0.0


def test_twin_transforms_with_a_lower_plateau_and_keeps_a_residual_bend():
    """A rod with a 60/80 MPa plateau: the weight bends it further than the linear rod, and taking
    the weight off leaves a residual bend (fibres keep εres)."""
    soft = R7.replace(niti_loading_start_stress=6e7, niti_loading_finish_stress=8e7,
                      niti_unloading_start_stress=3e7, niti_unloading_finish_stress=1e7)
    niti = Twin.from_robot(soft, material="niti", hanging_masses=(1.5, 0, 0))
    lin = Twin.from_robot(soft, hanging_masses=(1.5, 0, 0))
    niti.settle(damping_time=0.5)
    lin.settle(damping_time=0.5)
    assert niti.truth().q[0] > 1.02 * lin.truth().q[0]
    assert niti._material.state[..., 0].max() > 0.0
    niti.set_hanging_masses([0.0, 0, 0])
    niti.settle(damping_time=0.5)
    assert niti.truth().q[0] > 1e-3


def test_niti_refuses_the_secant_hysteresis_flag():
    with pytest.raises(ValueError, match="hysteresis"):
        Twin.from_robot("paper-7disc", material="niti", hysteresis=True)


def test_niti_parameters_are_checked():
    with pytest.raises(ValueError, match="niti_unloading_start_stress"):
        R7.replace(niti_unloading_start_stress=7e8)
    with pytest.raises(ValueError, match="niti_transformation_strain"):
        R7.replace(niti_transformation_strain=0.0)
