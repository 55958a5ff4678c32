"""The analytic model's constants as one public record, and its packed form for the kernels.

:class:`ModelRecord` lists every constant the compiled one-pose kernels
(:mod:`estimators._kernels`, :mod:`estimators._observer_kernels`) need, with units;
``AnalyticModel.record`` builds it once per model (a piecewise-linear modulus law
is required: a callable E(β) has no compiled form). ``packed`` is the same record as a
float64 vector (header slots of :mod:`estimators._kernels`, then the modulus table and
the two σ-integral banks), the single argument through which a kernel sees the model.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _kernels as k
from ._inertia import _POINT, _SEGMENT
from .modulus import PiecewiseLinearModulus

__all__ = ["ModelRecord"]


@dataclass(frozen=True)
class ModelRecord:
    """Constants of one :class:`~estimators.analytic_model.AnalyticModel` (SI units).

    Attributes:
        length: L0, m. pitch_radius: d, m. n_sections: n (discs − 1; chords, discs, wrap angle).
        chord: cable routing eq 5 (True) or eq 7 (False).
        ip_over_l0: I_p / L0, m³. esis: Es I_s, N·m². axial_stiffness: E A_p / L0, N/m.
        modulus_breaks, modulus_c0, modulus_c1: pieces E = c0 + c1 |β| (rad, Pa, Pa/rad).
        centre_mass: m_p + 3 m_s, kg. rotary_inertia: k = m_p D_p²/16 + 3 m_s D_s²/16, kg·m².
        offset_inertia: m_s d², kg·m². drive_masses: (3,) w_j = m_s + m_j, kg.
        drive_sum: Σ w_j, kg. drive_z1, drive_z2: Σ_j w_j e^{−ikφ_j} (k = 1, 2) as (re, im), kg.
        disc_mass: m_d, kg (0: no discs). disc_inertia: (I_⊥, I_axial), kg·m².
        friction_coefficient: μ (0: no friction). friction_velocity: v_s, m/s.
        weights: (3,) m_j g, N. bending_damping: c_β, N·m·s/rad (0: none).
    """

    length: float
    pitch_radius: float
    n_sections: int
    chord: bool
    ip_over_l0: float
    esis: float
    axial_stiffness: float
    modulus_breaks: tuple[float, ...]
    modulus_c0: tuple[float, ...]
    modulus_c1: tuple[float, ...]
    centre_mass: float
    rotary_inertia: float
    offset_inertia: float
    drive_masses: tuple[float, float, float]
    drive_sum: float
    drive_z1: tuple[float, float]
    drive_z2: tuple[float, float]
    disc_mass: float
    disc_inertia: tuple[float, float]
    friction_coefficient: float
    friction_velocity: float
    weights: tuple[float, float, float]
    bending_damping: float = 0.0
    packed: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "packed", self._pack())

    @classmethod
    def build(cls, params, law, inertia, *, chord: bool, friction_coefficient: float,
              friction_velocity: float, weights, bending_damping: float = 0.0) -> "ModelRecord":
        """The record from :class:`models.RobotParams`, a modulus law, an
        :class:`~estimators._inertia.InertiaModel` and the model's options (weights: m_j g, N).
        ValueError if the law is not piecewise linear (a callable E(β) has no compiled form)."""
        if not isinstance(law, PiecewiseLinearModulus):
            raise ValueError(f"modulus = {getattr(law, 'name', law)!r}: the compiled kernels (one-pose terms, "
                             "forward dynamics, observers) need a piecewise-linear law "
                             "(constant, eq44, eq45, eq46 or a PiecewiseLinearModulus)")
        p, ine = params, inertia
        return cls(
            length=p.length, pitch_radius=p.pitch_radius, n_sections=int(p.n_sections), chord=bool(chord),
            ip_over_l0=p.backbone_second_moment / p.length, esis=p.cable_youngs_modulus * p.cable_second_moment,
            axial_stiffness=p.backbone_youngs_modulus * p.backbone_area / p.length,
            modulus_breaks=tuple(map(float, law.breaks)), modulus_c0=tuple(map(float, law.c0)),
            modulus_c1=tuple(map(float, law.c1)), centre_mass=ine.mc, rotary_inertia=ine.k_rot,
            offset_inertia=ine.m_offset, drive_masses=tuple(ine.w), drive_sum=ine.w0,
            drive_z1=(ine.z1.real, ine.z1.imag), drive_z2=(ine.z2.real, ine.z2.imag), disc_mass=ine.md,
            disc_inertia=(ine.i_perp, ine.i_ax) if ine.md > 0 else (0.0, 0.0),
            friction_coefficient=float(friction_coefficient), friction_velocity=float(friction_velocity),
            weights=tuple(float(w) for w in weights), bending_damping=float(bending_damping))

    def _pack(self) -> np.ndarray:
        head = np.zeros(k.HEADER)
        head[[k.L0, k.PITCH, k.IP_L0, k.ESIS, k.KA, k.CHORD, k.NSEC]] = (
            self.length, self.pitch_radius, self.ip_over_l0, self.esis, self.axial_stiffness,
            float(self.chord), self.n_sections)
        head[[k.MC, k.KROT, k.MOFF]] = self.centre_mass, self.rotary_inertia, self.offset_inertia
        head[k.W1:k.W1 + 3] = self.drive_masses
        head[[k.W0, k.Z1R, k.Z1I, k.Z2R, k.Z2I]] = (self.drive_sum, *self.drive_z1, *self.drive_z2)
        head[[k.MD, k.IPERP, k.IAX]] = (self.disc_mass, *self.disc_inertia)
        head[[k.MU, k.VS]] = self.friction_coefficient, self.friction_velocity
        head[k.WEIGHT1:k.WEIGHT1 + 3] = self.weights
        head[k.DAMP] = self.bending_damping
        mod = np.concatenate([self.modulus_breaks, self.modulus_c0, self.modulus_c1])
        seg, point = _bank_vector(_SEGMENT), _bank_vector(_POINT)
        head[k.NMOD], head[k.OFF_MOD] = len(self.modulus_breaks), k.HEADER
        head[k.OFF_SEG] = k.HEADER + mod.size
        head[k.OFF_POINT] = head[k.OFF_SEG] + seg.size
        return np.concatenate([head, mod, seg, point])


def _bank_vector(bank) -> np.ndarray:
    """A FormBank packed as the kernels read it (:data:`estimators._kernels.BANK_HEADER`)."""
    assert bank._pmax == 0, "the kernels evaluate forms with non-positive powers only"
    odd = np.zeros(len(bank.names))
    odd[bank._odd_rows] = 1.0
    series = bank._parity  # (n_terms, n_forms): coefficients of x^{2k} (even forms) or x^{2k+1} (odd)
    head = [bank.switch, len(bank._basis), len(bank.names), series.shape[0], bank._pmin, bank._mmax]
    return np.concatenate([head, bank._plan_p, bank._plan_t, bank._closed.ravel(), odd, series.ravel()]).astype(float)
