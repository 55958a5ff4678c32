"""Twin options: one frozen, validated dataclass (SI units).

The fields shared with the MJCF generator take their defaults and their checks from
:data:`models.mjcf_options.DEFAULTS` / :func:`models.mjcf_options.check_options`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from models import validation as check
from models.mjcf_options import DEFAULTS, check_options
from models.mjcf_layout import default_elements_per_section

__all__ = ["TwinOptions", "MATERIALS", "GENERATOR_FIELDS"]

MATERIALS = ("linear", "niti", "eq44", "eq45", "eq46")

#: TwinOptions fields passed on to the generator (``models.mjcf.build_spec``).
GENERATOR_FIELDS = tuple(DEFAULTS)


@dataclass(frozen=True)
class TwinOptions:
    """How the twin is built and what its lab measures.

    Attributes:
        elements_per_section: k rigid elements per section (None: ceil(12/n)).
        timestep: s, in [1e-5, 2e-3] (docs/twin.md, stability).
        gravity: (3,) m/s², base frame; the weights pull m·|g|, the robot feels it if
            ``gravity_on_robot``.
        gravity_on_robot: gravity on the robot's own bodies (off: gravity compensation).
        secondary_backbones: the secondary backbones' bending stiffness and mass (off: a
            plain rod; the cables stay as massless tension paths).
        disc_mass: kg per disc, in [0, 10] (None: the robot's ``disc_mass``).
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
        damping_time: s, joint rotation damping = damping_time · bending stiffness.
        axial_damping_time: s, axial joint damping = axial_damping_time · E·A/le.
        armature_time: s, ball-joint armature = armature_time² · bending stiffness.
        seed: seed of the noise generator.
    """

    elements_per_section: int | None = DEFAULTS["elements_per_section"]
    timestep: float = DEFAULTS["timestep"]
    gravity: tuple = DEFAULTS["gravity"]
    gravity_on_robot: bool = DEFAULTS["gravity_on_robot"]
    secondary_backbones: bool = DEFAULTS["secondary_backbones"]
    disc_mass: float | None = DEFAULTS["disc_mass"]
    friction: bool = False
    line_wrap: float = 0.0
    material: str = "linear"
    hysteresis: bool = False
    mocap_rate: float = 120.0
    mocap_position_noise: float = 0.2e-3
    mocap_orientation_noise: float = 5e-3
    tension_noise: float = 0.01
    hanging_masses: tuple = DEFAULTS["hanging_masses"]
    max_tension: float = DEFAULTS["max_tension"]
    damping_time: float = DEFAULTS["damping_time"]
    axial_damping_time: float = DEFAULTS["axial_damping_time"]
    armature_time: float = DEFAULTS["armature_time"]
    seed: int = 0

    def __post_init__(self) -> None:
        k = self.elements_per_section
        if k is not None:
            try:
                check.integer("elements_per_section", k, 1, 64)
            except ValueError:
                raise check.out_of_range("elements_per_section", k, "None or an integer in [1, 64]") from None
        gen = check_options({name: getattr(self, name) for name in GENERATOR_FIELDS})
        for name in GENERATOR_FIELDS:
            object.__setattr__(self, name, gen[name])
        for name in ("friction", "hysteresis"):
            check.boolean(name, getattr(self, name))
        check.choice("material", self.material, MATERIALS)
        if self.hysteresis and self.material in ("linear", "niti"):
            raise ValueError(f"hysteresis = True needs one of the paper's laws (eq44, eq45 or eq46); "
                             f"material = {self.material!r} has " + ("no loading branch to depart from"
                             if self.material == "linear" else "its own hysteresis (fibre law)"))
        check.number("line_wrap", self.line_wrap, 0.0, 2.0 * math.pi)
        check.number("mocap_rate", self.mocap_rate, 0.0, 1.0 / self.timestep, lo_open=True)
        check.number("mocap_position_noise", self.mocap_position_noise, 0.0, 0.1)
        check.number("mocap_orientation_noise", self.mocap_orientation_noise, 0.0, 1.0)
        check.number("tension_noise", self.tension_noise, 0.0, 100.0)
        check.integer("seed", self.seed, 0)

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
        """Keyword arguments for :func:`models.mjcf.build_spec` (k resolved for ``n_sections``)."""
        gen = {name: getattr(self, name) for name in GENERATOR_FIELDS}
        gen["elements_per_section"] = int(self.elements_per_section or default_elements_per_section(n_sections))
        return gen
