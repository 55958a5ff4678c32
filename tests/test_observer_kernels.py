"""The compiled observer kernels against a numpy reference written from the equations.

The reference evaluates each observer over a whole log with the vectorised AnalyticModel
methods (K, D, M q̇, Cᵀq̇, Q_f), plain-loop recurrences for the q̇ filter and the EFOGM
residual, and eq 31 by :func:`estimators.projection.project_reference` (pinv, written
literally). The kernels must agree to 1e-9 relative (of each series' largest entry, with a
floor for the terms that cancel), on both routings, with discs, weights and priors that take
the closed form and the KKT route; the batch must equal the update loop exactly.
"""

import math

import numpy as np
import pytest

from estimators import AnalyticModel, MeasurementLog
from estimators.observers import EFOGM, EIFS, IFS
from estimators.observers import FRICTION_CUTOFF_HZ as EFOGM_FRICTION_CUTOFF_HZ
from estimators.observers import FRICTION_DEADBAND as EFOGM_FRICTION_DEADBAND
from estimators.projection import PAPER_PRIOR, Prior, project_reference
from models import load_robot
from scenarios.bench.estimators import synthetic_log

RTOL = 1e-9
FORCE_PRIOR = Prior(selection=np.diag([0.0, 0, 0, 1, 1, 1]), target=np.zeros(6))
COUPLED_PRIOR = Prior(selection=np.array([[2.0, 0.5, 0, 0, 0, 0], [0.5, 1, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0],
                                          [0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 0, 0, 0, 1]]),
                      target=np.array([0.5, 0.0, 1.0, 0, 0, 0]))
MODELS = {"arc": dict(), "chord-discs": dict(routing="chord", include_disc_mass=True),
          "weights": dict(hanging_masses=(0.5, 0.0, 0.2), modulus="eq45")}


def _velocity(t, q, fc):
    qd, out = np.zeros(3), np.zeros_like(q)
    for k in range(1, len(t)):
        dt = t[k] - t[k - 1]
        dq = q[k] - q[k - 1]
        dq[1] = (dq[1] + math.pi) % (2 * math.pi) - math.pi
        a = math.exp(-2 * math.pi * fc * dt)
        qd = a * qd + (1 - a) * dq / dt
        out[k] = qd
    return out


def _trend(t, qd, fs):
    """q̇s_k = b q̇s_{k−1} + (1 − b) q̇_k, b = e^{−2π f_s Δt}, q̇s_0 = q̇_0 (f_s = 0: q̇ itself)."""
    if fs == 0.0:
        return qd
    out = qd.copy()
    for k in range(1, len(t)):
        b = math.exp(-2 * math.pi * fs * (t[k] - t[k - 1]))
        out[k] = b * out[k - 1] + (1 - b) * qd[k]
    return out


def _friction_deadband(model, q, qs, f, deadband):
    """Q_f = Σ_j F_tot,j (e^{μη} − 1) tanh(shrink(D_jᵀ q̇s)/v_s) D_j, shrink(v) = sign(v) max(|v| − δ, 0)."""
    dmat = model.actuation_matrix(q)                      # (N, 3 coordinates, 3 cables)
    v = np.einsum("nij,ni->nj", dmat, qs)
    v = np.sign(v) * np.maximum(np.abs(v) - deadband, 0.0)
    eta = np.abs(q[:, 0]) * (1 - 0.5 / model.record.n_sections)
    w = model.total_tensions(f) * np.expm1(model.friction_coefficient * eta)[:, None] \
        * np.tanh(v / model.friction_velocity)
    return np.einsum("nij,nj->ni", dmat, w)


def _reference(model, name, t, q, f, prior, gain=12.0, fc=10.0, friction=True, fs=None, deadband=None):
    """τ̂e (N, 3) and F̂e (N, 6) of the observer ``name`` from the equations (EFOGM's Q_f with
    the sliding trend f_s and deadband δ; default: the observer's)."""
    fs = EFOGM_FRICTION_CUTOFF_HZ if fs is None else fs
    deadband = EFOGM_FRICTION_DEADBAND if deadband is None else deadband
    dmat = model.actuation_matrix(q)
    static = model.stiffness_force(q) - np.einsum("nij,nj->ni", dmat, f)  # eq 33
    if name == "EFOGM":
        qd = _velocity(t, q, fc)
        p = model.generalized_momentum(q, qd)
        u = model.momentum_rate_terms(q, qd) - static  # u = Cᵀq̇ − K − Q_f + D F
        if friction:
            u = u - _friction_deadband(model, q, _trend(t, qd, fs), f, deadband)
        tau, r = np.zeros_like(q), np.zeros(3)
        for k in range(1, len(t)):
            dt = t[k] - t[k - 1]
            a = math.exp(-gain * dt)
            r = a * r + (1 - a) * ((p[k] - p[k - 1]) / dt - 0.5 * (u[k] + u[k - 1]))
            tau[k] = r
    else:
        tau = static
    jac = model.jacobian(q)
    if name == "IFS":  # Fx, Fy from the two bending rows
        ifs = Prior(selection=np.diag([0.0, 0, 1, 1, 1, 1]), target=np.zeros(6))
        wrench = np.array([project_reference(j[:, :2], x[:2], ifs) for j, x in zip(jac, tau)])
    else:
        wrench = np.array([project_reference(j, x, prior) for j, x in zip(jac, tau)])
    return tau, wrench


def _close(new, ref):
    scale = max(np.abs(ref).max(), 1e-12)
    assert np.abs(new - ref).max() <= RTOL * scale, np.abs(new - ref).max() / scale


@pytest.mark.parametrize("config", sorted(MODELS))
@pytest.mark.parametrize("name", ["IFS", "EIFS", "EFOGM"])
@pytest.mark.parametrize("prior_name", ["paper", "force", "coupled"])
def test_kernels_equal_the_numpy_reference(config, name, prior_name):
    model = AnalyticModel(load_robot("paper-7disc"), **MODELS[config])
    log = synthetic_log(model, 240, seed=7)
    prior = {"paper": PAPER_PRIOR, "force": FORCE_PRIOR, "coupled": COUPLED_PRIOR}[prior_name]
    est = {"IFS": IFS, "EIFS": EIFS, "EFOGM": EFOGM}[name](model, lc_mode="measured", prior=prior)
    out = est.batch(log)
    tau, wrench = _reference(model, name, log.time, out.q, log.tensions, prior)
    _close(out.tau, tau)
    _close(out.wrench, wrench)
    est.reset()
    loop = [est.update(log[i]) for i in range(len(log.time))]
    np.testing.assert_array_equal(np.array([e.tau for e in loop]), out.tau)
    np.testing.assert_array_equal(np.array([e.wrench for e in loop]), out.wrench)


def test_efogm_friction_from_the_raw_velocity_equals_the_models_friction_force():
    """f_s = 0, δ = 0: Q_f from q̇ itself, as AnalyticModel.friction_force (the as-built EFOGM)."""
    model = AnalyticModel(load_robot("paper-7disc"), hanging_masses=(0.5, 0.0, 0.2))
    log = synthetic_log(model, 240, seed=3)
    est = EFOGM(model, lc_mode="measured", friction_cutoff_hz=0.0, friction_deadband=0.0)
    out = est.batch(log)
    qd = _velocity(log.time, out.q, 10.0)
    np.testing.assert_allclose(_friction_deadband(model, out.q, qd, log.tensions, 0.0),
                               model.friction_force(out.q, qd, log.tensions), rtol=1e-12, atol=1e-15)
    tau, wrench = _reference(model, "EFOGM", log.time, out.q, log.tensions, PAPER_PRIOR, fs=0.0, deadband=0.0)
    _close(out.tau, tau)
    _close(out.wrench, wrench)


@pytest.mark.parametrize("fs, deadband", [(0.2, 0.08e-3), (2.0, 1e-3)])
def test_efogm_friction_trend_and_deadband_equal_the_reference(fs, deadband):
    model = AnalyticModel(load_robot("paper-7disc"), hanging_masses=(0.5, 0.0, 0.2))
    log = synthetic_log(model, 240, seed=4)
    est = EFOGM(model, lc_mode="measured", friction_cutoff_hz=fs, friction_deadband=deadband)
    out = est.batch(log)
    tau, wrench = _reference(model, "EFOGM", log.time, out.q, log.tensions, PAPER_PRIOR, fs=fs, deadband=deadband)
    plain, _ = _reference(model, "EFOGM", log.time, out.q, log.tensions, PAPER_PRIOR, fs=0.0, deadband=0.0)
    assert np.abs(plain - tau).max() > 1e3 * RTOL * np.abs(tau).max()   # the settings change the result
    _close(out.tau, tau)
    _close(out.wrench, wrench)


def test_efogm_without_friction_and_irregular_sampling():
    model = AnalyticModel(load_robot("paper-3disc"), hanging_masses=(0.2, 0.1, 0.0))
    log = synthetic_log(model, 200, seed=2)
    rng = np.random.default_rng(5)
    t = np.cumsum(rng.uniform(0.002, 0.02, len(log.time)))
    log = MeasurementLog(time=t, tip_position=log.tip_position, tip_rotation=log.tip_rotation,
                         tensions=log.tensions)
    est = EFOGM(model, lc_mode="measured", friction=False, gain=30.0, velocity_cutoff_hz=4.0)
    out = est.batch(log)
    tau, wrench = _reference(model, "EFOGM", t, out.q, log.tensions, PAPER_PRIOR, gain=30.0, fc=4.0, friction=False)
    _close(out.tau, tau)
    _close(out.wrench, wrench)


def test_time_must_increase_and_callable_modulus_is_refused():
    model = AnalyticModel(load_robot("paper-7disc"))
    log = synthetic_log(model, 3)
    est = EFOGM(model)
    est.update(log[1])
    with pytest.raises(ValueError, match="time must increase"):
        est.update(log[0])
    with pytest.raises(ValueError, match="piecewise-linear"):
        EIFS(AnalyticModel(load_robot("paper-7disc"), modulus=lambda b: 6e10 + 0 * b))


@pytest.mark.parametrize("routing", ["arc", "chord"])
def test_compiled_axial_equilibrium_equals_the_numpy_iteration(routing):
    """`model` Lc mode: the compiled Newton iteration against the numpy one (taken for a
    callable law, here the constant E written as a callable)."""
    from estimators.lc_modes import axial_equilibrium_lc

    p = load_robot("paper-7disc")
    fast = AnalyticModel(p, routing=routing)
    slow = AnalyticModel(p, routing=routing, modulus=lambda b: p.backbone_youngs_modulus + 0.0 * b)
    rng = np.random.default_rng(3)
    bg = np.stack([rng.uniform(-1.5, 1.5, 50), rng.uniform(-math.pi, math.pi, 50)], axis=1)
    bg[0] = 0.0
    f = rng.uniform(0.0, 8.0, (50, 3))
    lc_fast, lc_slow = axial_equilibrium_lc(fast, bg, f), axial_equilibrium_lc(slow, bg, f)
    assert lc_fast.shape == (50,)
    np.testing.assert_allclose(lc_fast, lc_slow, rtol=1e-13, atol=0)
    assert axial_equilibrium_lc(fast, bg[3], f[3]) == pytest.approx(lc_fast[3], rel=1e-15)


def test_decay_cache_returns_exactly_the_exponential_of_every_sample():
    """q̇ filter with the two-entry e^x cache (Δt of t = k/120 alternates between neighbouring
    floats; here also a third value and jumps) equals the same recurrence with math.exp evaluated
    every sample, bit for bit (few distinct Δt: both entries are used)."""
    from estimators import _observer_kernels as ok

    rng = np.random.default_rng(11)
    t = np.concatenate([np.arange(400) / 120.0, 400 / 120.0 + np.cumsum(rng.choice([0.004, 0.005, 0.0061], 200))])
    q = np.stack([0.3 + 0.01 * np.sin(7 * t), 3.1 * np.cos(t), 0.1 + 1e-4 * t], axis=1) + rng.normal(0, 1e-4, (t.size, 3))
    dt = np.diff(t)
    assert 2 < np.unique(dt).size < 40 and np.count_nonzero(dt[1:] != dt[:-1]) > 100
    state, out = np.zeros(ok.VELOCITY_STATE_SIZE), np.empty_like(q)
    assert ok.velocity_series(t, q, 10.0, state, out) == (ok.OK, -1)
    qd, ref = np.zeros(3), np.zeros_like(q)
    for k in range(1, t.size):
        h = t[k] - t[k - 1]
        a = math.exp(-2 * math.pi * 10.0 * h)
        for i in range(3):
            d = q[k, i] - q[k - 1, i]
            if i == 1:
                x = d + math.pi
                d = (x if 0.0 <= x < 2 * math.pi else x % (2 * math.pi)) - math.pi
            qd[i] = a * qd[i] + (1 - a) * (d / h)
        ref[k] = qd
    np.testing.assert_array_equal(out, ref)
