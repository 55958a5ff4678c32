"""Step-response calibration: ωn, ζ and G(0) of β per cable tension, and the analytic model's
effective bending inertia and damping (the form of the paper's eq 42–43).

About the operating point q* (a weight on cable j, settled), a step ΔF of cable j's tension
moves the bend in that cable's plane, y = β cos(γ − φ_j), as the linear second-order system

    M_eff ÿ + c_eff ẏ + k_eff y = D_j ΔF,    G(s) = G(0) ωn² / (s² + 2ζωn s + ωn²)

with D_j = ∂ΔL_j/∂β at q* (eq 7, or the chord routing), so that

    k_eff = D_j / G(0),   M_eff = D_j / (G(0) ωn²),   c_eff = 2 ζ ωn M_eff.

M_eff is the inertia of the whole setup, the hanging weight m_w included (it rides on the
cable: m_w ΔL̇_j² / 2 = m_w D_j² ẏ² / 2); the robot's own share is M_eff − m_w D_j², which the
analytic model reaches by scaling its body masses (:meth:`StepCalibration.inertia_scale`).

The free response after the step, y(τ) = y_f + e^{−στ}(a cos ω_d τ + b sin ω_d τ), is fitted
by least squares in all five parameters (scipy ``least_squares``; first guesses from the
FFT peak and the envelope's decay), and the standard errors come from the Jacobian,
cov = s² (JᵀJ)⁻¹ with s² = SSE/(N − 5), propagated to ωn = √(σ² + ω_d²), ζ = σ/ωn,
G(0) = (y_f − y_0)/ΔF, M_eff and c_eff to first order. They assume white measurement noise.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from models import validation

from .analytic_model import AnalyticModel

__all__ = ["StepFit", "StepCalibration", "fit_step_response", "fft_peak_omega", "effective_dynamics", "step_model"]


@dataclass(frozen=True)
class StepFit:
    """A fitted step response (module docstring).

    Attributes:
        omega_n, omega_n_se: rad/s. zeta, zeta_se: damping ratio. dc_gain, dc_gain_se: G(0),
        (unit of y)/N. y_final: settled value (unit of y). omega_d: rad/s. sigma: 1/s.
        rms_residual: RMS of the fit residual (unit of y). n_samples: samples fitted.
        t0: s, the step time. a, b: the sinusoid's coefficients.
    """

    omega_n: float
    omega_n_se: float
    zeta: float
    zeta_se: float
    dc_gain: float
    dc_gain_se: float
    y_final: float
    omega_d: float
    sigma: float
    rms_residual: float
    n_samples: int
    t0: float = 0.0
    a: float = 0.0
    b: float = 0.0

    def evaluate(self, t) -> np.ndarray:
        """The fitted response at times t (N,) s (t >= t0)."""
        tau = np.asarray(t, dtype=float) - self.t0
        env = np.exp(-self.sigma * tau)
        return self.y_final + env * (self.a * np.cos(self.omega_d * tau) + self.b * np.sin(self.omega_d * tau))


def _model(p, tau):
    y_f, a, b, sigma, omega_d = p
    env = np.exp(-sigma * tau)
    return y_f + env * (a * np.cos(omega_d * tau) + b * np.sin(omega_d * tau))


def fft_peak_omega(t, y) -> float:
    """Angular frequency (rad/s) of the largest FFT peak of y − mean(y), uniform times t (N,) s,
    zero-padded 16× and refined by a parabola through the peak's log magnitudes."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    dt = float(np.mean(np.diff(t)))
    n = 16 * len(y)
    mag = np.abs(np.fft.rfft((y - np.mean(y)) * np.hanning(len(y)), n))
    k = int(np.argmax(mag[1:-1])) + 1
    lo, mid, hi = np.log(mag[k - 1:k + 2] + 1e-300)
    shift = 0.5 * (lo - hi) / (lo - 2 * mid + hi) if lo - 2 * mid + hi != 0 else 0.0
    return float(2 * math.pi * (k + shift) / (n * dt))


def fit_step_response(t, y, *, t0: float, y0: float, delta_f: float, y0_se: float = 0.0) -> StepFit:
    """Fit the response y (N,) at times t (N,) s after the step at ``t0`` s.

    Args:
        y0: the value before the step (unit of y); y0_se its standard error.
        delta_f: N, the step of the input (≠ 0).
    Raises:
        ValueError: shapes differ, non-finite data, fewer than 16 samples after t0, or no
        resolved oscillation (the fit's ωn is not positive and finite).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != y.shape:
        raise ValueError(f"t and y must be (N,) arrays of equal length, got {t.shape}, {y.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("t and y must be finite")
    validation.number("delta_f", delta_f, -math.inf, math.inf)
    if delta_f == 0:
        raise ValueError("delta_f = 0 N is out of range: the step must be nonzero")
    keep = t >= t0
    if np.count_nonzero(keep) < 16:
        raise ValueError(f"only {np.count_nonzero(keep)} samples after t0 = {t0!r} s; need >= 16")
    tau, yk = t[keep] - t0, y[keep]
    y_f0 = float(np.mean(yk[len(yk) // 2:]))
    omega0 = fft_peak_omega(tau, yk)
    dev = np.abs(yk - y_f0)
    half = len(yk) // 2
    ratio = (np.max(dev[:half]) + 1e-300) / (np.max(dev[half:]) + 1e-300)
    sigma0 = max(math.log(max(ratio, 1.0)) / max(tau[half] - tau[0], 1e-12), 1e-3 * omega0)
    a0 = float(yk[0] - y_f0)
    p0 = np.array([y_f0, a0, sigma0 * a0 / omega0, sigma0, omega0])
    scale = np.array([max(abs(a0), 1e-12), max(abs(a0), 1e-12), max(abs(a0), 1e-12), max(sigma0, 1e-2), omega0])
    sol = least_squares(lambda p: _model(p, tau) - yk, p0, x_scale=scale, method="lm",
                        xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=20000)
    y_f, a, b, sigma, omega_d = sol.x
    omega_d = abs(omega_d)
    omega_n = math.hypot(sigma, omega_d)
    if not (math.isfinite(omega_n) and omega_n > 0 and sigma >= 0):
        raise ValueError(f"the step response is not a decaying oscillation (fit sigma {sigma!r} 1/s, "
                         f"omega_d {omega_d!r} rad/s)")
    dof = max(len(yk) - 5, 1)
    s2 = float(np.sum(sol.fun ** 2)) / dof
    cov = s2 * np.linalg.pinv(sol.jac.T @ sol.jac)
    g_wn = np.array([sigma, omega_d]) / omega_n                                  # ∂ωn/∂(σ, ω_d)
    g_z = np.array([omega_d ** 2, -sigma * omega_d]) / omega_n ** 3               # ∂ζ/∂(σ, ω_d)
    c2 = cov[3:, 3:]
    return StepFit(omega_n=omega_n, omega_n_se=float(math.sqrt(g_wn @ c2 @ g_wn)),
                   zeta=float(sigma / omega_n), zeta_se=float(math.sqrt(max(g_z @ c2 @ g_z, 0.0))),
                   dc_gain=float((y_f - y0) / delta_f),
                   dc_gain_se=float(math.sqrt(cov[0, 0] + y0_se ** 2) / abs(delta_f)),
                   y_final=float(y_f), omega_d=float(omega_d), sigma=float(sigma),
                   rms_residual=float(math.sqrt(np.mean(sol.fun ** 2))), n_samples=int(len(yk)),
                   t0=float(t0), a=float(a), b=float(b))


@dataclass(frozen=True)
class StepCalibration:
    """What a step response identified (SI): the fit, the operating point and the implied
    effective bending inertia and damping of the setup (module docstring).

    Attributes:
        cable: 1..3, the stepped cable. weight_kg: the weight hanging on it. step_N: ΔF.
        q_eq: (β rad, γ rad, Lc m) settled before the step (mocap).
        omega_n, zeta, dc_gain (rad/N) and their *_se.
        moment_arm: D_j = ∂ΔL_j/∂β at q_eq, m.
        inertia, inertia_se: M_eff, kg·m² (setup, weight included).
        damping, damping_se: c_eff, N·m·s/rad.
        weight_inertia: m_w D_j², kg·m², the weight's share of M_eff.
        rms_residual: rad. n_samples. source: where the data came from.
    """

    cable: int
    weight_kg: float
    step_N: float
    q_eq: tuple[float, float, float]
    omega_n: float
    omega_n_se: float
    zeta: float
    zeta_se: float
    dc_gain: float
    dc_gain_se: float
    moment_arm: float
    inertia: float
    inertia_se: float
    damping: float
    damping_se: float
    weight_inertia: float
    rms_residual: float
    n_samples: int
    source: str = ""

    @property
    def robot_inertia(self) -> float:
        """kg·m²: M_eff − m_w D_j², the robot's own bending inertia at q_eq."""
        return self.inertia - self.weight_inertia

    def inertia_scale(self, model) -> float:
        """Factor on the body masses of ``model`` (an AnalyticModel without hanging weights)
        that makes its M_ββ(q_eq) equal :attr:`robot_inertia`; ValueError if that is not > 0."""
        m_bb = float(model.mass_matrix(np.asarray(self.q_eq))[0, 0])
        if not (self.robot_inertia > 0 and m_bb > 0):
            raise ValueError(f"step calibration: the robot's identified inertia {self.robot_inertia!r} kg·m² "
                             f"(setup {self.inertia!r} minus the weight's {self.weight_inertia!r}) must be > 0")
        return self.robot_inertia / m_bb


def effective_dynamics(model, fit: StepFit, *, cable: int, weight_kg: float, step_n: float, q_eq,
                       source: str = "") -> StepCalibration:
    """M_eff, c_eff of ``fit`` with the moment arm D_j of ``model`` (the estimators' model,
    its routing) at ``q_eq`` (3,); standard errors to first order in (ωn, ζ, G(0)),
    treated as independent."""
    validation.integer("cable", cable, 1, 3)
    q_eq = validation.vector("q_eq", q_eq, 3)
    arm = float(model.actuation_matrix(q_eq)[0, cable - 1])
    g0, wn, z = fit.dc_gain, fit.omega_n, fit.zeta
    if not g0 * arm > 0:
        raise ValueError(f"step calibration: G(0) = {g0!r} rad/N and the moment arm {arm!r} m must have "
                         "the same sign (the step must bend the robot towards the stepped cable)")
    inertia = arm / (g0 * wn ** 2)                                  # M = D/(G(0) ωn²)
    rel = math.hypot(fit.dc_gain_se / g0, 2 * fit.omega_n_se / wn)
    damping = 2 * z * wn * inertia                                  # c = 2ζωn M = 2ζ D/(G(0) ωn)
    rel_c = math.sqrt((fit.zeta_se / z) ** 2 + (fit.dc_gain_se / g0) ** 2 + (fit.omega_n_se / wn) ** 2) \
        if z > 0 else math.inf
    return StepCalibration(cable=int(cable), weight_kg=float(weight_kg), step_N=float(step_n),
                           q_eq=tuple(float(v) for v in q_eq), omega_n=wn, omega_n_se=fit.omega_n_se,
                           zeta=z, zeta_se=fit.zeta_se, dc_gain=g0, dc_gain_se=fit.dc_gain_se, moment_arm=arm,
                           inertia=float(inertia), inertia_se=float(abs(inertia) * rel), damping=float(damping),
                           damping_se=float(abs(damping) * rel_c) if z > 0 else fit.zeta_se * 2 * wn * inertia,
                           weight_inertia=float(weight_kg) * arm ** 2, rms_residual=fit.rms_residual,
                           n_samples=fit.n_samples, source=source)


def step_model(params, step: StepCalibration, **kwargs):
    """:class:`~estimators.analytic_model.AnalyticModel` of ``params`` (RobotParams) with the body
    masses (backbone and cable densities, disc mass) scaled by :meth:`StepCalibration.inertia_scale`
    of the model ``kwargs`` describe, so that its M_ββ(q_eq) is the identified robot inertia, and
    ``bending_damping`` = c_eff unless ``kwargs`` set it."""
    bare = {k: v for k, v in kwargs.items() if k not in ("hanging_masses", "bending_damping")}
    s = step.inertia_scale(AnalyticModel(params, **bare))
    params = dataclasses.replace(params, backbone_density=params.backbone_density * s,
                                 cable_density=params.cable_density * s, disc_mass=params.disc_mass * s)
    return AnalyticModel(params, **({"bending_damping": step.damping} | kwargs))


_TOML_KEYS = (("cable", "cable"), ("weight_kg", "weight_kg"), ("step_N", "step_N"), ("q_eq", "q_eq"),
              ("omega_n", "omega_n_rad_s"), ("omega_n_se", "omega_n_se_rad_s"), ("zeta", "zeta"),
              ("zeta_se", "zeta_se"), ("dc_gain", "dc_gain_rad_per_N"), ("dc_gain_se", "dc_gain_se_rad_per_N"),
              ("moment_arm", "moment_arm_m"), ("inertia", "inertia_kg_m2"), ("inertia_se", "inertia_se_kg_m2"),
              ("damping", "damping_N_m_s_per_rad"), ("damping_se", "damping_se_N_m_s_per_rad"),
              ("weight_inertia", "weight_inertia_kg_m2"), ("rms_residual", "rms_residual_rad"),
              ("n_samples", "n_samples"), ("source", "source"))


def step_to_toml(step: StepCalibration) -> list[str]:
    """The ``[step_response]`` section of a calibration TOML, as lines."""
    def text(v):
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, (tuple, list)):
            return "[" + ", ".join(repr(float(x)) for x in v) + "]"
        return str(v) if isinstance(v, int) else repr(float(v))
    return (["[step_response]  # M_eff y'' + c_eff y' + k_eff y = D_j dF about q_eq (y: bend in cable's plane)"]
            + [f"{key} = {text(getattr(step, attr))}" for attr, key in _TOML_KEYS] + [""])


def step_from_toml(section: dict) -> StepCalibration:
    """A :class:`StepCalibration` from a parsed ``[step_response]`` table; KeyError names a missing key."""
    values = {attr: section[key] for attr, key in _TOML_KEYS if key != "source"}
    values["q_eq"] = tuple(float(v) for v in validation.vector("step_response.q_eq", values["q_eq"], 3))
    values["cable"] = validation.integer("step_response.cable", values["cable"], 1, 3)
    values["n_samples"] = validation.integer("step_response.n_samples", values["n_samples"], 1)
    for attr in ("omega_n", "inertia"):
        values[attr] = validation.number(f"step_response.{attr}", values[attr], 0.0, math.inf, lo_open=True)
    values["damping"] = validation.number("step_response.damping", values["damping"], 0.0, math.inf)
    return StepCalibration(**{k: (v if k in ("cable", "n_samples", "q_eq") else float(v)) for k, v in values.items()},
                           source=str(section.get("source", "")))
