"""NiTi bending laws per joint: the paper's modulus corrections and a loading/unloading hysteresis.

The joint springs of the MJCF carry the linear law, M = (Ea·Ip + 3·Es·Is)/le · θ. A joint of
length le bent by θ (θ = (θx, θy), rad) has curvature κ = |θ|/le; the constant-curvature
robot with that curvature everywhere has β_eq = κ·L0 = N·|θ|. The paper's laws E(β) (eq 44–46)
are secant moduli of the bent backbone, so the NiTi moment of the joint is

    M_L(θ) = E(N|θ|)·Ip/le · θ                                   (loading branch)

(conservative: it is ∇ of Ip/le·∫_0^|θ| E(N t) t dt). The steel secondary backbones stay linear.

Hysteresis (two-branch secant model): the moment moves elastically with the austenite
slope Ea·Ip/le about a residual bend θr, M = Ea·Ip/le·(θ − θr), and may not exceed the
loading branch, |M| ≤ |M_L(θ)|. On loading past the previous maximum the moment rides on
M_L and θr grows (θr = θ − M/(Ea·Ip/le)); on unloading it drops elastically, so at M = 0
the joint keeps θr = θmax·(1 − E(β_max)/Ea): the residual strain of the paper's §4.1.1.
Reloading returns to the loading branch at the previous maximum (memory).

The twin adds, per joint, the generalized torque  τ = Ea·Ip/le·θ − M  on top of the springs.
"""

from __future__ import annotations

import numpy as np

__all__ = ["LAWS", "modulus", "BendingMaterial"]

LAWS = ("linear", "eq44", "eq45", "eq46")


def _pieces(law: str, ea: float, em: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(β_start rad, c0 Pa, c1 Pa/rad) with E = c0 + c1·β on [β_start_k, β_start_k+1)."""
    table = {
        "linear": ((0.0, ea, 0.0),),
        # eq 44 (3 discs, cable loading): Ea | −2.0e10(β−0.1) + Ea | Em
        "eq44": ((0.0, ea, 0.0), (0.1, ea + 2.0e10 * 0.1, -2.0e10), (0.9, em, 0.0)),
        # eq 45 (3 discs, external force): Ea | −Ea(β−0.1) + Ea | −1.75e10(β−0.6) + Em | Em
        "eq45": ((0.0, ea, 0.0), (0.1, ea + 0.1 * ea, -ea), (0.4, em + 1.75e10 * 0.6, -1.75e10),
                 (0.6, em, 0.0)),
        # eq 46 (7 discs, external force): Ea | −1.5e10(β−0.6) + Em | Em
        "eq46": ((0.0, ea, 0.0), (0.2, em + 1.5e10 * 0.6, -1.5e10), (1.7, em, 0.0)),
    }
    if law not in table:
        raise ValueError(f"material = {law!r} is not a known law; allowed {LAWS}")
    start, c0, c1 = (np.array(col, dtype=float) for col in zip(*table[law]))
    return start, c0, c1


def modulus(law: str, beta, *, youngs_modulus: float, martensite_modulus: float) -> np.ndarray:
    """E(β), Pa, of law ``law`` at |β| (rad, any shape)."""
    start, c0, c1 = _pieces(law, youngs_modulus, martensite_modulus)
    b = np.abs(np.asarray(beta, dtype=float))
    k = np.searchsorted(start, b, side="right") - 1
    return c0[k] + c1[k] * b


class BendingMaterial:
    """NiTi bending correction torques of all N joints.

    Args:
        law: "linear", "eq44", "eq45" or "eq46".
        n_elements: N. element_length: le, m, or (N,) le_i of a non-uniform chain. second_moment: Ip, m⁴.
        youngs_modulus: Ea, Pa (the springs' modulus). martensite_modulus: Em, Pa.
        hysteresis: two-branch secant model (module docstring).
    """

    def __init__(self, law: str, *, n_elements: int, element_length: float, second_moment: float,
                 youngs_modulus: float, martensite_modulus: float, hysteresis: bool = False) -> None:
        self.law, self.hysteresis = law, bool(hysteresis)
        self._start, self._c0, self._c1 = _pieces(law, youngs_modulus, martensite_modulus)
        self._n = int(n_elements)
        self._ea = float(youngs_modulus)
        if np.ndim(element_length) == 0:
            self._k_ip = second_moment / element_length  # Ip/le, m³
            self._beta_per_theta = float(self._n)        # β_eq = N·|θ|
        else:
            le = np.asarray(element_length, dtype=float)
            self._k_ip = second_moment / le              # Ip/le_i, (N,) m³
            self._beta_per_theta = le.sum() / le         # β_eq = (L/le_i)·|θ_i|
        self._k_col = self._k_ip if np.ndim(self._k_ip) == 0 else self._k_ip[:, None]   # against (N, 2)
        self.residual = np.zeros((self._n, 2))           # θr (N, 2), rad

    def reset(self) -> None:
        self.residual[:] = 0.0

    def get_state(self) -> np.ndarray:
        return self.residual.copy()

    def set_state(self, state: np.ndarray) -> None:
        self.residual[:] = state

    def moment(self, theta: np.ndarray) -> np.ndarray:
        """NiTi moment (N, 2) N·m of joints bent by θ (N, 2) rad; updates θr with hysteresis."""
        mag = np.hypot(theta[:, 0], theta[:, 1])
        b = self._beta_per_theta * mag                                # β_eq = N·|θ| (L/le_i·|θ_i|)
        k = np.searchsorted(self._start, b, side="right") - 1
        load = (self._c0[k] + self._c1[k] * b) * self._k_ip           # E(β_eq)·Ip/le
        m_load = load[:, None] * theta                                # eq 44–46 as secant moments
        if not self.hysteresis:
            return m_load
        m_el = self._ea * self._k_col * (theta - self.residual)       # elastic about θr
        el = np.hypot(m_el[:, 0], m_el[:, 1])
        cap = load * mag                                              # |M_L(θ)|
        over = el > cap
        if np.any(over):
            scale = np.where(over, cap / np.where(over, el, 1.0), 1.0)
            m_el = m_el * scale[:, None]
            k_over = self._k_ip if np.ndim(self._k_ip) == 0 else self._k_ip[over, None]
            self.residual[over] = theta[over] - m_el[over] / (self._ea * k_over)
        return m_el

    def correction(self, theta: np.ndarray) -> np.ndarray:
        """τ = Ea·Ip/le·θ − M(θ), (N, 2) N·m: what to add to the linear joint springs."""
        return self._ea * self._k_col * theta - self.moment(theta)
