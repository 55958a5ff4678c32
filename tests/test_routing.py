"""Discrete cable routing (eq 5) against geometry, finite differences and conservation laws."""

import math

import numpy as np
import pytest

from estimators import kinematics as kin
from estimators.analytic_model import AnalyticModel
from models import load_robot

P7 = load_robot("paper-7disc")
P3 = load_robot("paper-3disc")
G = 9.81
POSES = [np.array(q) for q in ([1e-9, 0.4, 0.3699], [0.0, 0.7, 0.37], [0.37, 0.0, 0.3399],
                               [0.6, 2.1, 0.3698], [1.5, -0.7, 0.3696], [-0.7, 0.4, 0.36], [2.5, 3.0, 0.371])]


def _hole_polyline_lengths(q, d, n):
    """Σ of the straight segments between the holes of n + 1 discs at σ = i/n, placed from the
    backbone frames (independent of the closed form): (3,) m."""
    s = np.arange(n + 1) / n
    pts, rots = kin.backbone_points(q, s), kin.backbone_rotations(q, s)
    out = []
    for phi in kin.CABLE_PHASES:
        holes = pts + d * rots @ np.array([math.cos(phi), math.sin(phi), 0.0])
        out.append(np.sum(np.linalg.norm(np.diff(holes, axis=0), axis=1)))
    return np.array(out)


@pytest.mark.parametrize("n", [1, 2, 6, 40])
def test_chord_lengths_equal_hole_polyline(n):
    d = P7.pitch_radius
    for q in POSES:
        expect = _hole_polyline_lengths(q, d, n)
        np.testing.assert_allclose(kin.cable_lengths(q, d, n_sections=n), expect, rtol=1e-12, atol=0)
    batch = np.stack(POSES)
    np.testing.assert_allclose(kin.cable_lengths(batch, d, n_sections=n),
                               [_hole_polyline_lengths(q, d, n) for q in POSES], rtol=1e-12)
    # eq 5 as printed for cable 1 at γ = 0: 2n(R − d) sin(β/2n)
    q = np.array([0.37, 0.0, 0.34])
    r = q[2] / q[0]
    assert kin.cable_lengths(q, d, n_sections=n)[0] == pytest.approx(2 * n * (r - d) * math.sin(q[0] / (2 * n)),
                                                                     rel=1e-14)


@pytest.mark.parametrize("params", [P3, P7], ids=["3disc", "7disc"])
def test_chord_actuation_matrix_is_jacobian_of_displacements(params):
    model = AnalyticModel(params, routing="chord")
    for q in POSES:
        dmat = model.actuation_matrix(q)
        fd = np.zeros((3, 3))
        for i, h in enumerate((1e-6, 1e-6, 1e-7)):
            e = np.zeros(3)
            e[i] = h
            fd[i] = (model.actuation_displacements(q + e) - model.actuation_displacements(q - e)) / (2 * h)
        assert np.max(np.abs(dmat - fd)) <= 1e-6 * np.max(np.abs(dmat))
        # fast path (one q, floats) and the batch path agree
        np.testing.assert_allclose(model.actuation_matrix(q[None])[0], dmat, rtol=1e-14, atol=1e-18)
        np.testing.assert_allclose(kin.actuation_matrix(q, params.pitch_radius, n_sections=params.n_sections),
                                   dmat, rtol=1e-14, atol=1e-18)


def test_chord_straight_limit_is_exact_and_smooth():
    d, n, lc = P3.pitch_radius, P3.n_sections, 0.3399
    model = AnalyticModel(P3, routing="chord")
    g = 0.7
    a = g - kin.CABLE_PHASES
    np.testing.assert_allclose(model.actuation_matrix([0.0, g, lc]),
                               [d * np.cos(a), np.zeros(3), -np.ones(3)], rtol=1e-15, atol=0)
    for b in (1e-12, 1e-9, 1e-6):
        dm = model.actuation_matrix([b, g, lc])
        # lever d cos(x) − S1 Lc = d + Lc β/(12n²) + O(β²); γ-row/β → −d sin α (as the arc)
        np.testing.assert_allclose(dm[0], d * np.cos(a) + lc * b / (12 * n * n), rtol=1e-9)
        np.testing.assert_allclose(dm[1] / b, -d * np.sin(a), rtol=1e-9)
    # across the series switch of (x − sin x)/x³ at x = β/(2n) = 1: no jump beyond rounding
    lo, hi = model.actuation_matrix([2 * n - 1e-12, g, lc]), model.actuation_matrix([2 * n + 1e-12, g, lc])
    assert np.max(np.abs(hi - lo)) < 1e-11


def test_chord_lever_growth_matches_series():
    """∂ΔL1/∂β / d − 1 = Lc β/(12n²d) − x²/2 − Lc x³/(60 n d) + O(β⁴), x = β/(2n): at β = 0.37
    (3 discs) the lever is 10.05 % longer than eq 7's d (leading term alone: 10.48 %)."""
    model = AnalyticModel(P3, routing="chord")
    q = np.array([0.37, 0.0, P3.length])
    d, lc, n = P3.pitch_radius, q[2], P3.n_sections
    lever = model.actuation_matrix(q)[0, 0]
    x = q[0] / (2 * n)
    exact = 2 * n * lc / q[0] ** 2 * math.sin(x) - (lc / q[0] - d) * math.cos(x)   # eq 5 differentiated
    assert lever == pytest.approx(exact, rel=1e-13)
    series = lc * q[0] / (12 * n * n * d) - x * x / 2 - lc * x**3 / (60 * n * d)
    assert lever / d - 1 == pytest.approx(series, rel=2e-4)
    assert lever / d - 1 == pytest.approx(0.1005, abs=5e-4)


@pytest.mark.parametrize("weights", [(0.0, 0.0, 0.0), (0.5, 0.2, 0.0)])
def test_chord_forces_are_gradient_of_total_potential(weights):
    """K − D F_tot = ∇(V − F_tot·ΔL) by central differences, with the chord ΔL in the work term."""
    model = AnalyticModel(P3, modulus="eq44", routing="chord", hanging_masses=weights)
    f = np.array([1.0, 0.3, 2.0])
    f_tot = model.total_tensions(f)

    def total(qq):
        return model.potential_energy(qq) - f_tot @ model.actuation_displacements(qq)

    for q in POSES[2:5]:
        force = model.stiffness_force(q) - model.actuation_matrix(q) @ f_tot
        fd = np.zeros(3)
        for i, h in enumerate((1e-6, 1e-6, 1e-8)):
            e = np.zeros(3)
            e[i] = h
            fd[i] = (total(q + e) - total(q - e)) / (2 * h)
        np.testing.assert_allclose(force, fd, rtol=1e-5, atol=1e-7 * np.max(np.abs(force)))


def test_chord_velocity_terms_are_second_derivative_along_the_motion():
    """ΔL̈_j at q̈ = 0 is q̇ᵀ∇²ΔL_j q̇: central second difference of ΔL(q + t q̇)."""
    model = AnalyticModel(P7, routing="chord", hanging_masses=(1.0, 1.0, 1.0), friction=False)
    rng = np.random.default_rng(7)
    for q in POSES[2:]:
        qd = rng.normal(size=3) * [2.0, 3.0, 1e-2]
        h = 1e-4
        dl = [model.actuation_displacements(q + k * h * qd) for k in (-1, 0, 1)]
        ddl = (dl[0] - 2 * dl[1] + dl[2]) / h**2
        gauge = model.cable_tension(q, qd, np.zeros(3), np.zeros(3))
        np.testing.assert_allclose(G - gauge, ddl, rtol=1e-5, atol=1e-6 * np.max(np.abs(ddl)))


@pytest.mark.parametrize("weights", [(0.0, 0.0, 0.0), (0.5, 0.0, 0.3)])
def test_chord_static_tensions_and_solve_static_are_inverses(weights):
    model = AnalyticModel(P3, routing="chord", hanging_masses=weights)
    rng = np.random.default_rng(4)
    for _ in range(6):
        f = rng.uniform(0.0, 8.0, 3)
        q = model.solve_static(f)
        np.testing.assert_allclose(model.static_tensions(q), f, atol=1e-8)
        res = model.stiffness_force(q) - model.actuation_matrix(q) @ model.total_tensions(f)
        assert np.max(np.abs(res)) <= 1e-9
    # with a wrench, batched
    w = np.array([0.3, -0.2, 0.1, 0.01, 0.0, -0.02])
    q = model.solve_static([3.0, 0.0, 1.0], w)
    np.testing.assert_allclose(model.static_tensions(q, w), [3.0, 0.0, 1.0], atol=1e-8)
    qs = np.stack([q, [0.0, 0.3, 0.3399], [1e-9, -1.0, 0.34]])
    ft = model.static_tensions(qs, np.broadcast_to(w, (3, 6)))
    for qi, fi in zip(qs, ft):
        res = model.stiffness_force(qi) - model.actuation_matrix(qi) @ model.total_tensions(fi) \
            - model.jacobian(qi).T @ w
        assert np.max(np.abs(res[[0, 2]])) <= 1e-10 and abs(res[1]) <= 1e-10 * max(qi[0], 1e-300)


def test_chord_approaches_arc_as_sections_grow():
    """n = 200: chord statics within 1e-4 relative of the arc model in β (error ~ β²/(24n²))."""
    p = P3.replace(n_discs=201, disc_thickness=1e-4)
    for m in (0.1, 1.0, 1.5):
        arc = AnalyticModel(p, hanging_masses=(m, 0, 0)).solve_static(np.zeros(3))
        chord = AnalyticModel(p, hanging_masses=(m, 0, 0), routing="chord").solve_static(np.zeros(3))
        assert chord[0] == pytest.approx(arc[0], rel=1e-4)
        assert chord[0] > arc[0]  # the chord lever is the longer one
        assert chord[2] == pytest.approx(arc[2], rel=1e-9)
    # and at n = 2 the difference is the 10 % of the finding (1000 g, 3 discs)
    arc = AnalyticModel(P3, hanging_masses=(1.0, 0, 0)).solve_static(np.zeros(3))
    chord = AnalyticModel(P3, hanging_masses=(1.0, 0, 0), routing="chord").solve_static(np.zeros(3))
    assert 0.08 < chord[0] / arc[0] - 1 < 0.13


def _drive_energy_fd(model, q, qd, h=1e-6):
    dl = (model.actuation_displacements(q + h * qd) - model.actuation_displacements(q - h * qd)) / (2 * h)
    return 0.5 * np.sum((model.params.cable_mass + model.hanging_masses) * dl**2)


def test_chord_mass_matrix_drive_term_and_derivatives():
    """The routing changes only the drive/weight term ½ Σ w_j ΔL̇_j² (ΔL̇ by central differences);
    ∂M/∂q (now Lc-dependent) and Cᵀq̇ match finite differences of M."""
    kw = dict(include_disc_mass=True, hanging_masses=(0.5, 0.0, 0.2))
    arc, chord = AnalyticModel(P3, **kw), AnalyticModel(P3, routing="chord", **kw)
    rng = np.random.default_rng(9)
    for q in POSES[2:]:
        qd = rng.normal(size=3) * [1.0, 2.0, 1e-2]
        t_diff = chord.kinetic_energy(q, qd) - arc.kinetic_energy(q, qd)
        expect = _drive_energy_fd(chord, q, qd) - _drive_energy_fd(arc, q, qd)
        assert t_diff == pytest.approx(expect, rel=1e-6, abs=1e-9 * chord.kinetic_energy(q, qd))
        m, dm = chord.mass_matrix_derivative(q)
        for k, h in enumerate((1e-6, 1e-6, 1e-7)):
            e = np.zeros(3)
            e[k] = h
            fd = (chord.mass_matrix(q + e) - chord.mass_matrix(q - e)) / (2 * h)
            assert np.max(np.abs(dm[k] - fd)) <= 1e-6 * np.max(np.abs(m)) + 1e-7 * np.max(np.abs(fd))
        half = np.array([0.5 * qd @ ((chord.mass_matrix(q + 1e-6 * ei) - chord.mass_matrix(q - 1e-6 * ei)) / 2e-6)
                         @ qd for ei in np.eye(3)])
        assert np.max(np.abs(chord.momentum_rate_terms(q, qd) - half)) <= 1e-6 * np.max(np.abs(half)) + 1e-15
    assert np.max(np.abs(dm[2] - arc.mass_matrix_derivative(q)[1][2])) > 0  # Lc now enters the drive


def test_chord_batch_paths_equal_single():
    model = AnalyticModel(P7, routing="chord", include_disc_mass=True, hanging_masses=(0.5, 0.0, 0.2))
    rng = np.random.default_rng(5)
    qs = np.column_stack([rng.uniform(-0.5, 2.0, 12), rng.uniform(-3, 3, 12), rng.uniform(0.36, 0.37, 12)])
    qs[0, 0] = 0.0
    qds = rng.normal(size=(12, 3))
    f = rng.uniform(0, 5, (12, 3))
    batch = (model.mass_matrix(qs), model.momentum_rate_terms(qs, qds), model.forward_dynamics(qs, qds, f),
             model.friction_force(qs, qds, f), model.static_tensions(qs), model.actuation_matrix(qs, check=False))
    for i in range(12):
        single = (model.mass_matrix(qs[i]), model.momentum_rate_terms(qs[i], qds[i]),
                  model.forward_dynamics(qs[i], qds[i], f[i]), model.friction_force(qs[i], qds[i], f[i]),
                  model.static_tensions(qs[i]), model.actuation_matrix(qs[i], check=False))
        for b, s in zip(batch, single):
            np.testing.assert_allclose(b[i], s, rtol=1e-11, atol=1e-14)


def test_chord_friction_is_capstan_on_chord_sliding():
    """Fast sliding: Q_f·q̇ = Σ_j F_j (e^{μη} − 1)|ΔL̇_j|, ΔL̇_j by central differences of the chord ΔL."""
    model = AnalyticModel(P3, routing="chord", hanging_masses=(0.5, 0.0, 0.0))
    q, f = np.array([0.5, 0.2, 0.3399]), np.array([1.0, 2.0, 0.5])
    qd = np.array([10.0, 5.0, 0.0])
    h = 1e-7
    slide = (model.actuation_displacements(q + h * qd) - model.actuation_displacements(q - h * qd)) / (2 * h)
    eta = q[0] * (1 - 1 / (2 * P3.n_sections))
    expect = np.sum((f + [0.5 * G, 0, 0]) * math.expm1(P3.friction_coefficient * eta) * np.abs(slide))
    assert model.friction_force(q, qd, f) @ qd == pytest.approx(expect, rel=1e-7)


@pytest.mark.slow
def test_chord_energy_conservation_free_motion():
    """Constant tensions, unequal weights, no friction: T + V − F_tot·ΔL_chord conserved (≤ 1e-6)."""
    model = AnalyticModel(P3, routing="chord", hanging_masses=(0.5, 0.0, 0.2), include_disc_mass=True,
                          friction=False)
    f = np.array([2.0, 0.5, 1.0])
    q0 = model.solve_static(f) + np.array([0.1, 0.3, 0.0])
    t = np.linspace(0.0, 0.6, 61)
    traj = model.simulate(t, q0, np.zeros(3), f, rtol=1e-12, atol=[1e-13, 1e-13, 1e-10, 1e-11, 1e-11, 1e-6])
    e = model.total_energy(traj.q, traj.qd, f)
    swing = np.max(model.kinetic_energy(traj.q, traj.qd))
    assert swing > 1e-4
    assert np.max(np.abs(e - e[0])) / swing <= 1e-6
    # the arc-routed total energy is *not* conserved along the chord motion (the test can fail)
    arc = AnalyticModel(P3, hanging_masses=(0.5, 0.0, 0.2), include_disc_mass=True, friction=False)
    e_arc = arc.total_energy(traj.q, traj.qd, f)
    assert np.max(np.abs(e_arc - e_arc[0])) / swing > 1e-3


def test_routing_validation_and_default():
    with pytest.raises(ValueError, match="routing = 'chords'.*arc.*chord"):
        AnalyticModel(P3, routing="chords")
    with pytest.raises(ValueError, match="n_sections = 0"):
        kin.cable_lengths([0.1, 0.0, 0.3], 0.025, n_sections=0)
    q = np.array([0.3, 0.2, 0.3399])
    default = AnalyticModel(P3)
    assert default.routing == "arc"
    np.testing.assert_array_equal(default.actuation_matrix(q), kin.actuation_matrix(q, P3.pitch_radius))
    np.testing.assert_array_equal(default.cable_lengths(q), kin.cable_lengths(q, P3.pitch_radius))
