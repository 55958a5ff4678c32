"""Single-pose fast paths (Python floats) against the vectorised numpy paths and exact series.

Each scalar path must give the numbers of the batched path to ~1e-13 relative, at random
poses and at β = 0, ±1e-9, 1.5 (and beyond the series switch), for both routings, with and
without disc masses and hanging weights.
"""

import math
from fractions import Fraction

import numpy as np
import pytest

from estimators import AnalyticModel, MeasurementLog
from estimators._inertia import _POINT, _SEGMENT
from estimators.observers import EFOGM
from estimators.velocity import VelocityFilter
from models import load_robot

RTOL = 1e-13
CONFIGS = [(routing, discs, weights) for routing in ("arc", "chord") for discs in (False, True)
           for weights in ((0.0, 0.0, 0.0), (0.5, 0.0, 0.2))]


def _model(routing, discs, weights, robot="paper-7disc", modulus="eq46"):
    return AnalyticModel(load_robot(robot), modulus=modulus, routing=routing,
                         include_disc_mass=discs, hanging_masses=weights)


def _states(model, n=12, seed=0):
    """Poses incl. β = 0, ±1e-9, 1.5, 2.5 and random; q̇ and tensions (N ≥ 0) alongside."""
    rng = np.random.default_rng(seed)
    l0 = model.params.length
    beta = np.concatenate([[0.0, 1e-9, -1e-9, 1.5, 2.5, -0.7], rng.uniform(-2.0, 2.0, n)])
    q = np.stack([beta, rng.uniform(-math.pi, math.pi, beta.size),
                  l0 * (1 - rng.uniform(0, 1e-3, beta.size))], axis=1)
    qd = rng.normal(scale=[0.5, 2.0, 1e-3], size=q.shape)
    f = rng.uniform(0.0, 10.0, q.shape)
    return q, qd, f


def _close(single, batch, scale=None):
    """|single − batch| ≤ RTOL · scale, scale per entry: |batch| or a given magnitude."""
    single, batch = np.asarray(single), np.asarray(batch)
    assert single.shape == batch.shape
    bound = RTOL * (np.abs(batch) if scale is None else scale)
    bad = np.abs(single - batch) > bound
    assert not np.any(bad), f"max deviation {np.max(np.abs(single - batch) - bound):.3g} over bound"


def _row_scale(x):
    """Magnitude per entry: the largest |entry| of its row (last axis), for terms that cancel."""
    return np.broadcast_to(np.max(np.abs(x), axis=-1, keepdims=True), x.shape) + 1e-300


@pytest.mark.parametrize("routing,discs,weights", CONFIGS)
def test_scalar_model_terms_equal_batched(routing, discs, weights):
    model = _model(routing, discs, weights)
    q, qd, f = _states(model)
    mb = model.mass_matrix(q)
    mscale = np.sqrt(np.abs(np.einsum("...ii->...i", mb)[..., :, None]
                            * np.einsum("...ii->...i", mb)[..., None, :])) + 1e-300
    batched = {
        "mass": (mb, mscale),
        "rate": (model.momentum_rate_terms(q, qd), None),
        "friction": (model.friction_force(q, qd, f), None),
        "stiffness": (model.stiffness_force(q), None),
        "actuation": (model.actuation_matrix(q), None),
        "jacobian": (model.jacobian(q), None),
    }
    for i in range(len(q)):
        for check in (True, False):
            single = {
                "mass": model.mass_matrix(q[i], check=check),
                "rate": model.momentum_rate_terms(q[i], qd[i], check=check),
                "friction": model.friction_force(q[i], qd[i], f[i], check=check),
                "stiffness": model.stiffness_force(q[i], check=check),
                "actuation": model.actuation_matrix(q[i], check=check),
                "jacobian": model.jacobian(q[i], check=check),
            }
            for name, (b, scale) in batched.items():
                s = scale[i] if scale is not None else _row_scale(b[i])
                _close(single[name], b[i], s)


@pytest.mark.parametrize("routing,discs,weights", CONFIGS)
def test_momentum_terms_equal_mass_matrix_and_rate_terms(routing, discs, weights):
    """p = M q̇ and Cᵀq̇ from the shared evaluation, single and batched."""
    model = _model(routing, discs, weights)
    q, qd, _ = _states(model, seed=1)
    p_ref = np.einsum("nij,nj->ni", model.mass_matrix(q), qd)
    r_ref = model.momentum_rate_terms(q, qd)
    p_b, r_b = model.momentum_terms(q, qd)
    _close(p_b, p_ref, _row_scale(np.abs(model.mass_matrix(q)) * np.abs(qd)[:, None, :]).max(-1))
    _close(r_b, r_ref, _row_scale(r_ref))
    for i in range(len(q)):
        p_s, r_s = model.momentum_terms(q[i], qd[i], check=False)
        _close(p_s, p_b[i], np.max(np.abs(model.mass_matrix(q[i])) * np.abs(qd[i])) + 1e-300)
        _close(r_s, r_b[i], _row_scale(r_b[i]))


def _bank_forms():
    import estimators._inertia as inertia
    a, c0, g, h, f1, f2 = inertia._A, inertia._C0, inertia._G, inertia._H, inertia._F1, inertia._F2
    return {"segment": [a, a.derivative(), c0, c0.derivative(), c0.derivative().derivative(), g,
                        g.derivative(), h, h.derivative()],
            "point": [f1, f2, f1.derivative(), f2.derivative(), f1.derivative().derivative(),
                      f2.derivative().derivative()]}


FORMS = _bank_forms()


def _exact_series(forms, x: float, order: int = 60) -> np.ndarray:
    """Σ_k t_k x^k in exact rational arithmetic at the float's exact value (truncation
    < 1e-30 for |x| ≤ 3 at order 60)."""
    xf = Fraction(x)
    out = []
    for form in forms:
        acc = Fraction(0)
        for c in reversed(form.taylor(order)):
            acc = acc * xf + c
        out.append(float(acc))
    return np.array(out)


def _rounding_bound(bank, x: float) -> np.ndarray:
    """8 ε Σ_k |term_k| per form: the rounding error a sum of these terms can carry (the
    closed forms cancel by ~10³ near |x| = 1, K1 = (β³ + 6β + 6β cos β − 12 sin β)/β⁵)."""
    if abs(x) >= bank.switch:
        basis = np.array([float(np.ravel(r)[0]) for r in bank._closed_rows(np.array([x]))])
        terms = np.abs(bank._closed) * np.abs(basis)[:, None]
    else:
        terms = np.abs(bank._full) * (abs(x) ** np.arange(len(bank._full)))[:, None]
    return 8 * np.finfo(float).eps * terms.sum(axis=0)


@pytest.mark.parametrize("bank_name,bank", [("segment", _SEGMENT), ("point", _POINT)])
@pytest.mark.parametrize("x", [0.0, 1e-9, -1e-9, 0.3, -0.77, 0.999, 1.0, 1.5, -2.2, 3.0])
def test_form_bank_scalar_matches_exact_series_and_batch(bank_name, bank, x):
    """The scalar evaluation equals the exact (rational) Taylor sum and the batched one,
    within the rounding bound of the sum it evaluates."""
    assert bank.names == (("A", "dA", "C0", "dC0", "ddC0", "G", "dG", "H", "dH") if bank_name == "segment"
                          else ("F1", "F2", "dF1", "dF2", "ddF1", "ddF2"))
    exact = _exact_series(FORMS[bank_name], x)
    scalar = bank(x)
    batch = bank(np.array([x, 0.5]))[:, 0]
    bound = _rounding_bound(bank, x) + 1e-300
    assert np.all(np.abs(scalar - exact) <= bound), np.abs(scalar - exact) / bound
    assert np.all(np.abs(batch - exact) <= bound), np.abs(batch - exact) / bound
    if abs(x) < bank.switch:  # series: well conditioned, so also ~1e-15 relative
        assert np.all(np.abs(scalar - exact) <= 1e-15 * np.abs(exact) + 1e-300)


def test_velocity_filter_scalar_update_equals_batch_and_checks_shape():
    from estimators.velocity import velocity_batch
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.002, 0.02, 400))
    q = np.stack([rng.normal(size=400), rng.uniform(-math.pi, math.pi, 400), rng.normal(size=400)], axis=1)
    f = VelocityFilter(25.0)
    loop = np.array([f.update(tk, qk) for tk, qk in zip(t, q)])
    batch = velocity_batch(t, q, 25.0)
    assert np.max(np.abs(loop - batch)) <= 1e-12 * np.abs(batch).max()
    with pytest.raises(ValueError, match="shape"):
        VelocityFilter().update(0.0, np.zeros(2))


@pytest.mark.parametrize("routing,discs", [("arc", True), ("chord", False), ("chord", True)])
def test_efogm_loop_equals_batch_on_disc_and_chord_models(routing, discs):
    """The float recurrence of EFOGM.update against the vectorised batch (both routings, discs)."""
    from scenarios.bench.estimators import synthetic_log
    model = _model(routing, discs, (0.0, 0.0, 0.0))
    log = synthetic_log(model, 300, seed=4)
    est = EFOGM(model, lc_mode="measured")
    loop = [est.update(log[i]) for i in range(len(log.time))]
    batch = est.batch(MeasurementLog.from_measurements([log[i] for i in range(len(log.time))]))
    tau = np.array([e.tau for e in loop])
    wrench = np.array([e.wrench for e in loop])
    assert np.max(np.abs(batch.tau - tau)) <= 1e-12 * max(np.abs(tau).max(), 1.0)
    assert np.max(np.abs(batch.wrench - wrench)) <= 1e-12 * max(np.abs(wrench).max(), 1.0)
