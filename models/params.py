"""Robot parameters: one frozen dataclass in SI units, validated on construction."""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass

from .validation import integer, number, out_of_range

__all__ = ["RobotParams", "NAME_PATTERN", "MAX_DISCS"]

NAME_PATTERN = r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}"  # a robot name is used as a file / directory name
MAX_DISCS = 1001  # the analytic model; the twin bounds its elements (models.mjcf_layout.MAX_ELEMENTS)


@dataclass(frozen=True)
class RobotParams:
    """Geometry and materials of a one-segment multi-backbone continuum robot.

    All values SI. ``n_discs`` counts the base and the end disc, so the robot has
    ``n_sections = n_discs - 1`` equal sections.

    Attributes:
        name: preset name, used in output paths: 1-64 characters of letters, digits, ``.``, ``_``,
            ``-``, starting with a letter or digit (:data:`NAME_PATTERN`).
        n_discs: number of discs incl. base and end disc, in [2, MAX_DISCS].
        length: L0, undeformed primary-backbone length, m.
        backbone_diameter: primary NiTi backbone diameter, m.
        backbone_youngs_modulus: austenite modulus Ea, Pa.
        backbone_martensite_modulus: stress-induced martensite modulus Em, Pa.
        backbone_poisson_ratio: Poisson ratio of NiTi, (0, 0.5).
        backbone_density: kg/m^3.
        cable_diameter: secondary-backbone diameter, m.
        cable_youngs_modulus: Es, Pa.
        cable_density: kg/m^3.
        pitch_radius: d, distance of the secondary backbones from the centre line, m.
        disc_mass: mass of one disc, kg.
        disc_radius: outer radius of a disc, m (> pitch_radius).
        disc_thickness: m.
        friction_coefficient: mu of the cable-hole contact (capstan law), >= 0.
        niti_loading_start_stress, niti_loading_finish_stress: austenite → martensite
            plateau of the backbone's superelastic law, start and end, Pa (twin only).
        niti_unloading_start_stress, niti_unloading_finish_stress: martensite → austenite
            plateau on unloading, start (higher) and end (lower, >= 0), Pa (twin only).
        niti_transformation_strain: recoverable strain of full transformation, 1.
        niti_residual_strain: permanent strain left by a full transformation, 1.
    """

    name: str
    n_discs: int
    length: float
    backbone_diameter: float
    backbone_youngs_modulus: float
    backbone_martensite_modulus: float
    backbone_poisson_ratio: float
    backbone_density: float
    cable_diameter: float
    cable_youngs_modulus: float
    cable_density: float
    pitch_radius: float
    disc_mass: float
    disc_radius: float
    disc_thickness: float
    friction_coefficient: float = 0.0
    niti_loading_start_stress: float = 5.2e8
    niti_loading_finish_stress: float = 6.0e8
    niti_unloading_start_stress: float = 3.0e8
    niti_unloading_finish_stress: float = 2.0e8
    niti_transformation_strain: float = 0.07
    niti_residual_strain: float = 0.002

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or re.fullmatch(NAME_PATTERN, self.name) is None:
            raise ValueError(f"name = {self.name!r} is not a valid robot name: allowed 1-64 letters, digits, "
                             "'.', '_', '-', starting with a letter or digit (it names output files)")
        integer("n_discs", self.n_discs, 2, MAX_DISCS)
        for field in (
            "length", "backbone_diameter", "backbone_youngs_modulus",
            "backbone_martensite_modulus", "backbone_density", "cable_diameter",
            "cable_youngs_modulus", "cable_density", "pitch_radius", "disc_mass",
            "disc_radius", "disc_thickness",
        ):
            number(field, getattr(self, field), 0.0, math.inf, lo_open=True)
        number("backbone_poisson_ratio", self.backbone_poisson_ratio, 0.0, 0.5, lo_open=True, hi_open=True)
        number("friction_coefficient", self.friction_coefficient, 0.0)
        self._check_niti()
        if self.pitch_radius <= self.backbone_diameter / 2:
            raise out_of_range("pitch_radius", self.pitch_radius,
                               f"> backbone radius {self.backbone_diameter / 2!r}")
        if self.disc_radius <= self.pitch_radius:
            raise out_of_range("disc_radius", self.disc_radius, f"> pitch_radius {self.pitch_radius!r}")
        if self.disc_thickness >= self.length / self.n_sections:
            raise out_of_range("disc_thickness", self.disc_thickness,
                               f"< section length {self.length / self.n_sections!r}")

    def _check_niti(self) -> None:
        """0 <= σMf <= σMs <= σAs <= σAf <= 1e10 Pa, 0 < εL <= 0.2, 0 <= εres <= εL."""
        order = ("niti_unloading_finish_stress", "niti_unloading_start_stress",
                 "niti_loading_start_stress", "niti_loading_finish_stress")
        values = [number(name, getattr(self, name), 0.0, 1e10) for name in order]
        for k in range(3):
            if values[k] > values[k + 1]:
                raise ValueError(f"{order[k]} = {values[k]!r} is out of range: allowed <= {order[k + 1]} "
                                 f"= {values[k + 1]!r} (order {' <= '.join(order)})")
        number("niti_transformation_strain", self.niti_transformation_strain, 0.0, 0.2, lo_open=True)
        number("niti_residual_strain", self.niti_residual_strain, 0.0, self.niti_transformation_strain)

    # ---- derived quantities (all SI) ---------------------------------------------------
    @property
    def n_sections(self) -> int:
        """n, the number of sections between discs."""
        return self.n_discs - 1

    @property
    def backbone_area(self) -> float:
        """A_p, m^2."""
        return math.pi * self.backbone_diameter**2 / 4

    @property
    def backbone_second_moment(self) -> float:
        """I_p = pi D^4 / 64, m^4."""
        return math.pi * self.backbone_diameter**4 / 64

    @property
    def backbone_polar_moment(self) -> float:
        """J_p = pi D^4 / 32, m^4."""
        return math.pi * self.backbone_diameter**4 / 32

    @property
    def backbone_shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)), Pa (austenite)."""
        return self.backbone_youngs_modulus / (2 * (1 + self.backbone_poisson_ratio))

    @property
    def cable_area(self) -> float:
        """A_s, m^2."""
        return math.pi * self.cable_diameter**2 / 4

    @property
    def cable_second_moment(self) -> float:
        """I_s = pi d_s^4 / 64, m^4."""
        return math.pi * self.cable_diameter**4 / 64

    @property
    def backbone_mass(self) -> float:
        """m_p = rho A_p L0, kg."""
        return self.backbone_density * self.backbone_area * self.length

    @property
    def cable_mass(self) -> float:
        """m_s of one secondary backbone over L0, kg."""
        return self.cable_density * self.cable_area * self.length

    @property
    def validity_beta(self) -> float:
        """The paper's validity limit of the constant-curvature cable model, beta <= 0.2 n, rad."""
        return 0.2 * self.n_sections

    def replace(self, **changes) -> "RobotParams":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)
