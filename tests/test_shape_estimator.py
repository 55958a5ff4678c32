"""DiscreteRod statics and the SAFE observer (estimators/shape).

Independent answers: finite differences of the energy (gradient) and of the gradient
(Hessian); the settled MuJoCo twin (a separate implementation of the same discrete
mechanics: equal at equal discretisation, and off by the Richardson-predicted O(1/N²)
remainder at another); the χ² distribution of the NEES of a filter fed with data from its
own model.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2

from estimators import MeasurementLog
from estimators.measurement import Measurement
from estimators.projection import Prior
from estimators.shape import FORCE_PRIOR, SAFE, DiscreteRod
from estimators.shape.law import SmoothedMoment
from estimators.modulus import modulus_law
from models import load_robot

ROBOT = load_robot("paper-7disc")


def _random_q(rod, seed):
    rng = np.random.default_rng(seed)
    q = rng.normal(0.0, 0.05, rod.nq)
    q[0::4] *= 1e-3                                   # axial: m
    return q


@pytest.mark.parametrize("law", ["constant", "eq46"])
def test_gradient_and_hessian_match_finite_differences(law):
    rod = DiscreteRod(ROBOT, elements_per_section=2, modulus=law)
    q = _random_q(rod, 3)
    tensions, wrench = np.array([5.0, 1.0, 0.5]), np.array([0.3, -0.5, 0.8, 0, 0, 0])
    st = rod.state(q, tensions, wrench)
    g_fd, h_fd = np.zeros(rod.nq), np.zeros((rod.nq, rod.nq))
    for i in range(rod.nq):
        dq = np.zeros(rod.nq)
        dq[i] = 1e-9 if i % 4 == 0 else 1e-7          # central differences, O(h²) + rounding
        plus, minus = rod.state(q + dq, tensions, wrench), rod.state(q - dq, tensions, wrench)
        g_fd[i] = (plus.energy - minus.energy) / (2 * dq[i])
        h_fd[:, i] = (plus.gradient - minus.gradient) / (2 * dq[i])
    assert np.abs(st.gradient - g_fd).max() <= 1e-7 * np.abs(g_fd).max()
    assert np.abs(st.hessian - h_fd).max() <= 1e-8 * np.abs(h_fd).max()
    assert np.array_equal(st.hessian, st.hessian.T)


def test_compiled_state_equals_numpy_reference():
    rod = DiscreteRod(ROBOT, elements_per_section=3, modulus="eq46")
    q = _random_q(rod, 5)
    tensions, wrench = np.array([5.0, 0.0, 0.5]), np.array([0.3, -0.5, 0.8, 0.01, 0.02, -0.03])
    a, b = rod.state(q, tensions, wrench), rod.state_reference(q, tensions, wrench)
    for name in ("energy", "gradient", "hessian", "tip_position", "tip_rotation", "pose_jacobian",
                 "cable_lengths", "length_jacobian", "wrap_angles"):
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        assert np.abs(x - y).max() <= 1e-12 * max(1.0, np.abs(y).max()), name


def test_pose_and_length_jacobians_match_finite_differences():
    rod = DiscreteRod(ROBOT, elements_per_section=3)
    q = _random_q(rod, 4)
    st = rod.state(q, np.zeros(3), hessian=False)
    for i in (1, 6, 30, 71):
        dq = np.zeros(rod.nq)
        dq[i] = 1e-7
        plus, minus = rod.state(q + dq, np.zeros(3), hessian=False), rod.state(q - dq, np.zeros(3), hessian=False)
        dp = (plus.tip_position - minus.tip_position) / 2e-7
        drot = (plus.tip_rotation - minus.tip_rotation) / 2e-7 @ st.tip_rotation.T   # [ω]×
        omega = np.array([drot[2, 1], drot[0, 2], drot[1, 0]])
        dl = (plus.cable_lengths - minus.cable_lengths) / 2e-7
        np.testing.assert_allclose(st.pose_jacobian[:, i], np.concatenate([dp, omega]), atol=1e-7)
        np.testing.assert_allclose(st.length_jacobian[:, i], dl, atol=1e-7)


def test_smoothed_law_is_consistent_and_exact_where_linear():
    law = SmoothedMoment(modulus_law("eq46", youngs_modulus=4.8e10, martensite_modulus=3.15e10))
    beta = np.linspace(0.01, 2.5, 400)
    u, m, _ = law(beta)
    up, _, _ = law(beta + 1e-6)
    um, _, _ = law(beta - 1e-6)
    np.testing.assert_allclose((up - um) / 2e-6, m, rtol=1e-6)               # U_h' = m_h
    assert np.all(np.diff(m) >= 0)                                            # monotone
    const = SmoothedMoment(modulus_law("constant", youngs_modulus=4.8e10, martensite_modulus=3.15e10))
    np.testing.assert_allclose(const(beta)[1], 4.8e10 * beta, rtol=1e-9)      # m = E β
    np.testing.assert_allclose(law(np.array([0.1]))[1], 4.8e10 * 0.1, rtol=1e-9)  # away from breaks


def _moment_table_reference(law, half_width=0.01, step=2e-4, beta_max=2 * np.pi):
    """SmoothedMoment's tables (grid, m, slope, u) by the module doc's formulas over whole arrays."""
    fine = np.arange(-half_width - step, beta_max + half_width + 2 * step, step / 20)
    m = np.asarray(law(fine), dtype=float) * fine
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (m[1:] + m[:-1]) * np.diff(fine))])
    grid = np.arange(0.0, beta_max + step, step)
    mh = (np.interp(grid + half_width, fine, cum) - np.interp(grid - half_width, fine, cum)) / (2 * half_width)
    mh[0] = 0.0
    mh = np.maximum.accumulate(mh)
    return grid, mh, np.diff(mh) / step, np.concatenate([[0.0], np.cumsum(0.5 * (mh[1:] + mh[:-1]) * step)])


_LAWS = [modulus_law(n, youngs_modulus=4.8e10, martensite_modulus=3.15e10) for n in ("constant", "eq45", "eq46")] \
    + [modulus_law(lambda b: 4.6e10 - 1e9 * np.tanh(b), youngs_modulus=1.0, martensite_modulus=1.0)]


@pytest.mark.parametrize("law", _LAWS, ids=lambda law: law.name)
@pytest.mark.parametrize("grid", [{}, {"half_width": 0.2}, {"half_width": 0.05, "step": 1e-3, "beta_max": 3.0}])
def test_moment_table_built_by_blocks_equals_the_whole_array_formulas(law, grid):
    table = SmoothedMoment(law, **grid)
    for name, want in zip(("grid", "m", "slope", "u"), _moment_table_reference(law, **grid)):
        assert np.array_equal(getattr(table, name), want), name
    assert table.matches(law, **{"half_width": 0.01, **grid})
    assert not table.matches(law, **{**{"half_width": 0.01, **grid}, "step": 1e-4})


@pytest.mark.parametrize("start, stop, delta", [(-0.0102, 2 * np.pi + 0.0104, 1e-5), (-0.201, 3.202, 5e-5),
                                                 (-0.0032, 0.5, 3e-6), (0.0, 1.0, 0.1)])
def test_fine_grid_blocks_equal_numpy_arange(start, stop, delta):
    from estimators.shape.law import _fine_block

    want = np.arange(start, stop, delta)
    assert math.ceil((stop - start) / delta) == want.size
    cuts = sorted({0, 1, 2, 3, min(1000, want.size), want.size // 2, want.size})
    got = np.concatenate([_fine_block(start, delta, lo, hi) for lo, hi in zip(cuts, cuts[1:]) if hi > lo])
    assert np.array_equal(got, want)


def test_moment_factor_on_a_sorted_grid_equals_the_general_one():
    law = modulus_law("eq45", youngs_modulus=4.8e10, martensite_modulus=3.15e10)
    rng = np.random.default_rng(0)
    breaks = np.asarray(law.breaks)
    beta = np.sort(np.concatenate([rng.uniform(-1.0, 1.0, 5000), breaks, -breaks, np.nextafter(breaks, 2),
                                   np.nextafter(-breaks, -2), [-0.0, 0.0, 7.0, -7.0]]))
    assert np.array_equal(law.moment_factor_sorted(beta), law.moment_factor(beta))
    for part in (beta[beta < 0], beta[beta >= 0], beta[:0], beta[(beta > 0.15) & (beta < 0.35)]):
        assert np.array_equal(law.moment_factor_sorted(part), law.moment_factor(part))


def test_rods_share_a_moment_table_only_of_their_law():
    rod = DiscreteRod(ROBOT, modulus="eq46")
    shared = DiscreteRod(ROBOT, modulus="eq46", elements_per_section=2, moment_table=rod.moment)
    assert shared.moment is rod.moment
    with pytest.raises(ValueError, match="moment_table"):
        DiscreteRod(ROBOT, modulus="eq45", moment_table=rod.moment)
    with pytest.raises(ValueError, match="moment_table"):
        DiscreteRod(ROBOT, modulus="eq46", law_smoothing=0.02, moment_table=rod.moment)


def test_observers_of_one_run_share_one_moment_table_and_filter_as_with_their_own():
    from estimators import AnalyticModel
    from estimators.projection import PAPER_PRIOR
    from scenarios.experiments.pipeline import build_observers

    model = AnalyticModel(ROBOT, modulus="eq46")
    obs = build_observers(model, estimators=("IFS", "SAFE", "SAFE-Fz0"), lc_modes=("constant",),
                          q_source="orientation", prior=PAPER_PRIOR)
    safe, fz0 = (obs[k] for k in obs if k.estimator.startswith("SAFE"))
    assert fz0.rod.moment is safe.rod.moment and safe.rod.moment.matches(model.modulus, half_width=0.01)
    data = _synthetic_log(safe.rod, 1, n=8)
    log = MeasurementLog.from_measurements([_measurement(t, p, r, tens) for t, p, r, tens, _ in data])
    own = type(fz0)(model)
    assert own.rod.moment is not safe.rod.moment
    assert np.array_equal(fz0.batch(log).wrench, own.batch(log).wrench)


@pytest.mark.slow
def test_statics_against_the_settled_twin():
    """Two independent discretisations converge to one continuum answer.

    The twin (ball joints, exact relative-rotation energy, order 2 in N) at k = 2 and 4
    elements per section is extrapolated to k → ∞ (Richardson, order 2); the rod at k = 6,
    12, 24 with its observed order. The two limits must agree within the size of the last
    corrections (what each extrapolation can still be off by), although the raw tips differ
    by ~0.1 mm at the twin's default k = 2.
    """
    from twin import Twin

    wrench = np.array([0.5, 0.3, -0.2, 0, 0, 0])
    twin_tip, tensions = {}, None
    for k in (2, 4):
        twin = Twin.from_robot(ROBOT, material="linear", friction=False, hanging_masses=(0.4, 0.1, 0.0),
                               seed=0, elements_per_section=k)
        twin.set_tip_wrench(wrench)
        twin.settle(tol=1e-9)
        truth = twin.truth()
        twin_tip[k], tensions = truth.tip_position, truth.tensions
    rod_tip = {k: DiscreteRod(ROBOT, elements_per_section=k).solve_static(tensions, wrench)[1].tip_position
               for k in (6, 12, 24)}
    twin_limit = twin_tip[4] + (twin_tip[4] - twin_tip[2]) / 3
    order = np.log2(np.linalg.norm(rod_tip[6] - rod_tip[12]) / np.linalg.norm(rod_tip[12] - rod_tip[24]))
    rod_limit = rod_tip[24] + (rod_tip[24] - rod_tip[12]) / (2**order - 1)
    tol = np.linalg.norm(rod_tip[24] - rod_tip[12]) + 0.1 * np.linalg.norm(twin_tip[4] - twin_tip[2])
    print(f"limits differ by {(twin_limit - rod_limit) * 1e6} um (tolerance {tol * 1e6:.1f} um; "
          f"twin k=2 vs rod k=3: {(twin_tip[2] - DiscreteRod(ROBOT, elements_per_section=3).solve_static(tensions, wrench)[1].tip_position) * 1e3} mm)")
    assert 1.0 < order < 3.0
    assert np.linalg.norm(twin_limit - rod_limit) <= tol


def _synthetic_log(rod, seed, n=150, rate=120.0, sigma_w=0.1, sigma0=0.3, noise=(0.2e-3, 5e-3, 0.01)):
    """Frictionless data from the rod itself: force random walk, tensions constant, lab noise."""
    rng = np.random.default_rng(seed)
    tensions = np.array([4.9, 0.0, 0.0])
    f = rng.normal(0.0, sigma0, 3)
    q, out = None, []
    for k in range(n):
        if k:
            f = f + rng.normal(0.0, sigma_w / np.sqrt(rate), 3)
        q, st = rod.solve_static(tensions, np.concatenate([f, np.zeros(3)]), q, tol=1e-11)
        w = rng.normal(0.0, noise[1], 3)
        a = np.linalg.norm(w)
        kx = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        rot = np.eye(3) + np.sin(a) / a * kx + (1 - np.cos(a)) / a**2 * kx @ kx
        out.append((k / rate, st.tip_position + rng.normal(0.0, noise[0], 3), st.tip_rotation @ rot,
                    tensions + rng.normal(0.0, noise[2], 3), f.copy()))
    return out


def _measurement(t, p, r, tensions):
    return Measurement(time=t, tip_position=p, tip_rotation=r, tensions=tensions)


@pytest.mark.slow
def test_nees_is_chi_square_on_data_from_the_model():
    seeds, errors = 8, []
    for seed in range(seeds):
        safe = SAFE(ROBOT, friction=False, model_noise=0.0, process_noise=0.1, initial_std=0.3)
        data = _synthetic_log(safe.rod, seed)
        nees = []
        for t, p, r, tens, f in data:
            e = safe.update(_measurement(t, p, r, tens))
            err = e.wrench[:3] - f
            nees.append(err @ np.linalg.solve(e.covariance[:3, :3], err))
        errors.append(nees)
    avg = np.mean(errors, axis=0)                     # over seeds, per sample: ~ χ²(3S)/S
    lo, hi = chi2.ppf([0.025, 0.975], 3 * seeds) / seeds
    inside = np.mean((avg >= lo) & (avg <= hi))
    print(f"NEES mean {avg.mean():.3f} (3 expected); {inside:.2%} of samples in [{lo:.2f}, {hi:.2f}]")
    assert inside >= 0.85                             # 95 % expected; linearisation costs a few


def test_batch_equals_update_loop_and_covariance_is_reported():
    safe = SAFE(ROBOT, prior=Prior(selection=np.diag([0.0, 0, 1, 1, 1, 1]), target=np.zeros(6)))
    data = _synthetic_log(safe.rod, 0, n=12)
    ms = [_measurement(t, p, r, tens) for t, p, r, tens, _ in data]
    log = MeasurementLog.from_measurements(ms)
    out = safe.batch(log)
    safe.reset()
    loop = [safe.update(m) for m in ms]
    np.testing.assert_array_equal(out.wrench, [e.wrench for e in loop])
    np.testing.assert_array_equal(out.covariance, [e.covariance for e in loop])
    assert out.covariance.shape == (12, 6, 6)
    assert np.all(out.wrench[:, 2:] == 0.0) and np.all(out.covariance[:, 2:, :] == 0.0)   # prior: Fz = 0, M = 0
    assert np.all(np.linalg.eigvalsh(out.covariance[:, :2, :2]) > 0)


def test_compiled_filter_equals_the_python_reference_step_by_step(monkeypatch):
    """The compiled filter (batch, and update on one sample) against SAFE._update_reference:
    the same numbers, bit for bit, through friction, a load step that takes the warm Newton
    step too far (converged solve first) and fails the χ² gate (iterated update), and a
    batch continued from the previous samples (reset=False)."""
    from estimators.shape import observer

    data = _synthetic_log(DiscreteRod(ROBOT), 2, n=40)
    ms = [_measurement(t, p, r, tens * (1.6 if k >= 25 else 1.0)) for k, (t, p, r, tens, _) in enumerate(data)]
    log = MeasurementLog.from_measurements(ms)
    safe = SAFE(ROBOT, modulus="eq46")
    fast = safe.batch(log.segment(0, 20))
    fast_rest = safe.batch(log.segment(20, 40), reset=False)
    safe.reset()
    singles = [safe.update(m) for m in ms]
    calls = {"solve_static": 0, "linearise": 0}

    def counting(name, fn):
        def wrapped(*args, **kwargs):
            calls[name] += 1
            return fn(*args, **kwargs)
        return wrapped

    monkeypatch.setattr(observer, "solve_static", counting("solve_static", observer.solve_static))
    monkeypatch.setattr(SAFE, "_linearise", counting("linearise", SAFE._linearise))
    safe.reset()
    ref = [safe._update_reference(m) for m in ms]
    assert calls["solve_static"] >= 1 and calls["linearise"] > len(ms)     # both branches taken
    assert np.any([np.abs(r.wrench).max() > 0 for r in ref]) and np.any(safe.friction_state != 0)
    for name in ("wrench", "tau", "q", "covariance"):
        want = np.array([getattr(r, name) for r in ref])
        np.testing.assert_array_equal(np.concatenate([getattr(fast, name), getattr(fast_rest, name)]), want, name)
        np.testing.assert_array_equal(np.array([getattr(e, name) for e in singles]), want, name)


def test_bad_input_raises():
    with pytest.raises(ValueError, match="elements_per_section"):
        DiscreteRod(ROBOT, elements_per_section=0)
    with pytest.raises(ValueError, match="nothing to estimate"):
        SAFE(ROBOT, prior=Prior(selection=np.ones(6), target=np.zeros(6)))
    with pytest.raises(ValueError, match="model_or_robot"):
        SAFE("paper-7disc")
    with pytest.raises(ValueError, match="process_noise"):
        SAFE(ROBOT, process_noise=-1.0)
    safe = SAFE(ROBOT)
    with pytest.raises(ValueError, match="tensions"):
        safe.update(_measurement(0.0, np.array([0, 0, 0.37]), np.eye(3), np.array([-1.0, 0, 0])))
    bad = MeasurementLog.from_measurements([_measurement(t, np.array([0, 0, 0.37]), np.eye(3), np.array([1.0, -t, 0]))
                                            for t in (0.0, 0.5)])
    with pytest.raises(ValueError, match="tensions must be >= 0.*-0.5"):
        safe.batch(bad)                                # checked once per batch, before any sample
    assert safe.q is None
    with pytest.raises(ValueError, match="tensions"):
        safe.rod.solve_static([np.nan, 0, 0])


def test_straight_robot_without_load_gives_zero_force():
    safe = SAFE(ROBOT, prior=FORCE_PRIOR)
    e = safe.update(_measurement(0.0, np.array([0.0, 0.0, ROBOT.length]), np.eye(3), np.zeros(3)))
    np.testing.assert_allclose(e.wrench, 0.0, atol=1e-9)
    assert np.all(np.isfinite(e.tau)) and np.all(np.isfinite(e.q))


@pytest.mark.slow
def test_noise_free_x_push_with_fz0_prior_within_the_model_mismatch():
    """Paper x-push (500 g on cable 1, +X ramp 0 → 1.5 N over 20 s), lab noise off.

    Bound: the model mismatch as a force. At 8 instants of the push the rod is solved with
    the twin's true tensions (less the capstan friction of a cable sliding out, as it does
    while the push bends the robot further) and true force; the tip-position mismatch, mapped
    through the rod's tip compliance ∂p/∂(Fx, Fy) by least squares, is the force error of a
    perfect observer of this model. SAFE's Fx MAE must not exceed its mean.
    """
    from twin import Twin

    twin = Twin.from_robot(ROBOT, material="eq46", friction=True, hanging_masses=(0.5, 0, 0), seed=0,
                           mocap_position_noise=0.0, mocap_orientation_noise=0.0, tension_noise=0.0)
    twin.settle()
    t0 = twin.time

    def push(tw, m):
        f = 1.5 * np.clip((m.time - t0 + 0.5 / 120 - 1.0) / 20.0, 0.0, 1.0)
        tw.set_tip_wrench([f, 0, 0, 0, 0, 0])

    log = MeasurementLog.from_measurements(twin.run(22.0, callback=push))
    window = log.time - t0 >= 1.0 - 1e-9
    rod = DiscreteRod(ROBOT, elements_per_section=3, modulus="eq46")
    q, equivalent = None, []
    for i in np.linspace(np.flatnonzero(window)[0], len(log) - 1, 8).astype(int):
        tensions, wrench = log.true_tensions[i], log.true_wrench[i]
        q, st = rod.solve_static(tensions, wrench, q)
        sliding = tensions * np.expm1(ROBOT.friction_coefficient * st.wrap_angles)
        q, st = rod.solve_static(tensions - sliding, wrench, q)
        compliance = st.pose_jacobian[:3] @ np.linalg.solve(st.hessian, st.pose_jacobian[:2].T)
        equivalent.append(np.linalg.lstsq(compliance, log.true_tip_position[i] - st.tip_position, rcond=None)[0])
    bound = float(np.mean(np.abs(np.array(equivalent)[:, 0])))
    safe = SAFE(ROBOT, modulus="eq46", prior=Prior(selection=np.diag([0.0, 0, 1, 1, 1, 1]), target=np.zeros(6)))
    out = safe.batch(log)
    mae_x = float(np.mean(np.abs(out.wrench[window, 0] - log.true_wrench[window, 0])))
    print(f"noise-free x-push, Fz = 0 prior: Fx MAE {mae_x:.4f} N, model mismatch as force {bound:.4f} N")
    assert mae_x <= bound
