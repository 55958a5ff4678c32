"""Exact 3D elasticity of the ball-joint chain: energy of the relative rotation, its torques.

Joint i's ball holds the rotation R of element i relative to element i − 1 (quaternion q,
MuJoCo's qpos); its three DOFs are the angular velocity ω in element i's frame, i.e. a
virtual rotation is R → R·exp([δω]×). With the rotation vector φ = log R (|φ| ≤ π, element
frame) the elastic energy is

    V(φ) = ½ φᵀ K φ,    K = diag(k_b, k_b, k_t),  k_b = (E·Ip + 3·Es·Is)/le,  k_t = G·J/le.

Since log(R·exp([δω]×)) = φ + J_r⁻¹(φ)·δω + O(δω²), the generalized torque is

    τ = −J_r⁻ᵀ(φ)·K·φ = −J_l⁻¹(φ)·K·φ,
    J_l⁻¹(φ)·f = f − ½ φ×f + c(θ) φ×(φ×f),   c(θ) = 1/θ² − (1 + cos θ)/(2θ sin θ),  θ = |φ|.

MuJoCo's ball stiffness applies −k_b·φ, which is exact for the isotropic part because
J_l⁻¹(φ)·φ = φ. What remains is applied as ``qfrc_applied``:

    τ_a = J_l⁻¹(φ)·f_φ,   f_φ = −(k_t − k_b)·φ_z·e_z + (m_x, m_y, 0),

with m = (m_x, m_y) any further bending moment conjugate to φ⊥ = (φ_x, φ_y) (the NiTi
correction of ``twin.material``). For anisotropic K the naive −K·φ is not a gradient: it
misses −½ φ×f + c φ×(φ×f) with f = −(k_t − k_b) φ_z e_z.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["rotation_vectors", "ball_torques", "torsion_torques", "elastic_energy"]


@numba.njit(cache=True, _nrt=False)
def _log(w: float, x: float, y: float, z: float) -> tuple:
    if w < 0.0:                      # q and −q: the same rotation, take |φ| ≤ π
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    # φ = 2·atan2(s, w)/s · v;  small s: 2/w·(1 − s²/(3w²))
    f = 2.0 * math.atan2(s, w) / s if s > 1e-7 else 2.0 / w * (1.0 - s * s / (3.0 * w * w))
    return f * x, f * y, f * z


@numba.njit(cache=True, _nrt=False)
def rotation_vectors(qpos: np.ndarray, qadr: np.ndarray, out: np.ndarray) -> None:
    """φ = log(q) (N, 3) rad into ``out`` for the quaternions at ``qpos[qadr[i]:qadr[i] + 4]``."""
    for i in range(qadr.shape[0]):
        a = qadr[i]
        out[i, 0], out[i, 1], out[i, 2] = _log(qpos[a], qpos[a + 1], qpos[a + 2], qpos[a + 3])


@numba.njit(cache=True, _nrt=False)
def _jl_inv(px: float, py: float, pz: float, fx: float, fy: float, fz: float) -> tuple:
    t2 = px * px + py * py + pz * pz
    if t2 < 1e-6:                    # c(θ) = 1/12 + θ²/720 + O(θ⁴)
        c = 1.0 / 12.0 + t2 / 720.0
    else:
        t = math.sqrt(t2)
        c = 1.0 / t2 - (1.0 + math.cos(t)) / (2.0 * t * math.sin(t))
    ax, ay, az = py * fz - pz * fy, pz * fx - px * fz, px * fy - py * fx     # φ × f
    bx, by, bz = py * az - pz * ay, pz * ax - px * az, px * ay - py * ax     # φ × (φ × f)
    return fx - 0.5 * ax + c * bx, fy - 0.5 * ay + c * by, fz - 0.5 * az + c * bz


@numba.njit(cache=True, _nrt=False)
def ball_torques(phi: np.ndarray, moment: np.ndarray, dk: np.ndarray, vadr: np.ndarray, qfrc: np.ndarray) -> None:
    """qfrc[vadr[i]:vadr[i] + 3] = J_l⁻¹(φ_i)·(m_x, m_y, −dk_i·φ_z): torsion and bending moments (N, 2) N·m.

    ``dk`` (N,) N·m/rad: k_t − k_b of each element (its own length le_i).
    """
    for i in range(vadr.shape[0]):
        px, py, pz = phi[i, 0], phi[i, 1], phi[i, 2]
        tx, ty, tz = _jl_inv(px, py, pz, moment[i, 0], moment[i, 1], -dk[i] * pz)
        a = vadr[i]
        qfrc[a], qfrc[a + 1], qfrc[a + 2] = tx, ty, tz


@numba.njit(cache=True, _nrt=False)
def torsion_torques(qpos: np.ndarray, qadr: np.ndarray, dk: np.ndarray, vadr: np.ndarray, qfrc: np.ndarray) -> None:
    """Fused :func:`rotation_vectors` + :func:`ball_torques` without bending moments (linear law); dk (N,)."""
    for i in range(qadr.shape[0]):
        a = qadr[i]
        px, py, pz = _log(qpos[a], qpos[a + 1], qpos[a + 2], qpos[a + 3])
        tx, ty, tz = _jl_inv(px, py, pz, 0.0, 0.0, -dk[i] * pz)
        b = vadr[i]
        qfrc[b], qfrc[b + 1], qfrc[b + 2] = tx, ty, tz


def elastic_energy(phi: np.ndarray, k_bending: float, k_torsion: float) -> float:
    """V = Σ ½ φᵀ diag(k_b, k_b, k_t) φ, J, of rotation vectors φ (N, 3) rad."""
    phi = np.asarray(phi, dtype=float)
    return float(0.5 * (k_bending * np.sum(phi[:, :2] ** 2) + k_torsion * np.sum(phi[:, 2] ** 2)))
