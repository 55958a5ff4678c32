"""Compiled one-pose model terms (numba, cached on disk): K, D, M and ∂M, Q_f, J_ep, q̈.

Every kernel reads the model from one packed float64 vector ``par``
(:meth:`estimators.parameters.ModelRecord.packed`; slot layout below) and evaluates the
same sums as the vectorised :class:`~estimators.analytic_model.AnalyticModel` methods,
which are the reference they are tested against (tests/test_fast_paths.py). The
closed-form/Taylor evaluation of the σ-integrals (:mod:`estimators._trigforms`) travels in
``par`` too, so a kernel has no data of its own.

numba caches compiled code per source file: after editing this module, the callers'
caches (estimators/__pycache__/*.nbi, *.nbc) are rebuilt only if their own file changed;
delete them when changing a kernel signature or the slot layout.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .kinematics import _S1_COEF

# ---- slot layout of the packed record ------------------------------------------------------
L0, PITCH, IP_L0, ESIS, KA, CHORD, NSEC = 0, 1, 2, 3, 4, 5, 6
MC, KROT, MOFF, W1, W0, Z1R, Z1I, Z2R, Z2I, MD, IPERP, IAX = 7, 8, 9, 10, 13, 14, 15, 16, 17, 18, 19, 20
MU, VS, WEIGHT1, NMOD, OFF_MOD, OFF_SEG, OFF_POINT = 21, 22, 23, 26, 27, 28, 29
HEADER = 30
#: bank layout at an offset: switch, n_basis, n_forms, order, p_min, m_max, plan_p, plan_t,
#: closed (n_basis × n_forms), series (order + 1) × n_forms, all row-major
BANK_HEADER = 6

_PH = (0.0, 2 * math.pi / 3, 4 * math.pi / 3)  # φ_j, as kinematics.CABLE_PHASES
_BETA_EFF = 1e-100


@njit(cache=True)
def bank(par, off, x, out):
    """Forms f_k(x) of a packed :class:`~estimators._trigforms.FormBank` into out (n_forms,):
    Σ closed-form basis x^p t(m x) for |x| ≥ switch, else Σ_k t_k x^k."""
    switch, nb, nf, order = par[off], int(par[off + 1]), int(par[off + 2]), int(par[off + 3])
    pmin, mmax = int(par[off + 4]), int(par[off + 5])
    plan = off + BANK_HEADER
    closed = plan + 2 * nb
    series = closed + nb * nf
    for j in range(nf):
        out[j] = 0.0
    if abs(x) >= switch:
        trig = np.empty(2 * mmax + 1)
        trig[0] = 1.0
        for m in range(1, mmax + 1):
            trig[2 * m - 1], trig[2 * m] = math.cos(m * x), math.sin(m * x)
        pw = np.empty(1 - pmin)  # x^p for p = pmin..0
        pw[-pmin] = 1.0
        ix = 1.0 / x
        for k in range(-pmin - 1, -1, -1):
            pw[k] = pw[k + 1] * ix
        for k in range(nb):
            v = pw[int(par[plan + k])] * trig[int(par[plan + nb + k])]
            for j in range(nf):
                out[j] += v * par[closed + k * nf + j]
        return
    xk = 1.0
    for k in range(order + 1):
        for j in range(nf):
            out[j] += par[series + k * nf + j] * xk
        xk *= x


@njit(cache=True)
def _sinc(x):
    return math.sin(x) / x if x != 0.0 else 1.0


@njit(cache=True)
def _s1(x):
    """(x − sin x)/x³; Σ_k (−1)^k x^{2k}/(2k+3)! (k ≤ 9) for |x| < 1, as kinematics._s1_s."""
    if abs(x) >= 1.0:
        return (x - math.sin(x)) / x ** 3
    x2, acc = x * x, 0.0
    for c in _S1_COEF:
        acc = acc * x2 + c
    return acc


@njit(cache=True)
def coefficients(par, b, lc, out):
    """out (9,) = (a, p, e, h) of D_j = (a cα_j + p, e sα_j, h) and (a_β, p_β, e_β, h_β, p_L)
    (:mod:`estimators._routing`; chord: eq 5 factors of x = β/(2n), arc: a = d, e = −dβ, h = −1)."""
    d = par[PITCH]
    if par[CHORD] == 0.0:
        s, s1, s2, c, c1, sn = 1.0, 0.0, 0.0, 1.0, 0.0, b
    else:
        hh = 0.5 / par[NSEC]
        x = b * hh
        sx, ch = math.sin(x), math.cos(x)
        s = sx / x if x != 0.0 else 1.0
        sh = _sinc(0.5 * x)
        s1x = _s1(x)
        ds, dds = x * s1x - 0.5 * x * sh * sh, -s - 2 * s1x + sh * sh
        s1, s2, c, c1, sn = ds * hh, dds * hh * hh, ch, -sx * hh, sx / hh
    out[0], out[1], out[2], out[3] = d * c, -s1 * lc, -d * sn, -s
    out[4], out[5], out[6], out[7], out[8] = d * c1, -s2 * lc, -d * c, -s1, -s1


@njit(cache=True)
def actuation(par, b, g, lc, dmat):
    """D (3, 3) into dmat, D[i, j] = ∂ΔL_j/∂q_i (eq 13 with discrepancy 3, or eq 5)."""
    co = np.empty(9)
    coefficients(par, b, lc, co)
    for j in range(3):
        dmat[0, j] = co[0] * math.cos(g - _PH[j]) + co[1]
        dmat[1, j] = co[2] * math.sin(g - _PH[j])
        dmat[2, j] = co[3]


@njit(cache=True)
def modulus(par, a):
    """E(|β|) of the piecewise-linear law: c0_k + c1_k |β| on breaks[k] ≤ |β| < breaks[k+1]."""
    n, off = int(par[NMOD]), int(par[OFF_MOD])
    k = n - 1
    while par[off + k] > a:
        k -= 1
    return par[off + n + k] + par[off + 2 * n + k] * a


@njit(cache=True)
def stiffness(par, b, g, lc, out):
    """K = ∇V (eq 15 corrected): K_β = I_p E(β) β/L0 + Σ Es I_s [β/L_j + d β² cos α_j/(2L_j²)],
    K_γ = −Σ Es I_s d β³ sin α_j/(2L_j²), K_L = −Σ Es I_s β²/(2L_j²) + E A_p (Lc − L0)/L0,
    L_j = Lc − d β cos α_j (eq 4)."""
    d, esis = par[PITCH], par[ESIS]
    kb, kg, kl = par[IP_L0] * modulus(par, abs(b)) * b, 0.0, 0.0
    for j in range(3):
        ca, sa = math.cos(g - _PH[j]), math.sin(g - _PH[j])
        lj = lc - d * b * ca
        t = esis * b * b / (2 * lj * lj)
        kb += esis * b / lj + t * d * ca
        kg -= t * d * b * sa
        kl -= t
    out[0], out[1], out[2] = kb, kg, kl + par[KA] * (lc - par[L0])


@njit(cache=True)
def body(par, b, lc, e):
    """γ-independent entries (bb, gg, LL, bg, bL, gL) of M into e[0], their ∂β into e[1] and
    ∂Lc into e[2] (:class:`~estimators._inertia.InertiaModel.body`: eq 16, 20, discs)."""
    v = np.empty(9)  # A, dA, C0, dC0, ddC0, G, dG, H, dH
    bank(par, int(par[OFF_SEG]), b, v)
    mc, k, mo = par[MC], par[KROT], par[MOFF]
    lc2, kh = lc * lc, 1.5 * mo + k
    e[:3] = 0.0
    e[0, 0], e[0, 1], e[0, 2], e[0, 4] = mc * lc2 * v[0] + k / 3 + mo / 2, mc * lc2 * v[5] + kh * v[7], \
        mc * v[2], 0.5 * mc * lc * v[3]
    e[1, 0], e[1, 1], e[1, 2], e[1, 4] = mc * lc2 * v[1], mc * lc2 * v[6] + kh * v[8], mc * v[3], \
        0.5 * mc * lc * v[4]
    e[2, 0], e[2, 1], e[2, 4] = 2 * mc * lc * v[0], 2 * mc * lc * v[5], 0.5 * mc * v[3]
    md = par[MD]
    if md > 0:
        _discs(par, b, lc, e)


@njit(cache=True)
def _discs(par, b, lc, e):
    """Thin discs at σ_i = i/n: ½ m_d |ṙ(σ_i)|² + ½ ωᵀ I_d ω, added to e (as body)."""
    n, md, ip = int(par[NSEC]), par[MD], par[IPERP]
    dia = par[IAX] - ip
    f = np.empty(6)  # F1, F2, dF1, dF2, ddF1, ddF2
    jj = jg = gg1 = q1 = rot = s2 = d_jj = d_jg = d_q1 = d_rot = 0.0
    for i in range(1, n + 1):
        s = i / n
        x = b * s
        bank(par, int(par[OFF_POINT]), x, f)
        g1, g2, g1b, g2b = s * f[0], s * f[1], s * s * f[2], s * s * f[3]
        g1bb, g2bb = s ** 3 * f[4], s ** 3 * f[5]
        v, dv = x * f[0], s * x * f[1]  # v = 1 − cos σβ, ∂v/∂β = σ sin σβ
        jj += g1b * g1b + g2b * g2b
        jg += g1 * g1b + g2 * g2b
        gg1 += g1 * g1 + g2 * g2
        q1 += g1 * g1
        rot += 2 * ip * v + dia * v * v
        s2 += s * s
        d_jj += 2 * (g1b * g1bb + g2b * g2bb)
        d_jg += g1b * g1b + g2b * g2b + g1 * g1bb + g2 * g2bb
        d_q1 += 2 * g1 * g1b
        d_rot += 2 * ip * dv + 2 * dia * v * dv
    lc2 = lc * lc
    e[0, 0] += md * lc2 * jj + ip * s2
    e[0, 1] += md * lc2 * q1 + rot
    e[0, 2] += md * gg1
    e[0, 4] += md * lc * jg
    e[1, 0] += md * lc2 * d_jj
    e[1, 1] += md * lc2 * d_q1 + d_rot
    e[1, 2] += 2 * md * jg
    e[1, 4] += md * lc * d_jg
    e[2, 0] += 2 * md * lc * jj
    e[2, 1] += 2 * md * lc * q1
    e[2, 4] += md * jg


@njit(cache=True)
def drive(par, b, g, lc, e):
    """Σ_j w_j D_j D_jᵀ (eq 21 + hanging weights) entries into e[0], ∂β e[1], ∂γ e[2], ∂Lc e[3]."""
    c1, s1 = math.cos(g), math.sin(g)
    c2, s2 = (c1 - s1) * (c1 + s1), 2 * s1 * c1
    w0 = par[W0]
    wc, ws = c1 * par[Z1R] - s1 * par[Z1I], s1 * par[Z1R] + c1 * par[Z1I]
    w2c, w2s = c2 * par[Z2R] - s2 * par[Z2I], s2 * par[Z2R] + c2 * par[Z2I]
    wcc, wss, wcs = 0.5 * (w0 + w2c), 0.5 * (w0 - w2c), 0.5 * w2s
    co = np.empty(9)
    coefficients(par, b, lc, co)
    a, p, ee, h, ab, pb, eb, hb, pl = co[0], co[1], co[2], co[3], co[4], co[5], co[6], co[7], co[8]
    e[0, 0], e[0, 1], e[0, 2] = a * a * wcc + 2 * a * p * wc + p * p * w0, ee * ee * wss, h * h * w0
    e[0, 3], e[0, 4], e[0, 5] = a * ee * wcs + p * ee * ws, a * h * wc + p * h * w0, ee * h * ws
    e[1, 0] = 2 * a * ab * wcc + 2 * (ab * p + a * pb) * wc + 2 * p * pb * w0
    e[1, 1], e[1, 2] = 2 * ee * eb * wss, 2 * h * hb * w0
    e[1, 3] = (ab * ee + a * eb) * wcs + (pb * ee + p * eb) * ws
    e[1, 4], e[1, 5] = (ab * h + a * hb) * wc + (pb * h + p * hb) * w0, (eb * h + ee * hb) * ws
    e[2, 0], e[2, 1], e[2, 2] = -2 * a * a * wcs - 2 * a * p * ws, 2 * ee * ee * wcs, 0.0
    e[2, 3], e[2, 4], e[2, 5] = a * ee * (wcc - wss) + p * ee * wc, -a * h * ws, ee * h * wc
    e[3, 0], e[3, 1], e[3, 2] = 2 * a * pl * wc + 2 * p * pl * w0, 0.0, 0.0
    e[3, 3], e[3, 4], e[3, 5] = pl * ee * ws, pl * h * w0, 0.0


@njit(cache=True)
def _quadratic(e, v):
    """½ vᵀ E v for symmetric entries e = (bb, gg, LL, bg, bL, gL)."""
    return 0.5 * (e[0] * v[0] * v[0] + e[1] * v[1] * v[1] + e[2] * v[2] * v[2]) + e[3] * v[0] * v[1] \
        + e[4] * v[0] * v[2] + e[5] * v[1] * v[2]


@njit(cache=True)
def momentum_and_rate(par, q, qd, p, rate):
    """p = M q̇ (eq 34) and Cᵀq̇ = ½ q̇ᵀ (∂M/∂q_k) q̇ (discrepancy 5), 3 entries each."""
    eb = np.empty((3, 6))
    ed = np.empty((4, 6))
    body(par, q[0], q[2], eb)
    drive(par, q[0], q[1], q[2], ed)
    m = eb[0] + ed[0]
    p[0] = m[0] * qd[0] + m[3] * qd[1] + m[4] * qd[2]
    p[1] = m[3] * qd[0] + m[1] * qd[1] + m[5] * qd[2]
    p[2] = m[4] * qd[0] + m[5] * qd[1] + m[2] * qd[2]
    rate[0] = _quadratic(eb[1] + ed[1], qd)
    rate[1] = _quadratic(ed[2], qd)
    rate[2] = _quadratic(eb[2] + ed[3], qd)


@njit(cache=True)
def friction(par, b, qd, f_tot, dmat, out):
    """Q_f = Σ_j F_tot,j (e^{μη} − 1) tanh(ΔL̇_j / v_s) D_j, η = |β| (1 − 1/(2n)), ΔL̇_j = D_jᵀ q̇."""
    scale = math.expm1(par[MU] * (abs(b) * (1 - 0.5 / par[NSEC])))
    out[:] = 0.0
    for j in range(3):
        w = f_tot[j] * scale * math.tanh((dmat[0, j] * qd[0] + dmat[1, j] * qd[1] + dmat[2, j] * qd[2])
                                         / par[VS])
        for i in range(3):
            out[i] += dmat[i, j] * w


@njit(cache=True)
def jacobian(b, g, lc, jac):
    """J_ep (6, 3) of eq 2–3 into jac (as kinematics._jacobian_scalar)."""
    cg, sg = math.cos(g), math.sin(g)
    sh = _sinc(0.5 * b)
    f1 = 0.5 * b * sh * sh
    df1 = _sinc(b) - 0.5 * sh * sh
    df2 = b * _s1(b) - f1
    sb, vb = math.sin(b), 2 * math.sin(0.5 * b) ** 2
    jac[0, 0], jac[0, 1], jac[0, 2] = lc * df1 * cg, -lc * f1 * sg, f1 * cg
    jac[1, 0], jac[1, 1], jac[1, 2] = lc * df1 * sg, lc * f1 * cg, f1 * sg
    jac[2, 0], jac[2, 1], jac[2, 2] = lc * df2, 0.0, _sinc(b)
    jac[3, 0], jac[3, 1], jac[3, 2] = -sg, -sb * cg, 0.0
    jac[4, 0], jac[4, 1], jac[4, 2] = cg, -sb * sg, 0.0
    jac[5, 0], jac[5, 1], jac[5, 2] = 0.0, vb, 0.0
