"""Causal q̇ filter: exact on ramps after the transient, γ wrap, batch ≡ loop, errors."""

import math

import numpy as np
import pytest

from estimators.velocity import VelocityFilter, velocity_batch


def test_ramp_velocity_converges_to_slope():
    """A first-order low-pass of a constant backward difference converges to it: 1 − a^k."""
    dt, fc = 1 / 120, 10.0
    t = np.arange(200) * dt
    q = np.stack([0.1 + 0.3 * t, 0.2 - 0.5 * t, 0.37 - 1e-4 * t], axis=1)
    qd = velocity_batch(t, q, fc)
    a = math.exp(-2 * math.pi * fc * dt)
    k = np.arange(200)
    expected = (1 - a ** np.maximum(k, 0))[:, None] * np.array([0.3, -0.5, -1e-4])
    np.testing.assert_allclose(qd, expected, rtol=1e-9, atol=1e-12)


def test_gamma_difference_is_wrapped():
    t = np.array([0.0, 0.01])
    q = np.array([[0.1, math.pi - 0.001, 0.3], [0.1, -math.pi + 0.001, 0.3]])
    qd = velocity_batch(t, q, 1e6)  # a ≈ 0: q̇ = backward difference
    assert qd[1, 1] == pytest.approx(0.002 / 0.01, rel=1e-6)


def test_batch_equals_loop():
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.005, 0.01, size=300))
    q = rng.normal(size=(300, 3))
    f = VelocityFilter(7.0)
    loop = np.array([f.update(tk, qk) for tk, qk in zip(t, q)])
    np.testing.assert_allclose(velocity_batch(t, q, 7.0), loop, rtol=1e-12, atol=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="cutoff_hz"):
        VelocityFilter(-1.0)
    f = VelocityFilter()
    f.update(1.0, np.zeros(3))
    with pytest.raises(ValueError, match="time must increase"):
        f.update(1.0, np.zeros(3))


def test_noise_gain_matches_the_formula():
    """White noise σ on q → q̇ noise σ (1 − a) √(2/(1 + a)) / Δt (stationary variance)."""
    rng = np.random.default_rng(1)
    dt, fc, sigma = 1 / 120, 10.0, 1e-3
    t = np.arange(200_000) * dt
    q = rng.normal(scale=sigma, size=(t.size, 3))
    qd = velocity_batch(t, q, fc)[1000:]
    a = math.exp(-2 * math.pi * fc * dt)
    expected = sigma * (1 - a) * math.sqrt(2 / (1 + a)) / dt
    assert qd[:, 0].std() == pytest.approx(expected, rel=0.02)
