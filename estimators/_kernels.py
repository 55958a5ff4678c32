"""Compiled one-pose model terms (numba, cached on disk): K, D, M and ∂M, Q_f, J_ep, q̈.

Every kernel reads the model from one packed float64 vector ``par``
(:attr:`estimators.parameters.ModelRecord.packed`; slot layout below) and evaluates the
same sums as the vectorised :class:`~estimators.analytic_model.AnalyticModel` methods,
which are the reference they are tested against (tests/test_fast_paths.py). The
closed-form/Taylor evaluation of the σ-integrals (:mod:`estimators._trigforms`) travels in
``par`` too, so a kernel has no data of its own. Small results are returned as tuples
(no allocation); the form banks and eq 31's KKT system use a caller's workspace ``ws``
(float64, ≥ WS_SIZE), allocated once per update or per batch.

numba keys each cached function on its own source file only; ``estimators/__init__.py``
clears the package's numba cache when any kernel source changed (:mod:`models.jit_cache`),
so editing a kernel here recompiles its callers in the other files too. The observer-level
terms (M q̇ with Cᵀq̇, Q_f) are ``inline="always"``: numba pastes them into the one
per-sample observer loop (:mod:`estimators._observer_kernels`). Inlining ``body`` /
``drive`` too saved another ~10 % of EFOGM's time per sample but raised the cold compile
of the estimators' first calls from 30 to 49 CPU s (they would be inlined into every
right-hand side of :mod:`estimators._dynamics` as well), so they stay calls. The small
pieces ``segment_forms``, ``coefficients`` and ``stiffness`` are inlined (~12 % of an RK4
step of :mod:`estimators._dynamics`; the cold compile of the dynamics did not grow
measurably). The kernels that allocate nothing are compiled without numba's reference counting
(``_nrt=False``): every array argument (``par``, ``ws``) would otherwise cost an atomic
incref/decref pair per call. The Taylor chains of the σ-integral forms run side by side as
vector instructions (:func:`estimators._lanes.horner_lanes`, lane by lane the scalar
operations). Work skipped where its result is known exactly: the friction's tanh for a zero
tension (the term is a signed zero either way), the rows of J_epᵀ Fe for zero wrench
components (a ±0 term leaves the sum as it is), cos/sin of γ − φ_j when that float repeats
(:func:`cable_trig_memo`, for the RK4 loop).
"""

from __future__ import annotations

import math

from numba import njit

from ._lanes import horner_lanes
from ._tip_kernels import _s1, _sinc, jacobian, jacobian_cs, wrench_force  # noqa: F401 (re-exported)

# ---- slot layout of the packed record ------------------------------------------------------
L0, PITCH, IP_L0, ESIS, KA, CHORD, NSEC = 0, 1, 2, 3, 4, 5, 6
MC, KROT, MOFF, W1, W0, Z1R, Z1I, Z2R, Z2I, MD, IPERP, IAX = 7, 8, 9, 10, 13, 14, 15, 16, 17, 18, 19, 20
MU, VS, WEIGHT1, NMOD, OFF_MOD, OFF_SEG, OFF_POINT = 21, 22, 23, 26, 27, 28, 29
DAMP = 30  # c_β, N·m·s/rad: bending damping of the model's dynamics (0: none; not in the observers)
HEADER = 31
#: bank layout at an offset: switch, n_basis, n_forms, n_terms, p_min, m_max, plan_p (n_basis),
#: plan_t (n_basis), closed (n_basis × n_forms), odd (n_forms), series (n_terms × n_forms):
#: f_j = x^{odd_j} Σ_k series[k, j] x^{2k} below the switch
BANK_HEADER = 6
#: workspace: segment forms 0..8, point forms 9..14, KKT matrix 16..96, KKT right-hand side 97..105,
#: the memo of :func:`cable_trig_memo` 106..111
WS_SEG, WS_POINT, WS_KKT, WS_RHS, WS_TRIG, WS_SIZE = 0, 9, 16, 97, 106, 112

_PH = (0.0, 2 * math.pi / 3, 4 * math.pi / 3)  # φ_j, as kinematics.CABLE_PHASES


@njit(cache=True, error_model="numpy", _nrt=False)
def bank_closed(par, off, x, out, at):
    """Forms f_k(x) of a packed :class:`~estimators._trigforms.FormBank` by their closed
    forms, Σ basis x^p t(m x) (|x| ≥ switch), into out[at:at + n_forms]."""
    nb, nf, pmin = int(par[off + 1]), int(par[off + 2]), int(par[off + 4])
    plan = off + BANK_HEADER
    closed = plan + 2 * nb
    for j in range(nf):
        out[at + j] = 0.0
    ix = 1.0 / x
    for k in range(nb):
        pk, tk = int(par[plan + k]), int(par[plan + nb + k])
        v = 1.0
        for _ in range(-pmin - pk):  # x^p, p = pk + pmin ≤ 0
            v *= ix
        if tk > 0:
            m = (tk + 1) // 2
            v *= math.cos(m * x) if tk % 2 == 1 else math.sin(m * x)
        for j in range(nf):
            out[at + j] += v * par[closed + k * nf + j]


@njit(cache=True, error_model="numpy", _nrt=False)
def _series_start(par, off):
    nb, nf = int(par[off + 1]), int(par[off + 2])
    odd = off + BANK_HEADER + 2 * nb + nb * nf
    return odd, odd + nf, int(par[off + 3])


@njit(cache=True, error_model="numpy", inline="always")
def segment_forms(par, x, ws):
    """(A, dA, C0, dC0, ddC0, G, dG, H, dH)(x) of estimators._inertia: the Taylor series below
    the switch (Horner in x², nine chains side by side), the closed forms above it."""
    off = int(par[OFF_SEG])
    if abs(x) >= par[off]:
        bank_closed(par, off, x, ws, WS_SEG)
        return ws[0], ws[1], ws[2], ws[3], ws[4], ws[5], ws[6], ws[7], ws[8]
    odd, ser, nt = _series_start(par, off)
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = horner_lanes(par, ser, nt, x * x, 9)  # a_j ← a_j x² + c[k, j]
    return (a0 * x if par[odd] else a0, a1 * x if par[odd + 1] else a1, a2 * x if par[odd + 2] else a2,
            a3 * x if par[odd + 3] else a3, a4 * x if par[odd + 4] else a4, a5 * x if par[odd + 5] else a5,
            a6 * x if par[odd + 6] else a6, a7 * x if par[odd + 7] else a7, a8 * x if par[odd + 8] else a8)


@njit(cache=True, error_model="numpy", _nrt=False)
def point_forms(par, x, ws):
    """(F1, F2, dF1, dF2, ddF1, ddF2)(x) of estimators._inertia (as :func:`segment_forms`)."""
    off = int(par[OFF_POINT])
    if abs(x) >= par[off]:
        bank_closed(par, off, x, ws, WS_POINT)
        return ws[9], ws[10], ws[11], ws[12], ws[13], ws[14]
    odd, ser, nt = _series_start(par, off)
    a0, a1, a2, a3, a4, a5 = horner_lanes(par, ser, nt, x * x, 6)
    return (a0 * x if par[odd] else a0, a1 * x if par[odd + 1] else a1, a2 * x if par[odd + 2] else a2,
            a3 * x if par[odd + 3] else a3, a4 * x if par[odd + 4] else a4, a5 * x if par[odd + 5] else a5)


@njit(cache=True, error_model="numpy", _nrt=False)
def cable_trig(g):
    """(cos α_1..3, sin α_1..3, cos γ, sin γ), α_j = γ − φ_j (eq 7; α_1 = γ)."""
    cg, sg = math.cos(g), math.sin(g)
    a2, a3 = g - _PH[1], g - _PH[2]
    return cg, math.cos(a2), math.cos(a3), sg, math.sin(a2), math.sin(a3), cg, sg


@njit(cache=True, error_model="numpy", _nrt=False)
def cable_trig_memo(g, ws):
    """:func:`cable_trig` (the same numbers), cos and sin of α_2, α_3 reused from the previous call
    when α_j is the same float (γ near 0 changes below the rounding of γ − φ_j); memo: ws[WS_TRIG:
    WS_TRIG + 6] = (α_2, cos, sin, α_3, cos, sin), keys set to NaN by :func:`trig_memo_reset`."""
    cg, sg = math.cos(g), math.sin(g)
    a2, a3 = g - _PH[1], g - _PH[2]
    if a2 != ws[WS_TRIG]:  # NaN keys never match
        ws[WS_TRIG], ws[WS_TRIG + 1], ws[WS_TRIG + 2] = a2, math.cos(a2), math.sin(a2)
    if a3 != ws[WS_TRIG + 3]:
        ws[WS_TRIG + 3], ws[WS_TRIG + 4], ws[WS_TRIG + 5] = a3, math.cos(a3), math.sin(a3)
    return cg, ws[WS_TRIG + 1], ws[WS_TRIG + 4], sg, ws[WS_TRIG + 2], ws[WS_TRIG + 5], cg, sg


@njit(cache=True, error_model="numpy", _nrt=False)
def trig_memo_reset(ws):
    """Empty the memo of :func:`cable_trig_memo` in ws (its keys NaN)."""
    ws[WS_TRIG] = ws[WS_TRIG + 3] = math.nan


@njit(cache=True, error_model="numpy", inline="always")
def coefficients(par, b, lc):
    """(a, p, e, h) of D_j = (a cα_j + p, e sα_j, h) and (a_β, p_β, e_β, h_β, p_L)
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
    return d * c, -s1 * lc, -d * sn, -s, d * c1, -s2 * lc, -d * c, -s1, -s1


@njit(cache=True, error_model="numpy", _nrt=False)
def actuation(par, b, lc, trig):
    """D row-major (9-tuple), D[i, j] = ∂ΔL_j/∂q_i (eq 13 with discrepancy 3, or eq 5)."""
    a, p, e, h = coefficients(par, b, lc)[:4]
    return (a * trig[0] + p, a * trig[1] + p, a * trig[2] + p, e * trig[3], e * trig[4], e * trig[5], h, h, h)


@njit(cache=True, error_model="numpy", _nrt=False)
def modulus_piece(par, a):
    """k with breaks[k] ≤ |β| = a < breaks[k+1] of the piecewise-linear law."""
    k = int(par[NMOD]) - 1
    while par[int(par[OFF_MOD]) + k] > a:
        k -= 1
    return k


@njit(cache=True, error_model="numpy", _nrt=False)
def modulus(par, a):
    """E(|β|) of the piecewise-linear law: c0_k + c1_k |β| on breaks[k] ≤ |β| < breaks[k+1]."""
    n, off = int(par[NMOD]), int(par[OFF_MOD])
    k = modulus_piece(par, a)
    return par[off + n + k] + par[off + 2 * n + k] * a


@njit(cache=True, error_model="numpy", inline="always")
def stiffness(par, b, lc, trig):
    """K = ∇V (eq 15 corrected): K_β = I_p E(β) β/L0 + Σ Es I_s [β/L_j + d β² cos α_j/(2L_j²)],
    K_γ = −Σ Es I_s d β³ sin α_j/(2L_j²), K_L = −Σ Es I_s β²/(2L_j²) + E A_p (Lc − L0)/L0,
    L_j = Lc − d β cos α_j (eq 4)."""
    d, esis = par[PITCH], par[ESIS]
    kb, kg, kl = par[IP_L0] * modulus(par, abs(b)) * b, 0.0, 0.0
    for j in range(3):
        ca, sa = trig[j], trig[3 + j]
        lj = lc - d * b * ca
        t = esis * b * b / (2 * lj * lj)
        kb += esis * b / lj + t * d * ca
        kg -= t * d * b * sa
        kl -= t
    return kb, kg, kl + par[KA] * (lc - par[L0])


@njit(cache=True, error_model="numpy", _nrt=False)
def _add(x, y):
    return (x[0] + y[0], x[1] + y[1], x[2] + y[2], x[3] + y[3], x[4] + y[4], x[5] + y[5])


@njit(cache=True, error_model="numpy", _nrt=False)
def body(par, b, lc, ws):
    """γ-independent entries (bb, gg, LL, bg, bL, gL) of M, their ∂β and ∂Lc (three 6-tuples;
    :meth:`~estimators._inertia.InertiaModel.body`: eq 16, 20 and the discs)."""
    return body_inline(par, b, lc, ws)


@njit(cache=True, error_model="numpy", inline="always")
def body_inline(par, b, lc, ws):
    """:func:`body`, pasted into the caller (the RK4's right-hand side: ~2.5 % of its step)."""
    v = segment_forms(par, b, ws)  # A, dA, C0, dC0, ddC0, G, dG, H, dH
    mc, k, mo = par[MC], par[KROT], par[MOFF]
    lc2, kh = lc * lc, 1.5 * mo + k
    m = (mc * lc2 * v[0] + k / 3 + mo / 2, mc * lc2 * v[5] + kh * v[7], mc * v[2], 0.0, 0.5 * mc * lc * v[3], 0.0)
    db = (mc * lc2 * v[1], mc * lc2 * v[6] + kh * v[8], mc * v[3], 0.0, 0.5 * mc * lc * v[4], 0.0)
    dl = (2 * mc * lc * v[0], 2 * mc * lc * v[5], 0.0, 0.0, 0.5 * mc * v[3], 0.0)
    if par[MD] > 0:
        vm, vb, vl = _discs(par, b, lc, ws)
        m, db, dl = _add(m, vm), _add(db, vb), _add(dl, vl)
    return m, db, dl


@njit(cache=True, error_model="numpy", _nrt=False)
def _discs(par, b, lc, ws):
    """Thin discs at σ_i = i/n: ½ m_d |ṙ(σ_i)|² + ½ ωᵀ I_d ω; entries as :func:`body`."""
    n, md, ip = int(par[NSEC]), par[MD], par[IPERP]
    dia = par[IAX] - ip
    jj = jg = gg1 = q1 = rot = s2 = d_jj = d_jg = d_q1 = d_rot = 0.0
    for i in range(1, n + 1):
        s = i / n
        x = b * s
        f = point_forms(par, x, ws)  # F1, F2, dF1, dF2, ddF1, ddF2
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
    return ((md * lc2 * jj + ip * s2, md * lc2 * q1 + rot, md * gg1, 0.0, md * lc * jg, 0.0),
            (md * lc2 * d_jj, md * lc2 * d_q1 + d_rot, 2 * md * jg, 0.0, md * lc * d_jg, 0.0),
            (2 * md * lc * jj, 2 * md * lc * q1, 0.0, 0.0, md * jg, 0.0))


@njit(cache=True, error_model="numpy", _nrt=False)
def drive(par, b, trig, lc):
    """Σ_j w_j D_j D_jᵀ (eq 21 + hanging weights) entries and their ∂β, ∂γ, ∂Lc (four 6-tuples);
    trig: :func:`cable_trig` of γ."""
    w0, wc, ws, wcc, wss, wcs = _drive_weights(par, trig)
    a, p, e, h, ab, pb, eb, hb, pl = coefficients(par, b, lc)
    m = _drive_entries(w0, wc, ws, wcc, wss, wcs, a, p, e, h)
    db = (2 * a * ab * wcc + 2 * (ab * p + a * pb) * wc + 2 * p * pb * w0, 2 * e * eb * wss, 2 * h * hb * w0,
          (ab * e + a * eb) * wcs + (pb * e + p * eb) * ws, (ab * h + a * hb) * wc + (pb * h + p * hb) * w0,
          (eb * h + e * hb) * ws)
    dg = (-2 * a * a * wcs - 2 * a * p * ws, 2 * e * e * wcs, 0.0, a * e * (wcc - wss) + p * e * wc,
          -a * h * ws, e * h * wc)
    dl = (2 * a * pl * wc + 2 * p * pl * w0, 0.0, 0.0, pl * e * ws, pl * h * w0, 0.0)
    return m, db, dg, dl


@njit(cache=True, error_model="numpy", _nrt=False)
def drive_mass(par, trig, a, p, e, h):
    """The entries of :func:`drive`'s Σ_j w_j D_j D_jᵀ alone (6-tuple, the same numbers), from
    the :func:`coefficients` a, p, e, h at the pose; trig: :func:`cable_trig` of γ."""
    w0, wc, ws, wcc, wss, wcs = _drive_weights(par, trig)
    return _drive_entries(w0, wc, ws, wcc, wss, wcs, a, p, e, h)


@njit(cache=True, error_model="numpy", inline="always")
def _drive_weights(par, trig):
    """Σ_j w_j e^{i k θ_j} terms of the drive at γ (k = 0, 1, 2): w0, Re/Im of k = 1, and the
    cos², sin², cos·sin weights (wcc, wss, wcs)."""
    c1, s1 = trig[6], trig[7]
    c2, s2 = (c1 - s1) * (c1 + s1), 2 * s1 * c1
    w0 = par[W0]
    wc, ws = c1 * par[Z1R] - s1 * par[Z1I], s1 * par[Z1R] + c1 * par[Z1I]
    w2c, w2s = c2 * par[Z2R] - s2 * par[Z2I], s2 * par[Z2R] + c2 * par[Z2I]
    return w0, wc, ws, 0.5 * (w0 + w2c), 0.5 * (w0 - w2c), 0.5 * w2s


@njit(cache=True, error_model="numpy", inline="always")
def _drive_entries(w0, wc, ws, wcc, wss, wcs, a, p, e, h):
    """The six entries (bb, gg, LL, bg, bL, gL) of Σ_j w_j D_j D_jᵀ from the weights and a, p, e, h."""
    return (a * a * wcc + 2 * a * p * wc + p * p * w0, e * e * wss, h * h * w0,
            a * e * wcs + p * e * ws, a * h * wc + p * h * w0, e * h * ws)


@njit(cache=True, error_model="numpy", _nrt=False)
def _quadratic(e, v):
    """½ vᵀ E v for symmetric entries e = (bb, gg, LL, bg, bL, gL)."""
    return 0.5 * (e[0] * v[0] * v[0] + e[1] * v[1] * v[1] + e[2] * v[2] * v[2]) + e[3] * v[0] * v[1] \
        + e[4] * v[0] * v[2] + e[5] * v[1] * v[2]


@njit(cache=True, error_model="numpy", inline="always")
def momentum_and_rate(par, q, qd, trig, ws):
    """p = M q̇ (eq 34) and Cᵀq̇ = ½ q̇ᵀ (∂M/∂q_k) q̇ (discrepancy 5): two 3-tuples;
    trig: :func:`cable_trig` of γ."""
    mb, bb, bl = body(par, q[0], q[2], ws)
    md, db, dg, dl = drive(par, q[0], trig, q[2])
    m = _add(mb, md)
    p = (m[0] * qd[0] + m[3] * qd[1] + m[4] * qd[2], m[3] * qd[0] + m[1] * qd[1] + m[5] * qd[2],
         m[4] * qd[0] + m[5] * qd[1] + m[2] * qd[2])
    return p, (_quadratic(_add(bb, db), qd), _quadratic(dg, qd), _quadratic(_add(bl, dl), qd))


@njit(cache=True, error_model="numpy", inline="always")
def _shrink(v, deadband):
    """sign(v) max(|v| − deadband, 0)."""
    if v > deadband:
        return v - deadband
    if v < -deadband:
        return v + deadband
    return 0.0


@njit(cache=True, error_model="numpy", inline="always")
def _tanh_if(f, v):
    """tanh(v) for a tension f ≠ 0; for f = ±0 the friction term f·scale·tanh(v) is a zero whose
    sign copysign(1, v) gives exactly as well (tanh keeps the sign of v, ±0 included): no call."""
    return math.tanh(v) if f != 0.0 else math.copysign(1.0, v)


@njit(cache=True, error_model="numpy", _nrt=False)
def friction(par, b, qd, f_tot, dmat):
    """Q_f = Σ_j F_tot,j (e^{μη} − 1) tanh(ΔL̇_j / v_s) D_j, η = |β| (1 − 1/(2n)), ΔL̇_j = D_jᵀ q̇;
    dmat: D row-major (9). → 3-tuple."""
    return friction_deadband(par, b, qd, f_tot, dmat, 0.0)


@njit(cache=True, error_model="numpy", inline="always")
def friction_deadband(par, b, qd, f_tot, dmat, deadband):
    """:func:`friction` with each sliding speed shrunk by ``deadband`` m/s towards 0,
    ΔL̇_j → sign(ΔL̇_j) max(|ΔL̇_j| − deadband, 0) (0: :func:`friction`). → 3-tuple."""
    scale = math.expm1(par[MU] * (abs(b) * (1 - 0.5 / par[NSEC])))
    vs = par[VS]
    w0 = f_tot[0] * scale * _tanh_if(f_tot[0], _shrink(dmat[0] * qd[0] + dmat[3] * qd[1] + dmat[6] * qd[2], deadband) / vs)
    w1 = f_tot[1] * scale * _tanh_if(f_tot[1], _shrink(dmat[1] * qd[0] + dmat[4] * qd[1] + dmat[7] * qd[2], deadband) / vs)
    w2 = f_tot[2] * scale * _tanh_if(f_tot[2], _shrink(dmat[2] * qd[0] + dmat[5] * qd[1] + dmat[8] * qd[2], deadband) / vs)
    return (dmat[0] * w0 + dmat[1] * w1 + dmat[2] * w2, dmat[3] * w0 + dmat[4] * w1 + dmat[5] * w2,
            dmat[6] * w0 + dmat[7] * w1 + dmat[8] * w2)
