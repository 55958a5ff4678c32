"""Superelastic NiTi: a 1D stress–strain law with a transformation plateau, integrated over the rod.

**Fibre law** (strain ε → stress σ, state: martensite fraction ξ ∈ [0, 1], its sign s, the
permanent strain εp and the largest fraction ξpk reached in direction s):

    ε = σ·C(ξ) + s·εL·ξ + εp,        C(ξ) = (1 − ξ)/Ea + ξ/Em           (series mixture)

* A → M (loading) while |σ| rises through σ_AM(ξ) = σAs + ξ(σAf − σAs): ξ grows so that
  |σ| = σ_AM(ξ); beyond ξ = 1 the martensite is elastic (slope Em).
* M → A (unloading) while |σ| falls through σ_MA(ξ) = σMf + ξ(σMs − σMf): ξ shrinks so that
  |σ| = σ_MA(ξ); at ξ = 0 the austenite is elastic again (slope Ea).
* Between the two lines the mixture is elastic with compliance C(ξ) (ξ frozen).
* Each newly transformed fraction leaves εres per unit ξ as permanent strain:
  dεp = s·εres·dξ while ξ > ξpk (so a full cycle to ξ = 1 leaves εres at σ = 0).

On monotonic loading σ(ε) is continuous and non-decreasing: elastic to σAs at ε = σAs/Ea, the
plateau σ_AM(ξ) to ε = σAf/Em + εL + εres, then elastic martensite. The loops dissipate

    D = ∫ [½σ_AM² C′ + (εL + εres)σ_AM] dξ − ∫ [½σ_MA² C′ + εL σ_MA] dξ,   C′ = 1/Em − 1/Ea,

(the complementary energy ½σ²C(ξ) returns to 0 at σ = 0; ``loop_dissipation``).

**Section** (backbone radius c): fibres at (x, y) = r(cos φ, sin φ), r at 4 Gauss–Legendre points
of ∫_0^c · r dr, φ at 16 equal angles (exact for ∫y² dA = πc⁴/4). A joint of length le bent by
θ = (θx, θy) has curvature κ = θ/le and fibre strain ε = κx·y − κy·x; its moment

    M = (∫σ·y dA, −∫σ·x dA),          = Ea·I·κ while every fibre is austenite.

The twin's joint springs carry Ea·Ip/le·θ; :meth:`NiTiBending.correction` returns
Ea·Ip/le·θ − M(θ) for ``qfrc_applied``. The fibre states advance once per call.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["NiTiLaw", "NiTiBending", "fibre_stress", "loop_dissipation"]

N_RADIAL, N_ANGULAR = 4, 16


class NiTiLaw:
    """Parameters of the fibre law (Pa, strain 1), read from a :class:`models.RobotParams`."""

    def __init__(self, ea: float, em: float, start_am: float, finish_am: float, start_ma: float,
                 finish_ma: float, transformation_strain: float, residual_strain: float) -> None:
        self.ea, self.em = float(ea), float(em)
        self.start_am, self.finish_am = float(start_am), float(finish_am)
        self.start_ma, self.finish_ma = float(start_ma), float(finish_ma)
        self.eps_l, self.eps_res = float(transformation_strain), float(residual_strain)

    @classmethod
    def from_robot(cls, r) -> "NiTiLaw":
        return cls(r.backbone_youngs_modulus, r.backbone_martensite_modulus, r.niti_loading_start_stress,
                   r.niti_loading_finish_stress, r.niti_unloading_start_stress, r.niti_unloading_finish_stress,
                   r.niti_transformation_strain, r.niti_residual_strain)

    def array(self) -> np.ndarray:
        """(8,) [Ea, Em, σAs, σAf, σMs, σMf, εL, εres] for the kernels."""
        return np.array([self.ea, self.em, self.start_am, self.finish_am, self.start_ma, self.finish_ma,
                         self.eps_l, self.eps_res])


@numba.njit(cache=True, _nrt=False)
def _root(a: float, b: float, c: float) -> float:
    """Larger root of a·x² + b·x + c = 0 (a ≥ 0, b > 0), stable for a → 0."""
    return -2.0 * c / (b + math.sqrt(max(b * b - 4.0 * a * c, 0.0)))


@numba.njit(cache=True, _nrt=False)
def _fibre(eps, p, st):
    """σ (Pa) of a fibre at strain ``eps``; advances its state st = [ξ, s, εp, ξpk] in place."""
    ea, em, sas, saf, sms, smf, el, er = p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]
    c1 = 1.0 / em - 1.0 / ea
    xi, s, ep, pk = st[0], st[1], st[2], st[3]
    for _ in range(2):                                   # a reverse to ξ = 0 may be followed by A → M
        e = eps - ep
        if xi <= 0.0:
            xi = 0.0
            sig = e * ea
            if abs(sig) <= sas:
                break
            sn = 1.0 if sig > 0.0 else -1.0
            if sn != s:                                   # transformation in the other direction
                s, pk = sn, 0.0
        sig = (e - s * el * xi) / (1.0 / ea + xi * c1)   # elastic trial, ξ frozen
        t = s * e
        a0, a1 = sas, saf - sas                          # σ_AM(ξ) = a0 + a1 ξ
        r0, r1 = smf, sms - smf                          # σ_MA(ξ) = r0 + r1 ξ
        if s * sig > a0 + a1 * xi and xi < 1.0:          # A → M: (a0 + a1 x)(1/Ea + c1 x) + εL x = t
            x = _root(a1 * c1, a0 * c1 + a1 / ea + el, a0 / ea - t)
            if x > pk:                                   # past the old peak: + εres (x − ξpk) as well
                x = _root(a1 * c1, a0 * c1 + a1 / ea + el + er, a0 / ea - t - er * pk)
            x = min(max(x, xi), 1.0)
            if x > pk:
                ep += s * er * (x - pk)
                pk = x
            xi = x
            sig = (eps - ep - s * el * xi) / (1.0 / ea + xi * c1)
            break
        if s * sig < r0 + r1 * xi:                      # M → A: (r0 + r1 x)(1/Ea + c1 x) + εL x = t
            x = _root(r1 * c1, r0 * c1 + r1 / ea + el, r0 / ea - t) if t > r0 / ea else 0.0
            xi = min(max(x, 0.0), xi)
            sig = (e - s * el * xi) / (1.0 / ea + xi * c1)
            if xi > 0.0:
                break
            continue                                     # back to austenite: check A → M again
        break
    st[0], st[1], st[2], st[3] = xi, s, ep, pk
    return sig


@numba.njit(cache=True)
def fibre_stress(strains, p, state):
    """σ (n,) Pa along a strain history (n,) of one fibre; ``state`` (4,) advanced in place."""
    out = np.empty(strains.shape[0])
    for i in range(strains.shape[0]):
        out[i] = _fibre(strains[i], p, state)
    return out


@numba.njit(cache=True, _nrt=False)
def _section(theta, inv_le, fx, fy, fw, p, state, k_lin, out):
    """out (N, 2) = k_lin·θ − M(θ) N·m for joints θ (N, 2); fibre states (N, F, 4) advance.

    Per joint i: κ = θ_i / le_i with ``inv_le`` (N,) 1/m, and ``k_lin`` (N,) = Ea·I/le_i N·m/rad.

    A joint whose fibres are all virgin austenite (ξ = εp = 0) and stay below σAs is linear,
    M = Ea·I·κ exactly: its correction is 0 and its fibres are left as they are.
    """
    for i in range(theta.shape[0]):
        kx, ky = theta[i, 0] * inv_le[i], theta[i, 1] * inv_le[i]
        clean, emax = True, 0.0
        for f in range(fx.shape[0]):
            clean = clean and state[i, f, 0] == 0.0 and state[i, f, 2] == 0.0
            emax = max(emax, abs(kx * fy[f] - ky * fx[f]))
        if clean and p[0] * emax <= p[2]:
            out[i, 0] = out[i, 1] = 0.0
            continue
        mx, my = 0.0, 0.0
        for f in range(fx.shape[0]):
            sig = _fibre(kx * fy[f] - ky * fx[f], p, state[i, f])
            mx += fw[f] * sig * fy[f]
            my -= fw[f] * sig * fx[f]
        out[i, 0] = k_lin[i] * theta[i, 0] - mx
        out[i, 1] = k_lin[i] * theta[i, 1] - my


def section_fibres(radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fibre positions x, y (F,) m and areas w (F,) m² of a solid circle of ``radius`` (Σw = πc²)."""
    g, gw = np.polynomial.legendre.leggauss(N_RADIAL)
    r = 0.5 * radius * (g + 1.0)
    wr = 0.5 * radius * gw * r                           # ∫_0^c f(r) r dr
    phi = (np.arange(N_ANGULAR) + 0.5) * 2.0 * np.pi / N_ANGULAR
    x = (r[:, None] * np.cos(phi)[None]).ravel()
    y = (r[:, None] * np.sin(phi)[None]).ravel()
    w = (wr[:, None] * np.full(N_ANGULAR, 2.0 * np.pi / N_ANGULAR)[None]).ravel()
    return x, y, w


def loop_dissipation(law: NiTiLaw, xi_max: float, *, first: bool = True) -> float:
    """D, J/m³, of one cycle σ = 0 → ξ = ξmax → σ = 0 (closed form of the module docstring).

    ``first``: the fraction is transformed for the first time (εres applies).
    """
    ea, em, sas, saf, sms, smf = law.ea, law.em, law.start_am, law.finish_am, law.start_ma, law.finish_ma
    c1, x = 1.0 / em - 1.0 / ea, float(xi_max)

    def integral(a0, a1, b):                             # ∫_0^x ½(a0 + a1ξ)² C′ + b(a0 + a1ξ) dξ
        sq = a0 * a0 * x + a0 * a1 * x * x + a1 * a1 * x**3 / 3.0
        return 0.5 * c1 * sq + b * (a0 * x + 0.5 * a1 * x * x)

    b_load = law.eps_l + (law.eps_res if first else 0.0)
    return integral(sas, saf - sas, b_load) - integral(smf, sms - smf, law.eps_l)


class NiTiBending:
    """NiTi bending correction of N joints, one fibre state per joint and fibre.

    Args:
        law: :class:`NiTiLaw`. n_elements: N. element_length: le, m, one for all joints or (N,) per
        joint (an as-built chain). radius: backbone radius c, m.
    Same interface as :class:`twin.material.BendingMaterial`: ``correction(θ (N, 2) rad) ->
    (N, 2) N·m``, ``reset``, ``get_state``, ``set_state``.
    """

    law_name = "niti"
    hysteresis = True

    def __init__(self, law: NiTiLaw, *, n_elements: int, element_length, radius: float) -> None:
        self.law = law
        self._p = law.array()
        n = int(n_elements)
        le = np.asarray(element_length, dtype=float)
        if le.ndim > 1 or (le.ndim == 1 and le.shape != (n,)) or not np.all(le > 0.0):
            raise ValueError(f"element_length must be > 0, scalar or ({n},); got {element_length!r}")
        self._inv_le = np.ascontiguousarray(np.broadcast_to(1.0 / le, (n,)))   # (N,) 1/m
        self._fx, self._fy, self._fw = section_fibres(radius)
        self._k = law.ea * float(np.sum(self._fw * self._fy**2)) * self._inv_le   # (N,) Ea·I/le_i, quadrature I
        self.state = np.zeros((int(n_elements), self._fx.size, 4))
        self._out = np.zeros((int(n_elements), 2))
        self.reset()

    @property
    def second_moment(self) -> float:
        """Σ w·y² of the fibres, m⁴ (= πc⁴/4 to rounding)."""
        return float(np.sum(self._fw * self._fy**2))

    def reset(self) -> None:
        self.state[:] = 0.0
        self.state[..., 1] = 1.0

    def get_state(self) -> np.ndarray:
        return self.state.copy()

    def set_state(self, state: np.ndarray) -> None:
        self.state[:] = state

    def moment(self, theta: np.ndarray) -> np.ndarray:
        """NiTi moment (N, 2) N·m of joints bent by θ (N, 2) rad (advances the fibre states)."""
        return self._k[:, None] * np.asarray(theta, dtype=float) - self.correction(theta)

    def correction(self, theta: np.ndarray) -> np.ndarray:
        """τ = Ea·I/le·θ − M(θ), (N, 2) N·m: what to add to the linear joint springs."""
        th = np.ascontiguousarray(theta, dtype=float)
        _section(th, self._inv_le, self._fx, self._fy, self._fw, self._p, self.state, self._k, self._out)
        return self._out.copy()

    def kernel_args(self) -> tuple:
        """Arguments of the compiled section update for callers that keep θ and out themselves."""
        return self._inv_le, self._fx, self._fy, self._fw, self._p, self.state, self._k


section_update = _section
