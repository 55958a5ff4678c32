"""Discretisation of the backbone into a joint chain: geometry and joint constants (no MuJoCo).

The rod of length L0 is cut into N = n·k elements of length le = L0/N. A joint sits at the
mid-point of every element, s_i = (i − ½)·le, i = 1..N, so the rigid links between joints
have length le and the first and last links le/2. An as-built robot has sections of their own
lengths s_j (``section_lengths``): section j's k elements are s_j/k long, joint i still sits at
its element's mid-point, and the link from joint i to joint i + 1 is (le_i + le_{i+1})/2. Bending every joint by θ = κ·le puts the
link i along the arc's chord direction i·κ·le and the tip tangent exactly on the arc's;
the tip position is off the arc by O(le²) only (midpoint rule), instead of the (n+1)/n
overestimate of a chain with its joints at the element bases.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .params import RobotParams

__all__ = ["ChainLayout", "cable_angle", "TARGET_ELEMENTS", "MAX_TIMESTEP", "MAX_ELEMENTS",
           "default_elements_per_section"]

MAX_ELEMENTS = 128  # N = n·k rigid elements of a twin (its cost per step grows with N; default ~12)

#: Largest allowed timestep, s: the default armature and axial damping times (2 ms) keep the
#: element modes stable up to about 3 ms (docs/twin.md, stability).
MAX_TIMESTEP = 2e-3

#: Elements in the whole backbone the default k aims at (docs/twin.md, convergence study).
TARGET_ELEMENTS = 12


def default_elements_per_section(n_sections: int) -> int:
    """Default k = ceil(12 / n), about 12 elements per backbone (3 discs: 6, 7 discs: 2)."""
    return max(1, math.ceil(TARGET_ELEMENTS / n_sections))


def cable_angle(cable: int) -> float:
    """Angle of cable j = 1, 2, 3 from +x about the backbone: 2π(j − 1)/3, rad."""
    if cable not in (1, 2, 3):
        raise ValueError(f"cable = {cable!r} is out of range: must be 1, 2 or 3")
    return 2.0 * math.pi * (cable - 1) / 3.0


@dataclass(frozen=True)
class ChainLayout:
    """Joint chain of a robot cut into ``elements_per_section`` elements per section.

    Attributes:
        robot: the robot.
        elements_per_section: k >= 1.
        secondary_backbones: lump the three secondary backbones' bending stiffness and mass
            on the axis (False: a plain rod, the primary backbone alone).
        section_lengths: (n,) m, rod length of each section (None: all L0/n). Lengths equal
            to L0/n within 1e-12·L0 count as uniform, so a robot as drawn gives exactly the
            uniform chain.
    """

    robot: RobotParams
    elements_per_section: int
    secondary_backbones: bool = True
    section_lengths: tuple | None = None

    def __post_init__(self) -> None:
        k = self.elements_per_section
        if not isinstance(k, int) or isinstance(k, bool) or not 1 <= k <= 64:
            raise ValueError(f"elements_per_section = {k!r} is out of range: must be an integer in [1, 64]")
        n = self.robot.n_sections * k
        if n > MAX_ELEMENTS:
            raise ValueError(f"the twin of robot {self.robot.name!r} would have n_sections x elements_per_section = "
                             f"{self.robot.n_sections} x {k} = {n} elements: allowed at most {MAX_ELEMENTS} "
                             f"(n_discs <= {MAX_ELEMENTS + 1} with one element per section)")
        if self.section_lengths is not None:
            r = self.robot
            s = np.asarray(self.section_lengths, dtype=float)
            if s.shape != (r.n_sections,) or not np.all(s > 0):
                raise ValueError(f"section_lengths = {s.tolist()} must be {r.n_sections} positive lengths (m)")
            uniform = np.all(np.abs(s - r.length / r.n_sections) <= 1e-12 * r.length)
            object.__setattr__(self, "section_lengths", None if uniform else tuple(s.tolist()))

    @property
    def uniform(self) -> bool:
        """All elements le = L0/N long."""
        return self.section_lengths is None

    @property
    def element_lengths(self) -> np.ndarray:
        """(N,) m: le_i, section j's k elements s_j/k each (uniform: L0/N)."""
        if self.section_lengths is None:
            return np.full(self.n_elements, self.element_length)
        return np.repeat(np.asarray(self.section_lengths) / self.elements_per_section, self.elements_per_section)

    @property
    def n_elements(self) -> int:
        """N = n·k."""
        return self.robot.n_sections * self.elements_per_section

    @property
    def element_length(self) -> float:
        """le = L0 / N, m (the mean element length of a non-uniform chain)."""
        return self.robot.length / self.n_elements

    def joint_arclength(self, i: int) -> float:
        """s_i of joint i = 1..N (mid-point of element i) in the undeformed rod, m."""
        if self.section_lengths is None:
            return (i - 0.5) * self.element_length
        le = self.element_lengths
        return float(np.sum(le[:i - 1]) + 0.5 * le[i - 1])

    def disc_element(self, j: int) -> int:
        """Element whose body carries disc j = 1..n (at +le/2 from its joint): j·k."""
        return j * self.elements_per_section

    # ---- joint constants (each joint stands for one element of length le) -------------
    @property
    def bending_stiffness(self) -> float:
        """(E·Ip + 3·Es·Is)/le, N·m/rad, per joint (secondary backbones lumped; E·Ip/le without)."""
        r = self.robot
        secondary = 3.0 * r.cable_youngs_modulus * r.cable_second_moment if self.secondary_backbones else 0.0
        return (r.backbone_youngs_modulus * r.backbone_second_moment + secondary) / self.element_length

    @property
    def backbone_bending_stiffness(self) -> float:
        """E·Ip/le, N·m/rad: the NiTi part of :attr:`bending_stiffness`."""
        r = self.robot
        return r.backbone_youngs_modulus * r.backbone_second_moment / self.element_length

    @property
    def torsion_stiffness(self) -> float:
        """G·Jp/le, N·m/rad (primary backbone only)."""
        r = self.robot
        return r.backbone_shear_modulus * r.backbone_polar_moment / self.element_length

    @property
    def axial_stiffness(self) -> float:
        """E·Ap/le, N/m (primary backbone only, as eq 10)."""
        r = self.robot
        return r.backbone_youngs_modulus * r.backbone_area / self.element_length

    def element_bending_stiffness(self) -> np.ndarray:
        """(N,) N·m/rad: :attr:`bending_stiffness` of each element from its own length le_i."""
        r = self.robot
        secondary = 3.0 * r.cable_youngs_modulus * r.cable_second_moment if self.secondary_backbones else 0.0
        return (r.backbone_youngs_modulus * r.backbone_second_moment + secondary) / self.element_lengths

    def element_torsion_stiffness(self) -> np.ndarray:
        """(N,) N·m/rad: G·Jp/le_i."""
        r = self.robot
        return r.backbone_shear_modulus * r.backbone_polar_moment / self.element_lengths

    def element_axial_stiffness(self) -> np.ndarray:
        """(N,) N/m: E·Ap/le_i."""
        r = self.robot
        return r.backbone_youngs_modulus * r.backbone_area / self.element_lengths

    @property
    def line_density(self) -> float:
        """ρp·Ap + 3·ρs·As, kg/m: backbone plus the three secondary backbones, lumped on the axis."""
        r = self.robot
        secondary = 3.0 * r.cable_density * r.cable_area if self.secondary_backbones else 0.0
        return r.backbone_density * r.backbone_area + secondary
