"""Second-order system identification of a step or release response, and the analytic
model's small-oscillation frequency: the maths behind ``step-response`` (eq 42–43)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh
from scipy.optimize import least_squares

__all__ = ["SecondOrderFit", "identify_second_order", "linearised_omega_n", "planar_beta"]


@dataclass(frozen=True)
class SecondOrderFit:
    """A lightly damped second-order response y(τ) = y_final + e^{−στ}(a cos ω_d τ + b sin ω_d τ).

    Attributes:
        omega_n: rad/s, natural frequency √(σ² + ω_d²).
        zeta: damping ratio σ/ω_n.
        omega_d: rad/s, damped frequency.
        y_final: the value the response settles to (same unit as y).
        rms_residual: RMS of the fit residual (unit of y).
        omega_d_crossings: rad/s, first guess from the zero crossings of y − y_final.
        zeta_log_decrement: first guess from the decay of successive peaks.
        t0: s, start of the fitted window; a, b: the sinusoid's coefficients.
    """

    omega_n: float
    zeta: float
    omega_d: float
    y_final: float
    rms_residual: float
    omega_d_crossings: float
    zeta_log_decrement: float
    t0: float = 0.0
    a: float = 0.0
    b: float = 0.0

    def evaluate(self, t) -> np.ndarray:
        """The fitted response at times t (N,) s (t >= t0)."""
        tau = np.asarray(t, dtype=float) - self.t0
        return _basis(tau, self.zeta * self.omega_n, self.omega_d) @ [self.y_final, self.a, self.b]

    def transfer_function(self, gain: float) -> tuple[float, float, float]:
        """(K, 2ζω_n, ω_n²) of G(s) = K/(s² + 2ζω_n s + ω_n²) with DC gain ``gain`` = K/ω_n²."""
        return gain * self.omega_n**2, 2 * self.zeta * self.omega_n, self.omega_n**2


def _basis(tau: np.ndarray, sigma: float, omega_d: float) -> np.ndarray:
    env = np.exp(-sigma * tau)
    return np.stack([np.ones_like(tau), env * np.cos(omega_d * tau), env * np.sin(omega_d * tau)], axis=1)


def identify_second_order(t, y, *, t0: float | None = None) -> SecondOrderFit:
    """Fit the free response after ``t0`` (default t[0]) by a decaying sinusoid.

    First guesses: ω_d = π / (mean spacing of the zero crossings of y − mean) and ζ from
    the log decrement δ of successive peak heights, ζ = δ/√(4π² + δ²); then a variable-
    projection least-squares fit (linear in y_final, a, b; nonlinear in σ, ω_d).

    Args:
        t: (N,) s, increasing.  y: (N,) response (any unit).
    Raises:
        ValueError: shapes differ, fewer than ~2 oscillation periods, or no oscillation.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape or t.ndim != 1:
        raise ValueError(f"t and y must be (N,) arrays of equal length, got {t.shape}, {y.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("t and y must be finite")
    keep = t >= (t[0] if t0 is None else t0)
    if np.count_nonzero(keep) < 8:
        raise ValueError(f"only {np.count_nonzero(keep)} samples after t0 = {t0!r} s; need >= 8")
    start = float(t[keep][0])
    tau, y = t[keep] - start, y[keep]
    # zero crossings of the detrended response (linear interpolation)
    yc = y - np.mean(y)
    idx = np.nonzero(np.signbit(yc[:-1]) != np.signbit(yc[1:]))[0]
    if idx.size < 4:
        raise ValueError(f"response has {idx.size} zero crossings; need >= 4 (2 periods) to identify")
    tz = tau[idx] - yc[idx] * (tau[idx + 1] - tau[idx]) / (yc[idx + 1] - yc[idx])
    omega_d0 = np.pi / np.mean(np.diff(tz))
    # peak |y - mean| between successive crossings -> log decrement over half periods
    peaks = np.array([np.max(np.abs(yc[a:b + 1])) for a, b in zip(idx[:-1], idx[1:])])
    slope = np.polyfit(np.arange(peaks.size), np.log(peaks), 1)[0]  # = −δ/2 per half period
    delta = max(-2.0 * slope, 0.0)
    zeta0 = delta / np.sqrt(4 * np.pi**2 + delta**2)
    sigma0 = zeta0 * omega_d0 / np.sqrt(max(1 - zeta0**2, 1e-12))

    def residual(p):
        A = _basis(tau, p[0], p[1])
        coef, *_ = np.linalg.lstsq(A, y, rcond=None)
        return A @ coef - y

    scale = np.array([max(sigma0, 1e-3 * omega_d0), omega_d0])
    sol = least_squares(residual, [sigma0, omega_d0], x_scale=scale,
                        bounds=([0.0, 0.5 * omega_d0], [np.inf, 2.0 * omega_d0]),
                        xtol=1e-14, ftol=1e-14, gtol=1e-14)
    sigma, omega_d = sol.x
    coef, *_ = np.linalg.lstsq(_basis(tau, sigma, omega_d), y, rcond=None)
    omega_n = float(np.hypot(sigma, omega_d))
    return SecondOrderFit(
        omega_n=omega_n, zeta=float(sigma / omega_n), omega_d=float(omega_d),
        y_final=float(coef[0]), rms_residual=float(np.sqrt(np.mean(sol.fun**2))),
        omega_d_crossings=float(omega_d0), zeta_log_decrement=float(zeta0),
        t0=start, a=float(coef[1]), b=float(coef[2]))


def linearised_omega_n(model, q, tensions) -> float:
    """Small-oscillation bending frequency (rad/s) about the equilibrium q (3,) under
    actuator ``tensions`` (3,) N: the lower root of det(K_t − ω² M) = 0 on the (β, Lc)
    block, K_t = ∂(K(q) − D(q) F_tot)/∂q by central differences (γ decouples in the
    bending plane of a single loaded cable)."""
    f_tot = model.total_tensions(tensions)
    q = np.asarray(q, dtype=float)

    def residual(x):
        return model.stiffness_force(x) - model.actuation_matrix(x) @ f_tot

    idx, steps = (0, 2), (1e-6, 1e-9)  # rad, m
    kt = np.empty((2, 2))
    for c, (i, h) in enumerate(zip(idx, steps)):
        dq = np.zeros(3)
        dq[i] = h
        kt[:, c] = (residual(q + dq)[list(idx)] - residual(q - dq)[list(idx)]) / (2 * h)
    mass = model.mass_matrix(q)[np.ix_(idx, idx)]
    w2 = eigh(0.5 * (kt + kt.T), mass, eigvals_only=True)
    return float(np.sqrt(np.min(w2)))


def planar_beta(q, cable: int) -> np.ndarray:
    """Signed bend (rad) in the plane of cable ``cable`` (1..3): β cos(γ − φ_j), φ_j = 2π(j−1)/3.

    Continuous through β = 0, where (β, γ) jumps between the charts (β, γ) ≡ (−β, γ + π).
    """
    q = np.asarray(q, dtype=float)
    return q[..., 0] * np.cos(q[..., 1] - 2 * np.pi * (cable - 1) / 3)
