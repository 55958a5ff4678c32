"""As-built robots: a preset perturbed the way manufacturing and lab set-up do, seeded.

A real robot is never its drawing. :func:`as_built` draws one robot inside documented
tolerance bands (each quantity uniform in its band, independently; relative bands are
fractions of the nominal value):

=====================  ============  ==========================================
quantity               band          per
=====================  ============  ==========================================
hole pitch radius      ± 0.1 mm      every hole of every disc (n + 1, 3)
disc position          ± 0.2 mm      every disc above the base, along the rod (n,)
backbone diameter      ± 1 %         robot
cable diameter         ± 1 %         robot (the three secondary backbones alike)
Ea, Em, Es             ± 3 %         robot (each modulus independently)
disc mass              ± 10 %        every disc (n,)
gauge offset           ± 0.02 N      gauge (3,)
gauge gain             ± 1 %         gauge (3,)
mocap–gauge time skew  ± 5 ms        lab (the gauges' clock lags the mocap's by it)
=====================  ============  ==========================================

The twin is built from an :class:`AsBuiltRobot`; the estimators only ever see the nominal
preset (or what calibration identifies). :meth:`AsBuiltRobot.to_dict` is the truth a
run records. numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from . import validation
from .params import RobotParams

__all__ = ["Tolerances", "AsBuiltRobot", "as_built", "as_drawn", "resolve"]


@dataclass(frozen=True)
class Tolerances:
    """Half-widths of the uniform tolerance bands (SI; ``*_rel`` are fractions)."""

    pitch_radius: float = 1e-4
    disc_position: float = 2e-4
    diameter_rel: float = 0.01
    modulus_rel: float = 0.03
    disc_mass_rel: float = 0.10
    gauge_offset: float = 0.02
    gauge_gain_rel: float = 0.01
    time_skew: float = 5e-3

    def __post_init__(self) -> None:
        for f in fields(self):
            hi = 0.5 if f.name.endswith("_rel") else 0.1
            validation.number(f"tolerances.{f.name}", getattr(self, f.name), 0.0, hi)


@dataclass(frozen=True)
class AsBuiltRobot:
    """One built robot and its lab (SI).

    Attributes:
        nominal: the preset it was built to.
        params: the preset with the robot-wide values as built (diameters, moduli, mean
            pitch radius, mean disc mass, length = end-disc position).
        disc_positions: (n,) m, arc length of discs 1..n along the undeformed rod.
        hole_pitch_radii: (n + 1, 3) m, pitch radius of cable j's hole in disc k (base k = 0).
        disc_masses: (n,) kg of discs 1..n.
        gauge_offset: (3,) N; gauge_gain: (3,): reading = gain · tension + offset.
        time_skew: s, the gauges' time stamps lag the mocap's by this.
        seed: the seed it was drawn with (None: as drawn, no deviation).
    """

    nominal: RobotParams
    params: RobotParams
    disc_positions: np.ndarray
    hole_pitch_radii: np.ndarray
    disc_masses: np.ndarray
    gauge_offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gauge_gain: np.ndarray = field(default_factory=lambda: np.ones(3))
    time_skew: float = 0.0
    seed: int | None = None

    def __post_init__(self) -> None:
        n = self.nominal.n_sections
        pos = validation.array("disc_positions", self.disc_positions, (n,))
        if np.any(np.diff(np.concatenate([[0.0], pos])) <= self.nominal.disc_thickness):
            raise ValueError(f"disc_positions = {pos.tolist()} must increase by more than a disc thickness")
        radii = validation.array("hole_pitch_radii", self.hole_pitch_radii, (n + 1, 3))
        if np.any(radii <= 0.5 * self.params.backbone_diameter) or np.any(radii >= self.params.disc_radius):
            raise ValueError(f"hole_pitch_radii must lie between the backbone radius and the disc radius, "
                             f"got [{radii.min()}, {radii.max()}] m")
        masses = validation.array("disc_masses", self.disc_masses, (n,))
        if np.any(masses < 0):
            raise ValueError(f"disc_masses = {masses.tolist()} must be >= 0 kg")
        gain = validation.array("gauge_gain", self.gauge_gain, (3,))
        if np.any(gain <= 0):
            raise ValueError(f"gauge_gain = {gain.tolist()} must be > 0")
        for name, value in (("disc_positions", pos), ("hole_pitch_radii", radii), ("disc_masses", masses),
                            ("gauge_offset", validation.array("gauge_offset", self.gauge_offset, (3,))),
                            ("gauge_gain", gain)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "time_skew", validation.number("time_skew", self.time_skew, -1.0, 1.0))

    @property
    def section_lengths(self) -> np.ndarray:
        """(n,) m, rod length between consecutive discs (base first)."""
        return np.diff(np.concatenate([[0.0], self.disc_positions]))

    def to_dict(self) -> dict:
        """JSON-ready truth: every as-built value beside its nominal."""
        p, q = self.params, self.nominal
        robot = {k: {"as_built": getattr(p, k), "nominal": getattr(q, k)} for k in (
            "length", "backbone_diameter", "cable_diameter", "backbone_youngs_modulus",
            "backbone_martensite_modulus", "cable_youngs_modulus", "pitch_radius", "disc_mass")}
        return {"seed": self.seed, "robot": robot, "disc_positions_m": self.disc_positions.tolist(),
                "hole_pitch_radii_m": self.hole_pitch_radii.tolist(), "disc_masses_kg": self.disc_masses.tolist(),
                "gauge_offset_N": self.gauge_offset.tolist(), "gauge_gain": self.gauge_gain.tolist(),
                "time_skew_s": self.time_skew}


def as_drawn(robot: RobotParams) -> AsBuiltRobot:
    """The robot exactly as its preset says (no deviation, ideal gauges, no skew)."""
    n = robot.n_sections
    return AsBuiltRobot(nominal=robot, params=robot,
                        disc_positions=robot.length * np.arange(1, n + 1) / n,
                        hole_pitch_radii=np.full((n + 1, 3), robot.pitch_radius),
                        disc_masses=np.full(n, robot.disc_mass))


def as_built(robot: RobotParams, seed: int, tolerances: Tolerances = Tolerances()) -> AsBuiltRobot:
    """One robot drawn inside ``tolerances`` with ``seed`` (int >= 0); same seed, same robot."""
    seed = validation.integer("as_built", seed, 0)
    rng = np.random.default_rng([seed, 0xA5B1])             # a stream of its own, apart from lab noise
    tol, n = tolerances, robot.n_sections

    def rel(value, band, size=None):
        return value * (1.0 + rng.uniform(-band, band, size))

    # fixed draw order: robot-wide values, then per-disc, then the lab
    changes = {"backbone_diameter": rel(robot.backbone_diameter, tol.diameter_rel),
               "cable_diameter": rel(robot.cable_diameter, tol.diameter_rel),
               "backbone_youngs_modulus": rel(robot.backbone_youngs_modulus, tol.modulus_rel),
               "backbone_martensite_modulus": rel(robot.backbone_martensite_modulus, tol.modulus_rel),
               "cable_youngs_modulus": rel(robot.cable_youngs_modulus, tol.modulus_rel)}
    radii = robot.pitch_radius + rng.uniform(-tol.pitch_radius, tol.pitch_radius, (n + 1, 3))
    positions = robot.length * np.arange(1, n + 1) / n + rng.uniform(-tol.disc_position, tol.disc_position, n)
    masses = rel(robot.disc_mass, tol.disc_mass_rel, n)
    offset = rng.uniform(-tol.gauge_offset, tol.gauge_offset, 3)
    gain = rel(1.0, tol.gauge_gain_rel, 3)
    skew = float(rng.uniform(-tol.time_skew, tol.time_skew))
    params = robot.replace(**{k: float(v) for k, v in changes.items()}, length=float(positions[-1]),
                           pitch_radius=float(radii.mean()), disc_mass=float(masses.mean()))
    return AsBuiltRobot(nominal=robot, params=params, disc_positions=positions, hole_pitch_radii=radii,
                        disc_masses=masses, gauge_offset=offset, gauge_gain=gain, time_skew=skew, seed=seed)


def resolve(robot: RobotParams, value: "int | AsBuiltRobot | None") -> AsBuiltRobot:
    """The robot ``value`` names: None as drawn, an int seed >= 0 :func:`as_built`, or an AsBuiltRobot of ``robot``."""
    if value is None:
        return as_drawn(robot)
    if isinstance(value, AsBuiltRobot):
        if value.nominal != robot:
            raise ValueError(f"as_built was drawn for robot {value.nominal.name!r}, not {robot.name!r}")
        return value
    return as_built(robot, value)
