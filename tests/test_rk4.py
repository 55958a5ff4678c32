"""The compiled fixed-step RK4 integrator of AnalyticModel.simulate against conservation,
its own convergence order and the adaptive scipy integrators."""

import numpy as np
import pytest

from estimators import AnalyticModel
from models import load_robot

P7 = load_robot("paper-7disc")
TIGHT_ATOL = [1e-13, 1e-13, 1e-12, 1e-11, 1e-11, 1e-8]


def _energy_drift(model, f, q0, t, step):
    traj = model.simulate(t, q0, np.zeros(3), f, method="RK4", step=step)
    e = model.total_energy(traj.q, traj.qd, f)
    swing = np.max(model.kinetic_energy(traj.q, traj.qd))
    assert swing > 1e-4  # it really moved
    return np.max(np.abs(e - e[0])) / swing


def test_rk4_conserves_energy_at_fourth_order():
    """No friction, constant tensions: T + V − F_tot·ΔL drifts ≤ 1e-7 of the swing, and
    halving the step divides the drift by ≈ 2⁵ (RK4 damps an oscillation of ω by (ωh)⁶/144
    per step: over a fixed time the energy error goes like h⁵)."""
    model = AnalyticModel(P7, hanging_masses=(0.5, 0.0, 0.2), include_disc_mass=True, friction=False)
    f = np.array([2.0, 0.5, 1.0])
    q0 = model.solve_static(f) + np.array([0.05, 0.3, 0.0])
    t = np.linspace(0.0, 0.5, 51)
    coarse, fine = _energy_drift(model, f, q0, t, 2e-4), _energy_drift(model, f, q0, t, 1e-4)
    assert fine <= 1e-7
    assert 20.0 <= coarse / fine <= 45.0


@pytest.mark.parametrize("modulus,start", [("constant", 0.3), ("eq46", 0.17)])
def test_rk4_matches_dop853_with_friction_weight_and_push(modulus, start):
    """A ramped push with friction and a hanging weight; with eq46 the bend crosses the jump
    of E(β) at 0.2 rad (the refined step), with the constant law it is smooth."""
    model = AnalyticModel(P7, modulus=modulus, hanging_masses=(0.5, 0.0, 0.0))
    q0 = model.solve_static(np.zeros(3))
    q0[0] = start

    def wrench(t):  # (S,) → (S, 6): 0 → 1 N along +x over 0.3 s
        w = np.zeros((np.size(t), 6))
        w[:, 0] = np.clip(np.asarray(t) / 0.3, 0.0, 1.0)
        return w

    t = np.linspace(0.0, 0.4, 49)
    ref = model.simulate(t, q0, np.zeros(3), np.zeros(3), lambda s: wrench(np.array([s]))[0],
                         rtol=1e-11, atol=TIGHT_ATOL, method="DOP853")
    beta_motion = np.ptp(ref.q[:, 0])
    assert beta_motion > 0.05
    if modulus == "eq46":
        assert ref.q[0, 0] < 0.2 < ref.q[:, 0].max()
    err = {}
    for step in (1e-4, 5e-5):
        rk4 = model.simulate(t, q0, np.zeros(3), np.zeros(3), wrench, method="RK4", step=step, vectorized=True)
        err[step] = np.max(np.abs(rk4.q[:, 0] - ref.q[:, 0])) / beta_motion
    assert err[5e-5] <= 3e-7
    if modulus == "constant":  # smooth: fourth order
        assert 12.0 <= err[1e-4] / err[5e-5] <= 20.0
    else:  # the step across the jump, refined 256×, bounds the error
        assert err[1e-4] <= 2e-6


def test_rk4_cost_does_not_depend_on_last_bit_noise():
    model = AnalyticModel(P7, modulus="eq46", hanging_masses=(0.5, 0.0, 0.0))
    q0 = model.solve_static(np.array([0.0, 1.0, 0.0]))
    t = np.linspace(0.0, 0.05, 7)
    runs = [model.simulate(t, q0 * (1 + k * 2.2e-16), np.zeros(3), [0.0, 1.0, 0.0], method="RK4", step=2e-4)
            for k in range(3)]
    assert len({r.nfev for r in runs}) == 1
    assert runs[0].nfev == 4 * 6 * 42  # 6 intervals of 1/120 s → 42 steps each, 4 stages


def test_rk4_input_checks():
    model = AnalyticModel(P7)
    q0 = model.solve_static(np.zeros(3))
    with pytest.raises(ValueError, match="step"):
        model.simulate([0.0, 0.01], q0, np.zeros(3), np.zeros(3), method="RK4")
    with pytest.raises(ValueError, match="shape"):
        model.simulate([0.0, 0.01], q0, np.zeros(3), lambda t: np.zeros(3), method="RK4", step=1e-3,
                       vectorized=True)


def test_rk4_in_runs_equals_one_run_bit_for_bit(monkeypatch):
    """The integration split into runs of a few intervals (bounded memory) gives exactly the
    numbers of one run over all of them: the state is carried over, each interval's forcing is
    its own. Friction, a push ramp and the E(β) jump of eq46 included; uneven intervals."""
    from estimators import _dynamics

    model = AnalyticModel(P7, modulus="eq46", hanging_masses=(0.5, 0.0, 0.0))
    q0 = model.solve_static(np.zeros(3))
    t = np.cumsum(np.r_[0.0, np.random.default_rng(0).uniform(2e-3, 9e-3, 300)])

    def wrench(times):
        return np.outer(np.clip(times / t[-1], 0, 1) * 1.5, [1.0, 0, 0, 0, 0, 0])

    def run(chunk):
        monkeypatch.setattr(_dynamics, "STAGE_CHUNK", chunk)
        return model.simulate(t, q0, np.zeros(3), np.zeros(3), wrench, method="RK4", step=1e-3, vectorized=True)

    whole, runs = run(10**9), run(37)
    assert np.max(whole.q[:, 0]) > 0.2  # crosses the modulus break
    assert np.array_equal(whole.q, runs.q) and np.array_equal(whole.qd, runs.qd) and whole.nfev == runs.nfev
