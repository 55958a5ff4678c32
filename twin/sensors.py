"""The lab's sensors: motion capture of the end disc and tension gauges, with seeded noise."""

from __future__ import annotations

import numpy as np

from estimators import kinematics
from estimators.measurement import Measurement, Truth

__all__ = ["small_rotation", "bend_from_rotation", "Lab"]


def small_rotation(rng: np.random.Generator, sigma: float) -> np.ndarray:
    """exp([ω]×), ω ~ N(0, σ² I₃) rad (Rodrigues): a random rotation (3, 3) of size ~σ."""
    w = rng.normal(0.0, sigma, 3)
    a = float(np.linalg.norm(w))
    k = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if a < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + np.sin(a) / a * k + (1.0 - np.cos(a)) / a**2 * (k @ k)


def bend_from_rotation(rotation: np.ndarray) -> tuple[float, float]:
    """(β, γ) rad of an end disc whose axis is z = R[:, 2] = [sβcγ, sβsγ, cβ]; γ = 0 at β = 0."""
    z = rotation[:, 2]
    return float(np.arctan2(np.hypot(z[0], z[1]), z[2])), float(np.arctan2(z[1], z[0]))


class Lab:
    """Mocap (σ_p per axis, σ_o per axis of a body-frame rotation) and tension gauges (σ_F).

    All noise is drawn from ``rng``, in a fixed order per sample (position, orientation,
    tensions), so the same seed gives the same measurements.
    """

    def __init__(self, *, position_noise: float, orientation_noise: float, tension_noise: float) -> None:
        self.position_noise = float(position_noise)
        self.orientation_noise = float(orientation_noise)
        self.tension_noise = float(tension_noise)

    def measure(self, rng: np.random.Generator, time: float, truth: Truth) -> Measurement:
        """One sample of all sensors around ``truth`` at ``time`` s."""
        p = truth.tip_position + rng.normal(0.0, self.position_noise, 3)
        r = truth.tip_rotation @ small_rotation(rng, self.orientation_noise)
        tensions = truth.tensions + rng.normal(0.0, self.tension_noise, 3)
        return Measurement(time=time, tip_position=p, tip_rotation=r, tensions=tensions,
                           q_position=kinematics.q_from_tip_position(p),
                           q_orientation=kinematics.q_from_tip_pose(p, r), truth=truth)
