"""The compiled forward dynamics and RK4 loop against their slow references.

- q̈ of the allocation-free kernel (``_dynamics.accel``) against eq 29 assembled from the
  vectorised numpy terms (M, C by its Christoffel symbols, K, D, J, Q_f) and solved by
  ``numpy.linalg.solve``;
- the compiled RK4 loop (``_dynamics._rk4``: state in registers, the modulus piece carried
  from step to step, the refined step across a break of E(β)) bit for bit against a plain
  Python loop of the classical RK4 in the same operation order, on the same kernel.
"""

import numpy as np
import pytest

from estimators import AnalyticModel, _dynamics
from estimators._kernels import modulus_piece
from models import load_robot

P7 = load_robot("paper-7disc")
CASES = [(routing, discs, weights, damping) for routing in ("arc", "chord") for discs in (False, True)
         for weights, damping in (((0.0, 0.0, 0.0), 0.0), ((0.5, 0.0, 0.2), 2e-3))]


def _model(routing="arc", discs=False, weights=(0.5, 0.0, 0.0), damping=0.0, modulus="eq46"):
    return AnalyticModel(P7, modulus=modulus, routing=routing, include_disc_mass=discs, hanging_masses=weights,
                         bending_damping=damping)


@pytest.mark.parametrize("routing,discs,weights,damping", CASES)
def test_kernel_acceleration_equals_numpy_eq29_solve(routing, discs, weights, damping):
    model = _model(routing, discs, weights, damping)
    rng = np.random.default_rng(3)
    n = 16
    beta = np.concatenate([[1e-3, -0.4, 1.5], rng.uniform(-2.0, 2.0, n - 3)])
    q = np.stack([beta, rng.uniform(-np.pi, np.pi, n), P7.length * (1 - rng.uniform(0, 1e-3, n))], axis=1)
    qd = rng.normal(scale=[0.5, 2.0, 1e-3], size=q.shape)
    f = rng.uniform(0.0, 10.0, q.shape)
    w = rng.normal(scale=[1.0, 1.0, 1.0, 0.02, 0.02, 0.02], size=(n, 6))
    qdd = model.forward_dynamics(q, qd, f, w)
    for i in range(n):
        mass = model.mass_matrix(q[i])
        cqd = model.coriolis_matrix(q[i], qd[i]) @ qd[i]  # Ṁ q̇ − Cᵀ q̇
        drag = damping * np.array([qd[i, 0], q[i, 0] ** 2 * qd[i, 1], 0.0])
        rhs = (model.actuation_matrix(q[i]) @ model.total_tensions(f[i]) + model.jacobian(q[i]).T @ w[i] - cqd
               - model.stiffness_force(q[i]) - model.friction_force(q[i], qd[i], f[i]) - drag)
        ref = np.linalg.solve(mass, rhs)
        scale = np.abs(np.linalg.solve(mass, np.abs(rhs))) + np.abs(ref)  # the sum's magnitude
        assert np.all(np.abs(qdd[i] - ref) <= 1e-10 * scale), (i, qdd[i], ref)


def _python_rk4(par, y0, t_eval, substeps, f_stage, w_stage, refine):
    """The classical RK4 of ``_dynamics._rk4`` as a plain Python loop (same operation order)."""
    l0 = par[0]

    def rate(y, f, w):
        a = _dynamics.forward(par, np.array([y[0], y[1], y[2] + l0]), y[3:], f, w)
        return np.concatenate([y[3:], a])

    def step(y, h, f0, fm, f1, w0, wm, w1):
        k0 = rate(y, f0, w0)
        k1 = rate(y + 0.5 * h * k0, fm, wm)
        k2 = rate(y + 0.5 * h * k1, fm, wm)
        k3 = rate(y + h * k2, f1, w1)
        return y + (h / 6.0) * (k0 + 2.0 * k1 + 2.0 * k2 + k3)

    def quad(x0, xm, x1, tau):
        return x0 + tau * (-3 * x0 + 4 * xm - x1) + tau * tau * (2 * x0 - 4 * xm + 2 * x1)

    y, out, idx, refined = y0.copy(), [y0.copy()], 0, 0
    for n in range(t_eval.size - 1):
        h = (t_eval[n + 1] - t_eval[n]) / substeps[n]
        for _ in range(substeps[n]):
            fs, ws = f_stage[idx:idx + 3], w_stage[idx:idx + 3]
            new = step(y, h, *fs, *ws)
            if modulus_piece(par, abs(new[0])) != modulus_piece(par, abs(y[0])):
                refined += 1
                for r in range(refine):
                    taus = (r / refine, (r + 0.5) / refine, (r + 1.0) / refine)
                    y = step(y, h / refine, *(quad(*fs, t) for t in taus), *(quad(*ws, t) for t in taus))
            else:
                y = new
            idx += 2
        out.append(y.copy())
    return np.array(out), refined


def test_compiled_rk4_equals_python_loop_bit_for_bit():
    """Friction, damping, a weight, a push and the jump of E(β) (eq46 at 0.2 rad) crossed."""
    model = _model(weights=(0.5, 0.0, 0.0), damping=2e-3)
    par = model.record.packed
    q0 = model.solve_static(np.zeros(3))
    q0[0] = 0.17
    y0 = np.r_[q0[0], q0[1], q0[2] - P7.length, 0.0, 0.0, 0.0]
    t_eval = np.linspace(0.0, 0.06, 13)
    substeps = np.full(12, 10, dtype=np.int64)
    times = np.linspace(0.0, 0.06, 2 * 120 + 1)  # the stage times: starts and midpoints, then the end
    f_stage = model.total_tensions(np.outer(np.ones(times.size), [0.2, 0.0, 0.1]))
    w_stage = np.outer(np.clip(times / 0.03, 0, 1), [3.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    out, nfev = _dynamics._rk4(par, y0, t_eval, substeps, f_stage, w_stage, True, 16)
    ref, refined = _python_rk4(par, y0, t_eval, substeps, f_stage, w_stage, 16)
    assert refined >= 1 and ref[0, 0] < 0.2 < ref[-1, 0]  # the break is crossed
    assert nfev == 4 * 120 + refined * 4 * 16
    assert np.array_equal(out, ref)
