"""Twin options: one frozen, validated dataclass (SI units)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from models.mjcf_layout import MAX_TIMESTEP, default_elements_per_section
from models.validation import number

__all__ = ["TwinOptions", "MATERIALS"]

MATERIALS = ("linear", "niti", "eq44", "eq45", "eq46")


def _bad(name, value, allowed):
    return ValueError(f"{name} = {value!r} is out of range: allowed {allowed}")


def _num(name, value, lo, hi, *, lo_open=False):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} = {value!r} must be a number")
    v = float(value)
    if not math.isfinite(v) or not ((lo < v) if lo_open else (lo <= v)) or v > hi:
        raise _bad(name, value, f"{'(' if lo_open else '['}{lo}, {hi}]")
    return v


@dataclass(frozen=True)
class TwinOptions:
    """How the twin is built and what its lab measures.

    Attributes:
        elements_per_section: k rigid elements per section (None: ceil(12/n)).
        timestep: s, in [1e-5, 2e-3] (docs/twin.md, stability).
        gravity_on_robot: gravity on the robot's own bodies (off: gravity compensation).
        friction: cable–disc friction, capstan law hole by hole (twin/friction.py).
        line_wrap: rad, wrap angle of the actuation line between gauge and base hole
            (friction there with the robot's μ; 0: none), in [0, 2π].
        material: NiTi bending law: "linear" (E = Ea), "niti" (superelastic fibre law,
            twin/niti.py), or the paper's fitted secant laws "eq44", "eq45", "eq46".
        hysteresis: loading/unloading hysteresis of the paper's laws (two-branch secant
            model; needs "eq44"/"eq45"/"eq46"; "niti" is hysteretic by itself).
        mocap_rate: Hz, motion-capture sample rate, in (0, 1/timestep].
        mocap_position_noise: m, σ of the tip position noise per axis.
        mocap_orientation_noise: rad, σ of the tip orientation noise per axis.
        tension_noise: N, σ of each tension gauge.
        hanging_masses: (3,) kg on cables 1..3, each in [0, 10].
        max_tension: N, upper bound of the cable actuators.
        damping_time: s, bending/torsion joint damping = damping_time · stiffness.
        axial_damping_time: s, axial joint damping = axial_damping_time · E·A/le.
        armature_time: s, hinge armature = armature_time² · stiffness.
        seed: seed of the noise generator.
    """

    elements_per_section: int | None = None
    timestep: float = 2e-3
    gravity_on_robot: bool = False
    friction: bool = False
    line_wrap: float = 0.0
    material: str = "linear"
    hysteresis: bool = False
    mocap_rate: float = 120.0
    mocap_position_noise: float = 0.2e-3
    mocap_orientation_noise: float = 5e-3
    tension_noise: float = 0.01
    hanging_masses: tuple = (0.0, 0.0, 0.0)
    max_tension: float = 50.0
    damping_time: float = 5e-4
    axial_damping_time: float = 2e-3
    armature_time: float = 2e-3
    seed: int = 0

    def __post_init__(self) -> None:
        k = self.elements_per_section
        if k is not None and (not isinstance(k, (int, np.integer)) or isinstance(k, bool) or not 1 <= k <= 64):
            raise _bad("elements_per_section", k, "None or an integer in [1, 64]")
        for name in ("gravity_on_robot", "friction", "hysteresis"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ValueError(f"{name} = {getattr(self, name)!r} must be True or False")
        if self.material not in MATERIALS:
            raise _bad("material", self.material, f"one of {MATERIALS}")
        if self.hysteresis and self.material in ("linear", "niti"):
            raise ValueError(f"hysteresis = True needs one of the paper's laws (eq44, eq45 or eq46); "
                             f"material = {self.material!r} has " + ("no loading branch to depart from"
                             if self.material == "linear" else "its own hysteresis (fibre law)"))
        number("line_wrap", self.line_wrap, 0.0, 2.0 * math.pi)
        ts = _num("timestep", self.timestep, 1e-5, MAX_TIMESTEP)
        _num("mocap_rate", self.mocap_rate, 0.0, 1.0 / ts, lo_open=True)
        _num("mocap_position_noise", self.mocap_position_noise, 0.0, 0.1)
        _num("mocap_orientation_noise", self.mocap_orientation_noise, 0.0, 1.0)
        _num("tension_noise", self.tension_noise, 0.0, 100.0)
        _num("max_tension", self.max_tension, 0.0, 1e4, lo_open=True)
        for name in ("damping_time", "axial_damping_time", "armature_time"):
            _num(name, getattr(self, name), 0.0, 1.0)
        hm = self.hanging_masses
        arr = None if isinstance(hm, str) else np.asarray(hm, dtype=float) if np.ndim(hm) == 1 else None
        if arr is None or arr.shape != (3,):
            raise _bad("hanging_masses", hm, "three masses in [0, 10] kg")
        for j, m in enumerate(arr):
            _num(f"hanging_masses[{j}]", float(m), 0.0, 10.0)
        object.__setattr__(self, "hanging_masses", tuple(float(m) for m in arr))
        if not isinstance(self.seed, (int, np.integer)) or isinstance(self.seed, bool) or self.seed < 0:
            raise _bad("seed", self.seed, "an integer >= 0")

    def replace(self, **changes) -> "TwinOptions":
        """A validated copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_kwargs(cls, **kwargs) -> "TwinOptions":
        """Like the constructor, but an unknown name is a ValueError listing the allowed ones."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(kwargs) - names)
        if unknown:
            raise ValueError(f"unknown twin option(s) {unknown}; allowed {sorted(names)}")
        return cls(**kwargs)

    def generator_options(self, n_sections: int) -> dict:
        """Keyword arguments for :func:`models.mjcf.build_spec`."""
        k = self.elements_per_section or default_elements_per_section(n_sections)
        return {"elements_per_section": int(k), "timestep": self.timestep,
                "gravity_on_robot": bool(self.gravity_on_robot), "hanging_masses": self.hanging_masses,
                "max_tension": self.max_tension, "damping_time": self.damping_time,
                "axial_damping_time": self.axial_damping_time, "armature_time": self.armature_time}
