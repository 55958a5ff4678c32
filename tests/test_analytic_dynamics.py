"""Mass matrix, Coriolis terms, friction and the integrated dynamics against independent answers."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from estimators import kinematics as kin
from estimators.analytic_model import AnalyticModel
from models import load_robot

P7 = load_robot("paper-7disc")
P3 = load_robot("paper-3disc")
POSES = [np.array(q) for q in ([1e-9, 0.4, 0.3699], [0.0, 0.0, 0.37], [0.6, 2.1, 0.3698],
                               [1.5, -0.7, 0.3696], [2.5, 3.0, 0.371])]


def _vee(w):
    return np.array([w[2, 1] - w[1, 2], w[0, 2] - w[2, 0], w[1, 0] - w[0, 1]]) / 2


def _kinetic_energy_quadrature(model, q, qd, h=1e-5):
    """T from eq 16 + 20 + 21 (+ discs, hanging weights) by scipy quad over the arc, with
    point velocities and angular velocities from central differences along q̇ (independent
    of the closed forms in estimators._inertia)."""
    p = model.params
    ms = p.cable_mass if model.include_cable_mass else 0.0
    qa, qb = q + h * qd, q - h * qd
    us = [np.array([math.cos(f), math.sin(f), 0.0]) for f in kin.CABLE_PHASES]

    def body(s):
        s = np.array([s])
        ra, rb = kin.backbone_points(qa, s)[0], kin.backbone_points(qb, s)[0]
        ea, eb = kin.backbone_rotations(qa, s)[0], kin.backbone_rotations(qb, s)[0]
        e0 = kin.backbone_rotations(q, s)[0]
        v = (ra - rb) / (2 * h)
        w = _vee((ea - eb) / (2 * h) @ e0.T)
        t = p.backbone_mass * v @ v
        for u in us:
            vj = (ra + p.pitch_radius * ea @ u - rb - p.pitch_radius * eb @ u) / (2 * h)
            t += ms * vj @ vj
        w_body = e0.T @ w  # ω in the section frame; section inertia diag(D²/16, D²/16, D²/8) per mass
        for mass, dia in ((p.backbone_mass, p.backbone_diameter), (3 * ms, p.cable_diameter)):
            t += mass * (dia**2 / 16 * (w_body[0] ** 2 + w_body[1] ** 2) + dia**2 / 8 * w_body[2] ** 2)
        return 0.5 * t

    total = quad(body, 0.0, 1.0, epsabs=1e-18, epsrel=1e-11, limit=100)[0]
    dl = (model.actuation_displacements(qa) - model.actuation_displacements(qb)) / (2 * h)
    total += 0.5 * np.sum((ms + model.hanging_masses) * dl**2)
    if model.include_disc_mass:
        n = p.n_sections
        s = np.arange(1, n + 1) / n
        v = (kin.backbone_points(qa, s) - kin.backbone_points(qb, s)) / (2 * h)
        ra, rb, r0 = (kin.backbone_rotations(x, s) for x in (qa, qb, q))
        i_perp = p.disc_mass * (3 * p.disc_radius**2 + p.disc_thickness**2) / 12
        inertia = np.diag([i_perp, i_perp, p.disc_mass * p.disc_radius**2 / 2])
        for k in range(n):
            wb = r0[k].T @ _vee((ra[k] - rb[k]) / (2 * h) @ r0[k].T)
            total += 0.5 * p.disc_mass * v[k] @ v[k] + 0.5 * wb @ inertia @ wb
    return total


def _mass_by_polarisation(model, q):
    e = np.eye(3)
    t = [_kinetic_energy_quadrature(model, q, e[i]) for i in range(3)]
    m = np.diag([2 * x for x in t])
    for i in range(3):
        for j in range(i + 1, 3):
            m[i, j] = m[j, i] = _kinetic_energy_quadrature(model, q, e[i] + e[j]) - t[i] - t[j]
    return m


MODELS = {
    "paper": AnalyticModel(P7),
    "discs+weights": AnalyticModel(P7, include_disc_mass=True, hanging_masses=(0.5, 0.0, 0.2)),
    "3disc-no-cable-mass": AnalyticModel(P3, include_cable_mass=False, hanging_masses=(0.1, 0.3, 0.0)),
}


@pytest.mark.parametrize("name", MODELS)
@pytest.mark.parametrize("qi", [0, 2, 3, 4])
def test_mass_matrix_equals_hessian_of_quadratured_energy(name, qi):
    model, q = MODELS[name], POSES[qi]
    m = model.mass_matrix(q)
    ref = _mass_by_polarisation(model, q)
    # relative to √(M_ii M_jj); at β = 1e-9, M_γγ ~ β² has no significant digits by finite
    # differences, so diagonals are floored at 1e-6 max(diag) (M(β=0) is checked exactly below)
    dg = np.maximum(np.diag(ref), 1e-6 * np.max(np.diag(ref)))
    scale = np.sqrt(np.outer(dg, dg))
    assert np.max(np.abs(m - ref) / scale) <= 1e-6
    # SPD: M_γγ ~ β² sits below rounding at β = 1e-9, so test S M S, S = diag(1, 1/β, 1)
    s = np.diag([1.0, 1.0 / max(q[0], 1e-300), 1.0])
    assert np.all(np.linalg.eigvalsh(s @ m @ s) > 0) and np.array_equal(m, m.T)


def test_backbone_alone_straight_limit():
    """Analytic limit: M_ββ(β=0) = m L²/20 (K1(0) = 0.15) plus the sections' rotation m D²/48."""
    model = AnalyticModel(P7, include_cable_mass=False)
    lc = 0.37
    mp, dia = P7.backbone_mass, P7.backbone_diameter
    m0 = model.mass_matrix([0.0, 0.3, lc])
    assert m0[0, 0] - mp * dia**2 / 48 == pytest.approx(mp * lc**2 / 20, rel=1e-13)
    assert m0[2, 2] == pytest.approx(mp / 3, rel=1e-13)   # rigid axial stretch of a uniform rod: ∫σ² = 1/3
    assert m0[1, 1] == 0.0 and m0[0, 2] == pytest.approx(0.0, abs=1e-18)
    for b in (1e-9, 1e-6, 1e-3):  # continuity through the series: |M(β) − M(0)| = O(β)
        assert np.max(np.abs(model.mass_matrix([b, 0.3, lc]) - m0)) <= b * np.max(np.abs(m0))


@pytest.mark.parametrize("name", MODELS)
def test_mass_derivative_and_christoffel_structure(name):
    model = MODELS[name]
    rng = np.random.default_rng(3)
    for q in POSES[:1] + POSES[2:]:
        qd = rng.normal(size=3) * [1.0, 2.0, 1e-3]
        m, dm = model.mass_matrix_derivative(q)
        for k, h in enumerate((1e-6, 1e-6, 1e-7)):
            e = np.zeros(3)
            e[k] = h
            fd = (model.mass_matrix(q + e) - model.mass_matrix(q - e)) / (2 * h)
            assert np.max(np.abs(dm[k] - fd)) <= 1e-6 * np.max(np.abs(m)) + 1e-7 * np.max(np.abs(fd))
        h = 1e-6
        mdot = (model.mass_matrix(q + h * qd) - model.mass_matrix(q - h * qd)) / (2 * h)
        c = model.coriolis_matrix(q, qd)
        skew = mdot - 2 * c
        assert np.max(np.abs(skew + skew.T)) <= 1e-6 * np.max(np.abs(mdot))
        # EFOGM term: Cᵀq̇ = ½ q̇ᵀ ∂M/∂q q̇ with ∂M/∂q by finite differences
        half = np.array([0.5 * qd @ ((model.mass_matrix(q + h * ei) - model.mass_matrix(q - h * ei)) / (2 * h)) @ qd
                         for ei in np.eye(3)])
        mrt = model.momentum_rate_terms(q, qd)
        np.testing.assert_allclose(mrt, c.T @ qd, rtol=1e-12, atol=1e-18)
        assert np.max(np.abs(mrt - half)) <= 1e-6 * np.max(np.abs(half)) + 1e-15


def test_batch_paths_equal_single():
    model = MODELS["discs+weights"]
    rng = np.random.default_rng(5)
    qs = np.column_stack([rng.uniform(-0.5, 2.0, 20), rng.uniform(-3, 3, 20), rng.uniform(0.36, 0.37, 20)])
    qs[0, 0] = 0.0
    qds = rng.normal(size=(20, 3))
    f = rng.uniform(0, 5, (20, 3))
    batch = (model.mass_matrix(qs), model.coriolis_matrix(qs, qds), model.momentum_rate_terms(qs, qds),
             model.forward_dynamics(qs, qds, f), model.friction_force(qs, qds, f), model.kinetic_energy(qs, qds))
    for i in range(20):
        single = (model.mass_matrix(qs[i]), model.coriolis_matrix(qs[i], qds[i]),
                  model.momentum_rate_terms(qs[i], qds[i]), model.forward_dynamics(qs[i], qds[i], f[i]),
                  model.friction_force(qs[i], qds[i], f[i]), model.kinetic_energy(qs[i], qds[i]))
        for b, s in zip(batch, single):
            np.testing.assert_allclose(b[i], s, rtol=1e-12, atol=1e-16)


@pytest.mark.slow
@pytest.mark.parametrize("weights", [(0.0, 0.0, 0.0), (0.5, 0.0, 0.2)])
def test_energy_conservation_free_motion(weights):
    """Constant tensions, no wrench, no friction: T + V − F_tot·ΔL is conserved (drift ≤ 1e-6)."""
    model = AnalyticModel(P7, hanging_masses=weights, include_disc_mass=any(weights), friction=False)
    f = np.array([2.0, 0.5, 1.0])
    q_eq = model.solve_static(f)
    q0 = q_eq + np.array([0.05, 0.3, 0.0])
    t = np.linspace(0.0, 2.0, 201)
    # tight on the bending states; the ~7000 rad/s axial mode holds ~1e-10 J, so 1e-10 m /
    # 1e-6 m/s on (Lc − L0, L̇c) bound its energy error far below 1e-6 of the swing
    atol = [1e-13, 1e-13, 1e-10, 1e-11, 1e-11, 1e-6]
    traj = model.simulate(t, q0, np.zeros(3), f, rtol=1e-12, atol=atol)
    e = model.total_energy(traj.q, traj.qd, f)
    swing = np.max(model.kinetic_energy(traj.q, traj.qd))
    assert swing > 1e-4  # it really moved
    assert np.max(np.abs(e - e[0])) / swing <= 1e-6


def test_friction_dissipates_and_is_capstan_sized():
    model = AnalyticModel(P7, hanging_masses=(0.5, 0.0, 0.0))
    mu, n = P7.friction_coefficient, P7.n_sections
    q = np.array([0.4, 0.2, 0.3699])
    f = np.array([1.0, 2.0, 0.5])
    rng = np.random.default_rng(11)
    for _ in range(20):
        qd = rng.normal(size=3) * [1.0, 1.0, 1e-3]
        assert model.friction_force(q, qd, f) @ qd >= 0.0
    # fast pure sliding along D_j: |Q_f| = Σ_j f_j D_j sign(ΔL̇_j) with f_j = F_j (e^{μη} − 1)
    qd = np.array([10.0, 0.0, 0.0])
    dmat = model.actuation_matrix(q)
    eta = q[0] * (1 - 1 / (2 * n))
    expect = dmat @ ((f + [0.5 * 9.81, 0, 0]) * (math.exp(mu * eta) - 1) * np.sign(dmat.T @ qd))
    np.testing.assert_allclose(model.friction_force(q, qd, f), expect, rtol=1e-9)
    assert np.all(AnalyticModel(P7, friction=False).friction_force(q, qd, f) == 0.0)
    # in a free motion with friction, the conserved quantity decreases monotonically
    fm = AnalyticModel(P7)
    t = np.linspace(0, 0.25, 51)
    q_eq = fm.solve_static(f)
    traj = fm.simulate(t, q_eq + [0.05, 0.0, 0.0], np.zeros(3), f, rtol=1e-10,
                       atol=[1e-12, 1e-12, 1e-10, 1e-10, 1e-10, 1e-6])
    e = fm.total_energy(traj.q, traj.qd, f)
    assert np.all(np.diff(e) <= 1e-12 * abs(e[0])) and e[-1] < e[0]


def test_cable_tension_matches_weight_acceleration():
    """Gauge reading m_j (g − ΔL̈_j) + F_j with ΔL̈_j from finite differences of ΔL(q(t))."""
    model = AnalyticModel(P7, hanging_masses=(0.5, 0.2, 0.0), friction=False)
    f = np.array([0.0, 0.0, 1.0])
    t = np.linspace(0.0, 0.2, 2001)
    traj = model.simulate(t, model.solve_static(f) + [0.05, 0.1, 0], np.zeros(3), f, rtol=1e-11, atol=1e-14)
    dl = model.actuation_displacements(traj.q)
    dt = t[1] - t[0]
    ddl = (dl[2:] - 2 * dl[1:-1] + dl[:-2]) / dt**2
    qdd = model.forward_dynamics(traj.q[1:-1], traj.qd[1:-1], np.broadcast_to(f, (1999, 3)))
    gauge = model.cable_tension(traj.q[1:-1], traj.qd[1:-1], qdd, np.broadcast_to(f, (1999, 3)))
    expect = model.hanging_masses * (9.81 - ddl) + f
    assert np.max(np.abs(gauge - expect)[:, :2]) <= 1e-3 * np.max(np.abs(0.5 * ddl[:, 0]))
    assert np.max(np.abs(ddl[:, 0])) > 0.1  # a real swing
    static = model.cable_tension(traj.q[0], np.zeros(3), np.zeros(3), f)
    np.testing.assert_allclose(static, [0.5 * 9.81, 0.2 * 9.81, 1.0], rtol=1e-15)


@pytest.mark.parametrize("call, match", [
    (lambda m: m.mass_matrix([0.1, 0.2]), "shape"),
    (lambda m: m.coriolis_matrix([0.1, 0.2, 0.3], [0.0, np.nan, 0.0]), "NaN"),
    (lambda m: m.forward_dynamics([0.1, 0.2, 0.3], [0, 0, 0], [1.0, -1.0, 0.0]), "tensions"),
    (lambda m: m.friction_force([0.1, 0.2, 0.3], [0, 0, 0], [1.0, 1.0]), "tensions"),
    (lambda m: m.kinetic_energy([0.1, 0.2, 0.3], np.zeros((2, 3))), "qd"),
    (lambda m: m.simulate([0.0], [0.1, 0.2, 0.3], [0, 0, 0], [1, 1, 1]), "t_eval"),
    (lambda m: m.forward_dynamics([0.1, 0.2, 0.3], [0, 0, 0], [1, 1, 1], wrench=[1, 2, 3]), "wrench"),
])
def test_invalid_dynamics_inputs(call, match):
    with pytest.raises(ValueError, match=match):
        call(MODELS["paper"])


def test_total_tensions_of_a_long_series_equal_the_broadcast_sum():
    """total_tensions' column-by-column path for (S, 3) series against tensions + m g broadcast:
    the same bytes for a constant (zero-stride) input, a random and a non-contiguous one, −0.0
    included; short, 1-D and 3-D inputs take the broadcast itself."""
    from estimators import AnalyticModel
    from models import load_robot
    rng = np.random.default_rng(5)
    r = rng.normal(size=(500, 3))
    r[3] = -0.0
    inputs = (np.broadcast_to(np.zeros(3), (700, 3)), r, np.asfortranarray(r), r[::2], r[:10], r[0],
              r.reshape(50, 10, 3))
    for masses in ([0.5, 0.0, 0.2], [0.0, 0.0, 0.0], [0.3, 0.3, 0.3]):   # unequal, none (scalar path), equal
        model = AnalyticModel(load_robot("paper-7disc"), hanging_masses=masses)
        for t in inputs:
            out = model.total_tensions(t)
            ref = np.asarray(t, dtype=float) + model.total_tensions(np.zeros(3))
            assert out.shape == ref.shape and out.tobytes() == ref.tobytes() and out.flags.c_contiguous
