"""Constant-curvature kinematics of one segment, q = [beta, gamma, Lc] (paper eq 1–7).

Base frame: origin at the base-disc centre, z along the undeformed backbone. The backbone
is a circular arc of length Lc bent by beta (rad) in the plane at angle gamma (rad) from x;
cable j sits at angle phi_j = 2π(j−1)/3 from x at pitch radius d. Disc frames carry no
torsion: R(σ) = Rz(γ) Ry(σβ) Rz(−γ).

Every function takes one q (3,) or a batch (..., 3) and broadcasts. beta = 0 is an ordinary
pose: the shape functions f1 = (1−cos x)/x, f2 = sin x/x and their derivatives are
evaluated in forms that are exact (to rounding) and smooth through x = 0. beta < 0 is
allowed and equals (−beta, gamma + π); the inverses return beta ≥ 0.
"""

from __future__ import annotations

import math

import numpy as np

from models.validation import number

__all__ = [
    "CABLE_PHASES", "cable_angles", "tip_position", "tip_rotation", "jacobian",
    "backbone_points", "backbone_rotations", "cable_lengths", "actuation_displacements",
    "actuation_matrix", "chord_factors", "q_from_tip_position", "q_from_tip_pose", "as_q",
]

#: phi_j = 2π(j−1)/3, angular position of cable j in the base frame, rad.
CABLE_PHASES = np.array([0.0, 2 * math.pi / 3, 4 * math.pi / 3])
_SERIES_X = 1.0  # |x| below which (x − sin x)/x³ uses its Taylor series
# (x − sin x)/x³ = Σ_k (−1)^k x^{2k}/(2k+3)!, k = 9..0 (Horner order); last term x^18/21! ~ 2e-20
_S1_COEF = tuple((-1) ** k / math.factorial(2 * k + 3) for k in range(9, -1, -1))


# ---- stable shape functions (x = beta * sigma) ------------------------------------------
def _sinc(x):
    """sin x / x, exact at 0."""
    return np.sinc(np.asarray(x) / np.pi)


def _f1(x):
    """(1 − cos x)/x = (x/2) sinc²(x/2)."""
    return 0.5 * x * _sinc(0.5 * x) ** 2


def _df1(x):
    """d/dx (1 − cos x)/x = sinc x − ½ sinc²(x/2)."""
    return _sinc(x) - 0.5 * _sinc(0.5 * x) ** 2


def _s1(x):
    """(x − sin x)/x³; series Σ (−1)^k x^{2k}/(2k+3)! for |x| < 1."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < _SERIES_X
    xs = np.where(small, x, 0.0)
    x2 = xs * xs
    series = np.zeros_like(x2)
    for c in _S1_COEF:
        series = series * x2 + c
    xl = np.where(small, 1.0, x)
    return np.where(small, series, (xl - np.sin(xl)) / xl**3)


def _df2(x):
    """d/dx sin x / x = (x cos x − sin x)/x² = x·s1(x) − f1(x)."""
    return x * _s1(x) - _f1(x)


# scalar (math) versions for the single-q fast paths
def _sinc_s(x: float) -> float:
    return math.sin(x) / x if x != 0.0 else 1.0


def _s1_s(x: float) -> float:
    if abs(x) >= _SERIES_X:
        return (x - math.sin(x)) / x**3
    x2, acc = x * x, 0.0
    for c in _S1_COEF:
        acc = acc * x2 + c
    return acc


# ---- input handling ---------------------------------------------------------------------
def as_q(q, name: str = "q") -> np.ndarray:
    """q as a float array (..., 3), finite, Lc > 0; else ValueError naming ``name``."""
    q = np.asarray(q, dtype=float)
    if q.shape == (3,):  # single-pose fast path (numpy reductions cost µs)
        b, g, lc = q.tolist()
        if not (math.isfinite(b) and math.isfinite(g) and math.isfinite(lc)):
            raise ValueError(f"{name} = {q} contains NaN or inf; allowed: finite [beta rad, gamma rad, Lc m]")
        if lc <= 0.0:
            raise ValueError(f"{name}: Lc = {lc!r} m is out of range: must be > 0")
        return q
    if q.ndim == 0 or q.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (3,) or (..., 3) = [beta, gamma, Lc], got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"{name} = {q} contains NaN or inf; allowed: finite [beta rad, gamma rad, Lc m]")
    if np.any(q[..., 2] <= 0.0):
        raise ValueError(f"{name}: Lc = {q[..., 2].min()!r} m is out of range: must be > 0")
    return q


def cable_angles(gamma):
    """alpha_j = gamma − 2π(j−1)/3, (..., 3) rad (eq 7)."""
    return np.asarray(gamma, dtype=float)[..., None] - CABLE_PHASES


# ---- forward kinematics -----------------------------------------------------------------
def tip_position(q) -> np.ndarray:
    """Eq 1: end-disc centre P = Lc [f1(β) cγ, f1(β) sγ, f2(β)], (..., 3) m, base frame."""
    q = as_q(q)
    b, g, lc = q[..., 0], q[..., 1], q[..., 2]
    rho = lc * _f1(b)
    return np.stack([rho * np.cos(g), rho * np.sin(g), lc * _sinc(b)], axis=-1)


def _rotation(b, g):
    """Rz(γ) Ry(β) Rz(−γ) = cβ I + sβ [n]× + (1−cβ) n nᵀ, n = (−sγ, cγ, 0); (..., 3, 3)."""
    cb, sb, vb = np.cos(b), np.sin(b), 2 * np.sin(0.5 * b) ** 2  # vb = 1 − cos β, no cancellation
    cg, sg = np.cos(g), np.sin(g)
    r = np.empty(np.shape(b) + (3, 3))
    r[..., 0, 0] = cb + vb * sg * sg
    r[..., 0, 1] = -vb * sg * cg
    r[..., 0, 2] = sb * cg
    r[..., 1, 0] = -vb * sg * cg
    r[..., 1, 1] = cb + vb * cg * cg
    r[..., 1, 2] = sb * sg
    r[..., 2, 0] = -sb * cg
    r[..., 2, 1] = -sb * sg
    r[..., 2, 2] = cb
    return r


def tip_rotation(q) -> np.ndarray:
    """End-disc orientation Rz(γ) Ry(β) Rz(−γ), (..., 3, 3); columns = disc axes in base frame."""
    q = as_q(q)
    return _rotation(q[..., 0], q[..., 1])


def _jacobian_scalar(b: float, g: float, lc: float) -> np.ndarray:
    cg, sg = math.cos(g), math.sin(g)
    sh = _sinc_s(0.5 * b)
    f1 = 0.5 * b * sh * sh
    df1 = _sinc_s(b) - 0.5 * sh * sh
    df2 = b * _s1_s(b) - f1
    sb, vb = math.sin(b), 2 * math.sin(0.5 * b) ** 2
    return np.array([
        lc * df1 * cg, -lc * f1 * sg, f1 * cg,
        lc * df1 * sg, lc * f1 * cg, f1 * sg,
        lc * df2, 0.0, _sinc_s(b),
        -sg, -sb * cg, 0.0,
        cg, -sb * sg, 0.0,
        0.0, vb, 0.0,
    ]).reshape(6, 3)


def jacobian(q) -> np.ndarray:
    """Eq 2–3: J_ep (..., 6, 3) with [Ṗ; ω] = J_ep q̇, ω the end-disc angular velocity (base frame).

    Rows 0–2: ∂P/∂q (m/rad, m/rad, 1). Rows 3–5 from ω = β̇ n + γ̇ (e_z − R e_z):
    ω_β = (−sγ, cγ, 0), ω_γ = (−sβcγ, −sβsγ, 1 − cβ), ω_Lc = 0.
    """
    q = as_q(q)
    if q.ndim == 1:
        return _jacobian_scalar(*q.tolist())
    b, g, lc = q[..., 0], q[..., 1], q[..., 2]
    cg, sg = np.cos(g), np.sin(g)
    # _f1, _df1, _df2, _sinc of b written out, each sinc evaluated once
    f2, sh2 = _sinc(b), _sinc(0.5 * b) ** 2
    f1 = 0.5 * b * sh2
    df1, df2 = f2 - 0.5 * sh2, b * _s1(b) - f1
    j = np.zeros(q.shape[:-1] + (6, 3))
    j[..., 0, 0], j[..., 0, 1], j[..., 0, 2] = lc * df1 * cg, -lc * f1 * sg, f1 * cg
    j[..., 1, 0], j[..., 1, 1], j[..., 1, 2] = lc * df1 * sg, lc * f1 * cg, f1 * sg
    j[..., 2, 0], j[..., 2, 2] = lc * df2, f2
    sb = np.sin(b)
    j[..., 3, 0], j[..., 3, 1] = -sg, -sb * cg
    j[..., 4, 0], j[..., 4, 1] = cg, -sb * sg
    j[..., 5, 1] = 2 * np.sin(0.5 * b) ** 2
    return j


def _arc_fractions(s) -> np.ndarray:
    s = np.asarray(s, dtype=float)
    if s.ndim != 1 or not np.all(np.isfinite(s)) or np.any((s < 0) | (s > 1)):
        raise ValueError(f"s must be a 1-D array of arc fractions in [0, 1], got {s!r}")
    return s


def backbone_points(q, s) -> np.ndarray:
    """Backbone centre-line points at arc fractions s ∈ [0, 1] (m,), → (..., m, 3) m.

    r(σ) = σ Lc [f1(σβ) cγ, f1(σβ) sγ, f2(σβ)] (eq 1 with β → σβ, Lc → σLc).
    """
    q = as_q(q)
    s = _arc_fractions(s)
    b, g, lc = (q[..., i, None] for i in range(3))
    x = s * b
    rho = s * lc * _f1(x)
    return np.stack([rho * np.cos(g), rho * np.sin(g), s * lc * _sinc(x)], axis=-1)


def backbone_rotations(q, s) -> np.ndarray:
    """Disc-frame orientations R(σ) = Rz(γ) Ry(σβ) Rz(−γ) at arc fractions s, (..., m, 3, 3)."""
    q = as_q(q)
    s = _arc_fractions(s)
    return _rotation(s * q[..., 0, None], np.broadcast_to(q[..., 1, None], q.shape[:-1] + s.shape))


# ---- cables (eq 4, 5, 7, and D = ∂ΔL/∂q) ----------------------------------------------------
def _check_length(name: str, value: float) -> float:
    """A length in m: finite and > 0."""
    return number(name, value, 0.0, math.inf, lo_open=True)


def _check_sections(n_sections):
    if n_sections is None:
        return None
    if isinstance(n_sections, bool) or not isinstance(n_sections, (int, np.integer)) or n_sections < 1:
        raise ValueError(f"n_sections = {n_sections!r} is out of range: must be None (arc, eq 4) "
                         "or an integer >= 1 (chords, eq 5)")
    return int(n_sections)


def chord_factors(beta, n_sections: int):
    """Shape factors of eq 5 at x = β/(2n), each (...,) like beta (rad):

    S = sinc x (L_chord = S·L_arc), S1 = dS/dβ, S2 = d²S/dβ², c = cos x (= d(βS)/dβ),
    c1 = dc/dβ, sn = βS = 2n sin x. Exact to rounding and smooth through β = 0 (S1 ~ −β/(12n²)).
    Float beta → Python floats.
    """
    h = 0.5 / n_sections
    if isinstance(beta, float):
        x = beta * h
        sx, ch = math.sin(x), math.cos(x)
        s = sx / x if x != 0.0 else 1.0
        sh = _sinc_s(0.5 * x)
        s1x = _s1_s(x)
        ds, dds = x * s1x - 0.5 * x * sh * sh, -s - 2 * s1x + sh * sh
    else:
        x = np.asarray(beta, dtype=float) * h
        sx, ch, s = np.sin(x), np.cos(x), _sinc(x)
        sh2, s1x = _sinc(0.5 * x) ** 2, _s1(x)
        ds, dds = x * s1x - 0.5 * x * sh2, -s - 2 * s1x + sh2  # sinc′ = x s1 − f1, sinc″ = −sinc − 2sinc′/x
    return s, ds * h, dds * h * h, ch, -sx * h, sx / h


def cable_lengths(q, pitch_radius: float, *, n_sections: int | None = None) -> np.ndarray:
    """Cable length inside the segment, (..., 3) m.

    n_sections None — eq 4, the offset arc: L_j = Lc − d β cos α_j.
    n_sections = n — eq 5 for any α_j, straight segments between n + 1 equally spaced discs:
    each hole circles the centre of curvature at radius R − d cos α_j (R = Lc/β), so
    L_j = 2n (R − d cos α_j) sin(β/2n) = sinc(β/2n)·(Lc − d β cos α_j).
    """
    q = as_q(q)
    d = _check_length("pitch_radius", pitch_radius)
    n = _check_sections(n_sections)
    arc = q[..., 2, None] - d * q[..., 0, None] * np.cos(cable_angles(q[..., 1]))
    return arc if n is None else chord_factors(q[..., 0], n)[0][..., None] * arc


def actuation_displacements(q, length: float, pitch_radius: float, *,
                            n_sections: int | None = None) -> np.ndarray:
    """ΔL_j = L0 − L_j, (..., 3) m; > 0 means cable j is pulled out at the base.

    n_sections None: eq 7, ΔL_j = L0 − Lc + d β cos α_j. n: chords (eq 5), see :func:`cable_lengths`.
    """
    l0 = _check_length("length", length)
    return l0 - cable_lengths(q, pitch_radius, n_sections=n_sections)


def actuation_matrix(q, pitch_radius: float, *, n_sections: int | None = None) -> np.ndarray:
    """D (..., 3, 3), D[i, j] = ∂ΔL_j/∂q_i.

    Arc (eq 7): rows [d cos α_j; −d β sin α_j; −1]. Eq 13 prints +dβ sin α_j in row 2,
    a sign misprint: row 2 is ∂ΔL_j/∂γ of eq 7. Chords (eq 5), ΔL_j = L0 − S (Lc − dβ cos α_j):
    rows [d c cos α_j − S1 Lc; −d sn sin α_j; −S] with S, S1, c, sn of :func:`chord_factors`
    (d c = d (S + β S1): the lever grows by Lc β/(12 n² d) relative to d).
    """
    q = as_q(q)
    d = _check_length("pitch_radius", pitch_radius)
    n = _check_sections(n_sections)
    a = cable_angles(q[..., 1])
    b = q[..., 0, None]
    out = np.empty(q.shape[:-1] + (3, 3))
    if n is None:
        out[..., 0, :] = d * np.cos(a)
        out[..., 1, :] = -d * b * np.sin(a)
        out[..., 2, :] = -1.0
        return out
    s, s1, _, c, _, sn = (v[..., None] for v in chord_factors(q[..., 0], n))
    out[..., 0, :] = d * c * np.cos(a) - s1 * q[..., 2, None]
    out[..., 1, :] = -d * sn * np.sin(a)
    out[..., 2, :] = -s
    return out


# ---- inverse kinematics -----------------------------------------------------------------
def _vectors(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim < len(shape) or arr.shape[arr.ndim - len(shape):] != shape:
        raise ValueError(f"{name} must have shape {shape} or (...,) + {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf: {arr}")
    return arr


def _finish(beta, gamma, norm_p, gamma_hint, beta_tol):
    if gamma_hint is not None:
        hint = np.asarray(gamma_hint, dtype=float)
        if not np.all(np.isfinite(hint)):
            raise ValueError(f"gamma_hint = {gamma_hint!r} must be finite (rad)")
        gamma = np.where(beta <= beta_tol, hint, gamma)
    if np.any(norm_p <= 0.0):
        raise ValueError("tip position is the base origin: no constant-curvature pose has |P| = 0")
    lc = norm_p / _sinc(0.5 * beta)  # |P| = Lc sin(β/2)/(β/2), the chord
    return np.stack(np.broadcast_arrays(beta, gamma, lc), axis=-1)


def q_from_tip_position(p, *, gamma_hint=None, beta_tol: float = 0.0) -> np.ndarray:
    """q (..., 3) from the end-disc centre p (..., 3) m only (the paper's mocap approach).

    γ = atan2(p_y, p_x); β = 2 atan2(ρ, p_z), ρ = hypot(p_x, p_y) (ρ/p_z = tan(β/2));
    Lc = |p| / sinc(β/2). Returns β ∈ [0, 2π), γ ∈ (−π, π]. At β ≤ ``beta_tol`` γ is
    undefined and set to ``gamma_hint`` when given, else it is atan2(p_y, p_x) (0 for a
    straight robot).
    """
    p = _vectors("tip position p", p, (3,))
    rho = np.hypot(p[..., 0], p[..., 1])
    beta = 2 * np.arctan2(rho, p[..., 2])
    gamma = np.arctan2(p[..., 1], p[..., 0])
    return _finish(beta, gamma, np.linalg.norm(p, axis=-1), gamma_hint, beta_tol)


def q_from_tip_pose(p, rotation, *, gamma_hint=None, beta_tol: float = 0.0) -> np.ndarray:
    """q (..., 3) from the end-disc orientation (β, γ) and position (Lc).

    With z = R[:, 2] (disc axis): β = atan2(hypot(z1, z2), z3) ∈ [0, π], γ = atan2(z2, z1),
    Lc = |p| / sinc(β/2). Only the disc axis is used (torsion is not modelled). β ≤
    ``beta_tol``: γ = ``gamma_hint`` if given, else atan2(z2, z1) (0 when z = e_z).
    """
    p = _vectors("tip position p", p, (3,))
    r = _vectors("tip rotation", rotation, (3, 3))
    z = r[..., :, 2]
    beta = np.arctan2(np.hypot(z[..., 0], z[..., 1]), z[..., 2])
    gamma = np.arctan2(z[..., 1], z[..., 0])
    return _finish(beta, gamma, np.linalg.norm(p, axis=-1), gamma_hint, beta_tol)
