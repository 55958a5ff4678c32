"""Twin options: one frozen, validated dataclass (SI units)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from models.mjcf_layout import MAX_TIMESTEP, default_elements_per_section
from models.validation import boolean, choice, integer, number, out_of_range, vector

__all__ = ["TwinOptions", "MATERIALS"]

MATERIALS = ("linear", "eq44", "eq45", "eq46")


@dataclass(frozen=True)
class TwinOptions:
    """How the twin is built and what its lab measures.

    Attributes:
        elements_per_section: k rigid elements per section (None: ceil(12/n)).
        timestep: s, in [1e-5, 2e-3] (docs/twin.md, stability).
        gravity_on_robot: gravity on the robot's own bodies (off: gravity compensation).
        friction: cable–disc friction as tendon frictionloss from the capstan term.
        material: NiTi bending law: "linear" (E = Ea), "eq44", "eq45", "eq46".
        hysteresis: loading/unloading hysteresis (two-branch secant model; needs a
            non-linear ``material``).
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
        if self.elements_per_section is not None:
            try:
                integer("elements_per_section", self.elements_per_section, 1, 64)
            except ValueError:
                raise out_of_range("elements_per_section", self.elements_per_section,
                                   "None or an integer in [1, 64]") from None
        for name in ("gravity_on_robot", "friction", "hysteresis"):
            boolean(name, getattr(self, name))
        choice("material", self.material, MATERIALS)
        if self.hysteresis and self.material == "linear":
            raise ValueError("hysteresis = True needs a non-linear material (eq44, eq45 or eq46); "
                             "material = 'linear' has no loading branch to depart from")
        ts = number("timestep", self.timestep, 1e-5, MAX_TIMESTEP)
        number("mocap_rate", self.mocap_rate, 0.0, 1.0 / ts, lo_open=True)
        number("mocap_position_noise", self.mocap_position_noise, 0.0, 0.1)
        number("mocap_orientation_noise", self.mocap_orientation_noise, 0.0, 1.0)
        number("tension_noise", self.tension_noise, 0.0, 100.0)
        number("max_tension", self.max_tension, 0.0, 1e4, lo_open=True)
        for name in ("damping_time", "axial_damping_time", "armature_time"):
            number(name, getattr(self, name), 0.0, 1.0)
        masses = vector("hanging_masses", self.hanging_masses, 3, 0.0, 10.0)
        object.__setattr__(self, "hanging_masses", tuple(float(m) for m in masses))
        integer("seed", self.seed, 0)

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
