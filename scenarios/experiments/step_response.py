"""step-response (paper eq 42-43): identify omega_n, zeta and G(s) of beta per cable tension.

A weight (default 500 g) hangs on cable 1. ``mode = "release"``: the robot starts straight
at rest with the weight held and it is let go at t = 0 (a step of F1 = m g with the
weight's inertia in the loop). ``mode = "step"``: the twin first settles under the weight,
then cable 1 gets ``step_N`` of extra tension. The response beta(t) is fitted by a damped
sinusoid (zero crossings and log decrement for the first guess, then least squares),
giving omega_n, zeta and the DC gain G(0) = delta beta / delta F1, hence
G(s) = G(0) omega_n^2 / (s^2 + 2 zeta omega_n s + omega_n^2). Done on the twin's mocap
beta and true beta, and on the analytic model's simulate() both as the paper modelled it
(no weight or disc inertia) and with the same masses as the twin, each also against the
model's small-oscillation linearisation; printed beside the paper's identification.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import eigh
from scipy.optimize import least_squares

from estimators.analytic_model import AnalyticModel
from scenarios.cli.common import entry_points, script_main
from scenarios.experiments.lab import to_log
from scenarios.io import names
from scenarios.io.config import config_to_dict
from scenarios.io.results import Frame, FrameSampler, ScenarioResult, format_text_table
from twin import Twin

__all__ = ["CONFIG", "StepResponseConfig", "DEFAULT_ROBOTS", "PAPER", "SecondOrderFit",
           "identify_second_order", "linearised_omega_n", "planar_beta", "run", "format_table",
           "add_arguments", "main"]

DEFAULT_ROBOTS = ("paper-3disc", "paper-7disc")

# eq 42 / 43 as printed: G(s) = K / (s² + c1 s + ωn²), keyed by number of discs
PAPER = {3: {"K": 32.0, "c1": 0.7824, "omega_n": 30.456, "zeta": 0.0128},
         7: {"K": 79.126, "c1": 0.7284, "omega_n": 47.892, "zeta": 0.0076}}


@dataclass(frozen=True)
class StepResponseConfig:
    mode: str = field(default="release", metadata={"choices": ("release", "step"),
                                                   "help": "release the weight, or step the tension"})
    weight_g: float = field(default=500.0, metadata={"range": (0.0, 10000.0), "unit": "g"})
    cable: int = field(default=1, metadata={"range": (1, 3)})
    step_N: float = field(default=2.0, metadata={"range": (0.01, 50.0), "unit": "N",
                                                 "help": "extra tension of mode step"})
    duration_s: float = field(default=4.0, metadata={"range": (0.2, 600.0), "unit": "s",
                                                     "help": "twin response time after the step"})
    baseline_s: float = field(default=0.5, metadata={"range": (0.01, 60.0), "unit": "s",
                                                     "help": "mode step: beta averaged before the step"})
    model_duration_s: float = field(default=1.0, metadata={
        "range": (0.0, 600.0), "unit": "s", "help": "analytic simulate() time (0: skip it)"})
    model_rtol: float = field(default=1e-6, metadata={"range": (1e-12, 1e-3)})
    modulus: str = field(default="constant", metadata={"choices": ("constant", "eq44", "eq45", "eq46"),
                                                       "help": "analytic model modulus law"})
    material: str = field(default="linear", metadata={"choices": ("linear", "eq44", "eq45", "eq46"),
                                                      "help": "twin NiTi bending law"})
    friction: bool = field(default=False, metadata={"help": "cable-disc friction (twin and model)"})
    mocap_rate: float = field(default=120.0, metadata={"range": (10.0, 1000.0), "unit": "Hz"})
    frame_interval_s: float = field(default=0.02, metadata={"gt": 0.0, "unit": "s"})
    settle_tol: float = field(default=1e-7, metadata={"range": (1e-12, 1e-2), "unit": "m/s"})
    settle_max_s: float = field(default=30.0, metadata={"range": (0.1, 1000.0), "unit": "s"})

    def __post_init__(self) -> None:
        if self.mode == "release" and not self.weight_g > 0:
            raise ValueError(f"config key 'weight_g' = {self.weight_g!r} is out of range: "
                             "mode 'release' needs a weight > 0 g")


CONFIG = StepResponseConfig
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


def _tf_text(gain: float, fit_or_paper) -> str:
    if isinstance(fit_or_paper, dict):
        k, c1, wn = fit_or_paper["K"], fit_or_paper["c1"], fit_or_paper["omega_n"]
    else:
        k, c1, _ = fit_or_paper.transfer_function(gain)
        wn = fit_or_paper.omega_n
    c1_text = f"{c1:.4g}" if abs(c1) >= 1e-6 * wn else "0"
    return f"{k:.4g}/(s²+{c1_text}s+{wn:.5g}²)"


def _fit_record(fit: SecondOrderFit, gain: float, **extra) -> dict:
    k, c1, c0 = fit.transfer_function(gain)
    return {"omega_n_rad_s": fit.omega_n, "zeta": fit.zeta, "dc_gain_rad_per_N": gain,
            "tf_num_den": [k, 1.0, c1, c0], "rms_residual_rad": fit.rms_residual, **extra}


def run(config: StepResponseConfig, *, robot, seed: int = 0, progress=None) -> ScenarioResult:
    """Step or release response on the twin and the analytic model (see the module doc)."""
    progress = progress or (lambda *_: None)
    j = config.cable - 1
    masses = np.zeros(3)
    masses[j] = config.weight_g / 1000.0
    twin = Twin.from_robot(robot, material=config.material, friction=config.friction,
                           mocap_rate=config.mocap_rate, seed=seed, hanging_masses=tuple(masses))
    g = float(-twin.model.opt.gravity[2])
    extra = np.zeros(3)
    if config.mode == "step":
        twin.settle(tol=config.settle_tol, max_time=config.settle_max_s)
        base = to_log(twin.run(config.baseline_s))
        beta0 = {"measured": float(np.mean([planar_beta(q, config.cable) for q in base.q_position])),
                 "true": float(np.mean([planar_beta(q, config.cable) for q in base.true_q]))}
        extra[j] = config.step_N
        twin.set_tensions(extra)
        delta_f = config.step_N
    else:  # the twin starts straight at rest with the weight held; released at t = 0
        beta0 = {"measured": 0.0, "true": 0.0}
        delta_f = masses[j] * g
    t_step = twin.time
    frames, sampler = [], FrameSampler(config.frame_interval_s)

    def on_sample(tw, sample):
        if sampler.due(sample.time):
            frames.append(Frame.from_twin(tw))
        progress((sample.time - t_step) / config.duration_s, "twin")

    log = to_log(twin.run(config.duration_s, callback=on_sample))
    t, meas, true = log.time, log.q_position, log.true_q
    series = {names.q("beta", "measured"): meas[:, 0], names.q("beta", "true"): true[:, 0],
              names.q("Lc", "measured"): meas[:, 2], names.q("Lc", "true"): true[:, 2],
              names.tension(config.cable, "measured"): log.tensions[:, j],
              names.tension(config.cable, "true"): log.true_tensions[:, j]}
    identified, fits = {}, {}
    for src, y in (("measured", planar_beta(meas, config.cable)), ("true", planar_beta(true, config.cable))):
        fit = identify_second_order(t, y, t0=t_step)
        fits[f"twin_{src}"] = fit
        identified[f"twin_{src}"] = _fit_record(fit, (fit.y_final - beta0[src]) / delta_f)
        series[names.q("beta", f"fit_{src}")] = fit.evaluate(t)

    group_time = {}
    if config.model_duration_s > 0:
        # paper: weights only as tension (eq 21 has cable mass only); masses: same masses as the twin
        variants = {
            "paper": (AnalyticModel(robot, modulus=config.modulus, friction=config.friction, gravity=g),
                      masses * g),
            "masses": (AnalyticModel(robot, modulus=config.modulus, friction=config.friction, gravity=g,
                                     include_disc_mass=True, hanging_masses=masses), np.zeros(3)),
        }
        t_model = np.arange(0.0, config.model_duration_s + 1e-12, 1.0 / config.mocap_rate)
        group_time[names.MODEL_GROUP] = t_step + t_model
        for k, (name, (model, before)) in enumerate(variants.items()):
            progress(k / len(variants), f"analytic model ({name})")
            after = before + extra
            q0 = (np.array([0.0, 0.0, robot.length]) if config.mode == "release"
                  else model.solve_static(before))
            traj = model.simulate(t_model, q0, np.zeros(3), after, rtol=config.model_rtol,
                                  atol=config.model_rtol * 1e-3, method="LSODA")
            q_eq = model.solve_static(after, q0=q0)
            fit = identify_second_order(t_model, planar_beta(traj.q, config.cable))
            fits[f"model_{name}"] = fit
            identified[f"model_{name}"] = _fit_record(
                fit, (fit.y_final - planar_beta(q0, config.cable)) / delta_f,
                omega_n_linearised_rad_s=linearised_omega_n(model, q_eq, after),
                dc_gain_static_rad_per_N=float(planar_beta(q_eq, config.cable)
                                               - planar_beta(q0, config.cable)) / delta_f)
            series[names.model_q("beta", name)] = planar_beta(traj.q, config.cable)
            series[names.model_q("Lc", name)] = traj.q[:, 2]

    paper = PAPER.get(robot.n_discs)
    labels = {"twin_measured": "twin, mocap β", "twin_true": "twin, true β",
              "model_paper": "model, paper's masses", "model_masses": "model, + weight & discs"}
    header = ["source", "omega_n_rad_s", "zeta", "dc_gain_rad_per_N", "G(s)", "omega_n_linearised_rad_s"]
    rows = [[labels[k], r["omega_n_rad_s"], r["zeta"], r["dc_gain_rad_per_N"],
             _tf_text(r["dc_gain_rad_per_N"], fits[k]), r.get("omega_n_linearised_rad_s")]
            for k, r in identified.items()]
    if paper is not None:
        rows.append([f"paper eq {42 if robot.n_discs == 3 else 43}", paper["omega_n"], paper["zeta"],
                     paper["K"] / paper["omega_n"] ** 2, _tf_text(0.0, paper), None])
    summary = {
        "robot": robot.name, "mode": config.mode, "cable": config.cable,
        "weight_kg": float(masses[j]), "delta_F_N": float(delta_f), "gravity_m_s2": g,
        "identified": identified,
        "paper": None if paper is None else {**paper, "dc_gain_rad_per_N": paper["K"] / paper["omega_n"] ** 2},
    }
    return ScenarioResult(
        name="step-response",
        config={"scenario": config_to_dict(config), "robot": robot.name, "seed": seed},
        time=t, series=series, frames=frames, summary=summary,
        tables={"identification": (header, rows)}, group_time=group_time)


def format_table(result: ScenarioResult) -> str:
    header, rows = result.tables["identification"]
    s = result.summary
    what = (f"release of {s['weight_kg'] * 1000:g} g" if s["mode"] == "release" else
            f"step of {s['delta_F_N']:g} N on top of {s['weight_kg'] * 1000:g} g")
    title = (f"step response (eq 42-43) — {s['robot']}, {what} on cable {s['cable']} "
             f"(ΔF1 = {s['delta_F_N']:.3f} N)")
    names = ["source", "ωn rad/s", "ζ", "G(0) rad/N", "G(s)", "ωn linearised"]
    return format_text_table(names, rows, title=title, notes=[
        "paper's printed 'Hz' are rad/s; the analytic model has no structural damping (ζ ≈ 0)."])


add_arguments, main = entry_points(__name__)


if __name__ == "__main__":
    sys.exit(script_main(sys.modules[__name__]))
