"""The fast pieces of the compiled right-hand side bit for bit against their plain forms.

- the σ-integral forms below the switch (``segment_forms``, ``point_forms``: Horner chains as
  vector instructions, :mod:`estimators._lanes`) against Horner's rule in Python floats over
  the packed series, and above the switch against the closed forms;
- the friction term with the tanh skipped for zero tensions against the formula with every
  tanh evaluated (the signs of zero included);
- J_epᵀ Fe with the rows of zero wrench components skipped against the sum over ``jacobian``;
- the memo of the cable trigonometry against ``cable_trig`` over a sequence with repeats;
- the body's Ṁ q̇ − Cᵀ q̇ without its structural zeros against the full index sums;
- the compiled RK4 loop (trig memo across the stages) against the memo-free kernel, with γ
  moving and γ fixed near 0; its compiled stage times against the numpy expression.
"""

import math

import numpy as np
import pytest

from estimators import AnalyticModel, _dynamics, _kernels as k
from models import load_robot

P7 = load_robot("paper-7disc")


def _model(discs=True, weights=(0.5, 0.0, 0.2), modulus="eq46"):
    return AnalyticModel(P7, modulus=modulus, include_disc_mass=discs, hanging_masses=weights, friction=True)


def _python_horner(par, off, x):
    """f_j(x) = x^{odd_j} Σ_k series[k, j] x^{2k} by Horner's rule in Python floats."""
    nb, nf, nt = int(par[off + 1]), int(par[off + 2]), int(par[off + 3])
    odd = off + k.BANK_HEADER + 2 * nb + nb * nf
    ser = odd + nf
    x2, out = x * x, []
    for j in range(nf):
        a = 0.0
        for t in range(nt - 1, -1, -1):
            a = a * x2 + float(par[ser + nf * t + j])
        out.append(a * x if par[odd + j] else a)
    return tuple(out)


_XS = np.concatenate([np.linspace(-0.999, 0.999, 401), np.random.default_rng(1).uniform(-1, 1, 200),
                      [0.0, -0.0, 1e-300, 5e-324, -1e-9, 0.5, 2.0 ** -30]])


@pytest.mark.parametrize("slot,fn", [(k.OFF_SEG, k.segment_forms), (k.OFF_POINT, k.point_forms)])
def test_series_forms_equal_python_horner_bit_for_bit(slot, fn):
    par = _model().record.packed
    off, ws = int(par[slot]), np.empty(k.WS_SIZE)
    assert abs(_XS).max() < par[off]  # all below the switch: the series
    for x in _XS:
        got, ref = fn(par, float(x), ws), _python_horner(par, off, float(x))
        assert np.array_equal(np.array(got), np.array(ref)) and np.array_equal(np.signbit(got), np.signbit(ref)), x


@pytest.mark.parametrize("slot,fn,bank", [(k.OFF_SEG, k.segment_forms, "_SEGMENT"), (k.OFF_POINT, k.point_forms, "_POINT")])
def test_forms_across_the_switch_match_the_form_bank(slot, fn, bank):
    from estimators import _inertia
    par, ws = _model().record.packed, np.empty(k.WS_SIZE)
    ref_bank = getattr(_inertia, bank)
    for x in (-2.5, -1.0, -0.9999, 0.3, 0.9999, 1.0, 1.7, 3.0):
        got, ref = np.array(fn(par, x, ws)), ref_bank(x)
        assert np.allclose(got, ref, rtol=1e-13, atol=1e-15), x


def _python_friction(par, b, qd, f, dmat):
    """Q_f with every tanh evaluated (the formula of _kernels.friction: a zero slide as +0), Python floats."""
    scale = math.expm1(par[k.MU] * (abs(b) * (1 - 0.5 / par[k.NSEC])))
    slide = [dmat[j] * qd[0] + dmat[3 + j] * qd[1] + dmat[6 + j] * qd[2] for j in range(3)]
    w = [f[j] * scale * math.tanh((slide[j] if slide[j] != 0.0 else 0.0) / par[k.VS]) for j in range(3)]
    return tuple(dmat[3 * i] * w[0] + dmat[3 * i + 1] * w[1] + dmat[3 * i + 2] * w[2] for i in range(3))


def test_friction_with_zero_tensions_equals_every_tanh_evaluated():
    model = _model()
    par = model.record.packed
    rng = np.random.default_rng(2)
    for _ in range(300):
        b, g = float(rng.uniform(-1.5, 1.5)), float(rng.uniform(-np.pi, np.pi))
        qd = tuple(float(v) for v in rng.normal(scale=[0.5, 2.0, 1e-3]) * rng.integers(0, 2, 3))  # some exactly 0
        f = tuple(float(v) for v in rng.choice([0.0, -0.0, 1e-3, 2.0, 7.5], 3))
        dmat = k.actuation(par, b, P7.length, k.cable_trig(g))
        got, ref = k.friction(par, b, qd, f, dmat), _python_friction(par, b, qd, f, dmat)
        assert np.array_equal(got, ref) and np.array_equal(np.signbit(got), np.signbit(ref)), (b, qd, f)


def test_wrench_force_equals_the_jacobian_sum():
    rng = np.random.default_rng(4)
    for _ in range(300):
        b = float(rng.choice([0.0, 1e-9, rng.uniform(-2.0, 2.0)]))
        trig, lc = k.cable_trig(float(rng.uniform(-np.pi, np.pi))), 0.2 * (1 - 1e-4 * rng.uniform())
        w = rng.normal(size=6) * rng.integers(0, 2, 6)  # zero components
        w[rng.integers(0, 6)] = -0.0
        jac = k.jacobian(b, trig, lc)
        ref = [0.0, 0.0, 0.0]
        for row in range(6):
            for i in range(3):
                ref[i] += w[row] * jac[3 * row + i]
        got = k.wrench_force(b, trig, lc, w)
        assert np.array_equal(got, ref) and np.array_equal(np.signbit(got), np.signbit(ref)), (b, w)


def test_trig_memo_equals_cable_trig():
    ws = np.empty(k.WS_SIZE)
    k.trig_memo_reset(ws)
    gs = [0.0, -0.0, 1e-19, -3e-19, 1e-19, 0.3, 0.3, -2.0, 1e-3, 1e-3 + 1e-17, 2 * math.pi / 3, 0.0]
    for g in gs:
        got, ref = k.cable_trig_memo(g, ws), k.cable_trig(g)
        assert np.array_equal(got, ref) and np.array_equal(np.signbit(got), np.signbit(ref)), g


@pytest.mark.parametrize("gamma0,gd0,tensions,weights", [(0.0, 0.0, (0.2, 0.0, 0.0), (0.5, 0.0, 0.0)),
                                                         (0.4, 0.5, (0.2, 0.05, 0.0), (0.5, 0.0, 0.2))])
def test_rk4_with_the_trig_memo_equals_the_memo_free_kernel(gamma0, gd0, tensions, weights):
    """γ near 0 (γ − φ_j unchanged: the memo hits) and γ moving (it misses): every stage as
    _dynamics.forward (no memo), in the RK4's operation order (no break of E(β) crossed)."""
    model = _model(discs=False, weights=weights, modulus="constant")
    par = model.record.packed
    q0 = model.solve_static(np.zeros(3))
    y0 = np.r_[q0[0] + 0.01, gamma0, q0[2] - P7.length, 0.1, gd0, 0.0]
    t_eval, substeps = np.linspace(0.0, 0.01, 6), np.full(5, 4, dtype=np.int64)
    times = np.linspace(0.0, 0.01, 2 * 20 + 1)
    f_stage = model.total_tensions(np.outer(np.ones(times.size), tensions))
    w_stage = np.outer(times, [30.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    out, _ = _dynamics._rk4(par, y0, t_eval, substeps, f_stage, w_stage, True, 16)
    y, idx = y0.copy(), 0

    def rate(y, f, w):
        a = _dynamics.forward(par, np.array([y[0], y[1], y[2] + par[k.L0]]), y[3:], f, w)
        return np.concatenate([y[3:], a])
    for n in range(5):
        h = (t_eval[n + 1] - t_eval[n]) / substeps[n]
        for _ in range(substeps[n]):
            k0 = rate(y, f_stage[idx], w_stage[idx])
            k1 = rate(y + 0.5 * h * k0, f_stage[idx + 1], w_stage[idx + 1])
            k2 = rate(y + 0.5 * h * k1, f_stage[idx + 1], w_stage[idx + 1])
            k3 = rate(y + h * k2, f_stage[idx + 2], w_stage[idx + 2])
            y = y + (h / 6.0) * (k0 + 2.0 * k1 + 2.0 * k2 + k3)
            idx += 2
        assert np.array_equal(out[n + 1], y), n
    assert (np.abs(out[:, 1]).max() < 1e-12) == (gamma0 == 0.0)


def test_stage_times_equal_the_numpy_expression():
    """The compiled stage times of an RK4 run against t_k + (j / 2m) (t_{k+1} − t_k) in numpy."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        t = np.concatenate([[0.0], np.cumsum(rng.uniform(1e-3, 2e-2, 199))])
        substeps = rng.integers(1, 90, 199).astype(np.int64)
        start = int(rng.integers(0, 198))
        stop = int(rng.integers(start + 1, 200))
        m2 = 2 * substeps[start:stop]
        j = np.arange(int(m2.sum())) - np.repeat(np.cumsum(m2) - m2, m2)
        ref = np.concatenate([np.repeat(t[start:stop], m2) + (j / np.repeat(m2, m2))
                              * np.repeat(np.diff(t[start:stop + 1]), m2), t[stop:stop + 1]])
        assert np.array_equal(_dynamics._stage_times(t, substeps, start, stop), ref)


def test_body_coriolis_equals_the_full_sums():
    """Ṁ q̇ − Cᵀ q̇ of the body part against all nine terms of each sum (zeros included), on the
    body entries of a disc model at random poses and rates (some exactly 0)."""
    model = _model(discs=True)
    par, ws = model.record.packed, np.empty(k.WS_SIZE)
    rng = np.random.default_rng(6)

    def row(dmb, dml, bd, ld, q, e):
        acc = 0.0
        for j in range(3):
            acc += (dmb[e[j]] * bd + dml[e[j]] * ld) * q[j]
        return acc

    def half_quadratic(d, q):
        sym = ((0, 3, 4), (3, 1, 5), (4, 5, 2))
        acc = 0.0
        for i in range(3):
            for j in range(3):
                acc += q[i] * d[sym[i][j]] * q[j]
        return acc
    for _ in range(300):
        b = float(rng.choice([1e-100, rng.uniform(-2.0, 2.0)]))
        _, dmb, dml = k.body(par, b, P7.length * (1 - 1e-4 * rng.uniform()), ws)
        q = tuple(float(v) for v in rng.normal(scale=[0.5, 2.0, 1e-3]) * rng.integers(0, 2, 3))
        bd, gd, ld = q
        ref = (row(dmb, dml, bd, ld, q, (0, 3, 4)) - 0.5 * half_quadratic(dmb, q), row(dmb, dml, bd, ld, q, (3, 1, 5)),
               row(dmb, dml, bd, ld, q, (4, 5, 2)) - 0.5 * half_quadratic(dml, q))
        got = _dynamics._body_coriolis(dmb, dml, bd, gd, ld)
        assert np.array_equal(got, ref) and np.array_equal(np.signbit(got), np.signbit(ref)), (b, q)
