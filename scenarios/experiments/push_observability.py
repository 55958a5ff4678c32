"""The push's observability report: each estimator's predicted force spread beside the measured one.

For every constant-curvature observer (IFS, EIFS, EFOGM × Lc mode) the lab's sensor noise
(mocap position σ_p, orientation σ_o, gauge σ_F of the config) is propagated through the
observer's own equations, linearised at the peak of the push (the twin's noise-free pose,
tensions and push at the peak sample held still; :func:`estimators.observability.propagated_covariance`).
Beside it: a seeded Monte-Carlo of the same equations on that still pose with white noise
(the nonlinear answer: EFOGM's Q_f = tanh(ΔL̇/v_s)·… saturates when σ(ΔL̇) ≫ v_s, where the
first-order covariance overstates it), and the spread measured on the twin: the standard
deviation of the force error over the samples at the peak (|F| ≥ 99 % of it), linear trend
removed. SAFE and SAFE-Fz0 report their own covariance; its value at the peak is used.

The poorly observed direction is the largest eigenvector of the predicted force covariance,
named by :func:`estimators.observability.direction_name`; each sensor's share of the
variance along it names the noise that dominates.
"""

from __future__ import annotations

import numpy as np

from estimators.lc_simulated import shared_batches
from estimators.observability import (SENSORS, direction_name, noisy_log, observability, propagated_covariances,
                                      stationary_log)

__all__ = ["BURN_IN_S", "RESPONSE_S", "MONTE_CARLO_SAMPLES", "MONTE_CARLO_MAX_S", "peak_mask", "observability_summary",
           "peak_inputs"]

RESPONSE_S = 1.0            # s of impulse response after the perturbed sample (EFOGM forgets in ~5/Kp)
MONTE_CARLO_SAMPLES = 1200  # noisy samples of the equations' Monte-Carlo (σ to ~2–7 %) ...
MONTE_CARLO_MAX_S = 20.0    # ... at most this long (bounded work at a low mocap rate)
BURN_IN_S = 1.0             # s before the perturbed sample: EFOGM's residual starts at 0 (e^{−Kp t} of it left)
_AXES = ("x", "y", "z")


def peak_mask(window: np.ndarray, true_force: np.ndarray) -> np.ndarray:
    """(N,) bool: the window's samples with |F| ≥ 99 % of its peak; true_force (N, 3) N."""
    f = np.linalg.norm(true_force, axis=1)
    return window & (f >= 0.99 * np.max(f[window]))


def _measured_spread(e: np.ndarray, t: np.ndarray) -> dict | None:
    """σ of the error (M, 3) N at the times t (M,) s, each axis' linear trend in time removed."""
    if len(e) < 10:
        return None
    tt = t - t.mean()
    a = np.column_stack([np.ones_like(tt), tt])
    resid = e - a @ np.linalg.lstsq(a, e, rcond=None)[0]
    return {ax: float(resid[:, k].std()) for k, ax in enumerate(_AXES)}


def _entry(cov: dict, disc_axis: np.ndarray, samples, measured) -> dict:
    rep = observability(cov["total"])
    d = rep.weakest_direction
    share = {s: float(d @ cov[s][:3, :3] @ d) for s in SENSORS if s in cov}
    total = sum(share.values()) or 1.0
    out = {"sigma_predicted_N": dict(zip(_AXES, rep.force_sigma.tolist())),
           "weakest_direction": d.tolist(), "weakest_sigma_N": rep.weakest_sigma,
           "strongest_sigma_N": rep.strongest_sigma, "poorly_observed": direction_name(d, disc_axis),
           "variance_share": {s: v / total for s, v in share.items()}, "error_std_N": measured}
    if samples is not None:   # (S, 3) N: the equations' Monte-Carlo
        mc = np.zeros((6, 6))
        mc[:3, :3] = np.cov(samples, rowvar=False)
        rep_mc = observability(mc)
        out["sigma_monte_carlo_N"] = dict(zip(_AXES, rep_mc.force_sigma.tolist()))
        out["poorly_observed_monte_carlo"] = direction_name(rep_mc.weakest_direction, disc_axis)
    return out


def observability_summary(config, run, observers: dict, peak_error: dict, peak_covariance: dict, *, model,
                          seed: int) -> dict:
    """{estimator: {Lc mode: entry}} (module doc); ``observers`` keyed as ``peak_error`` (each is reset
    before use: the estimate stage's own will do); ``model``: the estimators' model (each observer
    carries it; kept for the callers).

    ``peak_error``: {key: (M, 3) N} each estimate's error at the peak samples (:func:`peak_mask`);
    ``peak_covariance``: {key: (6, 6)} the covariance at the last peak sample of the observers
    that report one (SAFE). :func:`peak_inputs` makes both from whole-run estimates and scores.

    Entry: ``sigma_predicted_N`` {x, y, z} (first order); ``sigma_monte_carlo_N`` and
    ``poorly_observed_monte_carlo`` (the equations with white noise, seed ``seed``; CC observers
    but the ``simulated`` Lc mode; absent if a noisy gauge reads below the observers' tolerance); ``error_std_N`` (measured on
    the twin at the peak; None with fewer than 10 peak samples); ``weakest_direction`` (3,),
    ``weakest_sigma_N``, ``strongest_sigma_N``, ``poorly_observed`` (in words),
    ``variance_share`` {sensor: fraction of the variance along the weakest direction}.
    """
    log = run.log
    mask = peak_mask(run.window, log.true_wrench[:, :3])
    k = int(np.flatnonzero(mask)[-1])
    rot = log.true_tip_rotation[k]
    noise = {"position_noise": config.mocap_position_noise, "orientation_noise": config.mocap_orientation_noise,
             "tension_noise": config.tension_noise}
    start = max(1, int(round(BURN_IN_S * config.mocap_rate)))  # > 0: the constant mode's Lc is sample 0's
    still = stationary_log(log.true_tip_position[k], rot, log.true_tensions[k], rate=config.mocap_rate,
                           duration=BURN_IN_S + RESPONSE_S, wrench=log.true_wrench[k], q=log.true_q[k])
    n_mc = max(2, min(MONTE_CARLO_SAMPLES, int(MONTE_CARLO_MAX_S * config.mocap_rate)))
    long = stationary_log(log.true_tip_position[k], rot, log.true_tensions[k], rate=config.mocap_rate,
                          duration=(n_mc + start - 1) / config.mocap_rate,
                          wrench=log.true_wrench[k], q=log.true_q[k])
    noisy = noisy_log(long, seed=seed, **noise)
    linearised = {key: observers[key] for key in peak_error if key not in peak_covariance}
    predicted = propagated_covariances(linearised, still, start, **noise)
    out: dict = {}
    with shared_batches():   # the constant Lc's static solve once for the observers sharing a model
        for key, err in peak_error.items():
            measured = _measured_spread(err, run.t[mask])
            if key in peak_covariance:   # SAFE, SAFE-Fz0: the filter's own covariance at the peak
                entry = _entry({"total": peak_covariance[key]}, rot[:, 2], None, measured)
            else:
                samples = None   # simulated Lc: no Monte-Carlo (its online RK4 would be ~half the report's time)
                try:
                    if key.lc_mode != "simulated":
                        samples = observers[key].batch(noisy).wrench[start:, :3]
                except ValueError:   # a gauge's noise below the observers' tension tolerance
                    pass
                entry = _entry(predicted[key], rot[:, 2], samples, measured)
            out.setdefault(key.estimator, {})[key.lc_mode] = entry
    return out


def peak_inputs(estimates: dict, scores: dict, mask: np.ndarray) -> tuple[dict, dict]:
    """(peak_error, peak_covariance) of :func:`observability_summary` from whole-run estimates
    {key: EstimateLog} and scores {key: ForceScore}; mask: (N,) bool, :func:`peak_mask`."""
    k = int(np.flatnonzero(mask)[-1])
    covs = {key: np.array(est.covariance[k]) for key, est in estimates.items()
            if getattr(est, "covariance", None) is not None}
    return {key: scores[key].error[mask] for key in estimates}, covs
