"""Compiled DiscreteRod state (numba): the same formulas as the numpy path of rod.py.

One call per sample builds the chain, the point Jacobians, the chord lengths and wrap
angles, V, ∇V − J_ωᵀM and ∇²V; the numpy path spends ~1.5 ms of call overhead on these
small arrays. The Hessian's rows are accumulated over contiguous views from index 0 (a loop
from a non-zero start does not vectorise in numba), in the same order of operations per
entry. The joint chain, the point Jacobians, the chords and the Hessian are filled by
allocation-free cores compiled without numba's reference counting (``_nrt=False``), the
workspaces allocated by :func:`rod_state`; its 3×3 and 3-vector products are written out in
BLAS's rounding (:mod:`._fma`).
Checked against the numpy path and finite differences in tests/test_shape_estimator.py.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ._fma import dot3, matvec


@numba.njit(cache=True)
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@numba.njit(cache=True)
def rod_state(q, n_sec, k, le, offsets, ka, kt, kcb, ip_le, step, m_tab, s_tab, u_tab,
              tensions, wrench, want_hessian):
    """Returns (energy, grad (nq,), hess (nq, nq), tip (3,), rot (3, 3), pose_jac (6, nq),
    lengths (3,), length_jac (3, nq), wrap (3,))."""
    n_el = n_sec * k
    nq = 4 * n_el
    pos = np.empty((n_el, 3))
    rot = np.empty((n_el, 3, 3))
    axes = np.empty((n_el, 4, 3))
    _chain_into(q, le, pos, rot, axes)
    # points: holes (cable-major), then the tip; upstream joints of each
    n_pt = 3 * n_sec + 1
    pts = np.zeros((n_pt, 3))
    last = np.zeros(n_pt, dtype=np.int64)
    for mm in range(n_sec):
        jj = (mm + 1) * k - 1
        c0, c1, c2 = pos[jj, 0] + rot[jj, 0, 2] * (0.5 * le), pos[jj, 1] + rot[jj, 1, 2] * (0.5 * le), \
            pos[jj, 2] + rot[jj, 2, 2] * (0.5 * le)
        for j in range(3):
            arm = matvec(rot[jj], offsets[j])
            pt = pts[j * n_sec + mm]
            pt[0], pt[1], pt[2] = c0 + arm[0], c1 + arm[1], c2 + arm[2]
            last[j * n_sec + mm] = jj
        if mm == n_sec - 1:
            pts[3 * n_sec, 0], pts[3 * n_sec, 1], pts[3 * n_sec, 2] = c0, c1, c2
            last[3 * n_sec] = jj
    jac = np.zeros((n_pt, 3, nq))
    _point_jacobians(jac, axes, pts, pos, last)
    # chords (eq 5)
    chat = np.empty((3, n_sec, 3))
    clen = np.empty((3, n_sec))
    dch = np.empty((3, n_sec, 3, nq))
    lengths = np.zeros(3)
    ljac = np.zeros((3, nq))
    wrap = np.zeros(3)
    _chords_into(pts, jac, offsets, chat, clen, dch, lengths, ljac, wrap)
    # elastic springs, smoothed moment law (law.py)
    grad = np.zeros(nq)
    m_r = np.zeros(n_el)
    curv = np.zeros(n_el)
    f = wrench[:3]
    tip = pts[3 * n_sec]
    energy = dot3(tensions[0], tensions[1], tensions[2], lengths[0], lengths[1], lengths[2]) \
        - dot3(f[0], f[1], f[2], tip[0], tip[1], tip[2])
    n_last = len(s_tab) - 1
    for i in range(n_el):
        e, a, b, c = q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]
        rr = math.hypot(a, b)
        beta = n_el * rr
        kk = min(int(beta / step), n_last)
        x = beta - kk * step
        s = s_tab[kk]
        mh = m_tab[kk] + s * x
        uh = u_tab[kk] + m_tab[kk] * x + 0.5 * s * x * x
        m_r[i] = ip_le * (s if beta < 1e-9 else mh / beta) + kcb
        curv[i] = ip_le * s + kcb
        energy += 0.5 * ka * e * e + ip_le * uh / n_el**2 + 0.5 * kcb * rr * rr + 0.5 * kt * c * c
        grad[4 * i] = ka * e
        grad[4 * i + 1] = m_r[i] * a
        grad[4 * i + 2] = m_r[i] * b
        grad[4 * i + 3] = kt * c
    pose = np.zeros((6, nq))
    for al in range(nq):
        t = al % 4
        for d in range(3):
            pose[d, al] = jac[3 * n_sec, d, al]
            if t > 0:
                pose[3 + d, al] = axes[al // 4, t, d]
        for d in range(3):
            grad[al] += tensions[d] * ljac[d, al] - f[d] * pose[d, al] - wrench[3 + d] * pose[3 + d, al]
    hess = np.zeros((nq, nq))
    if want_hessian:
        _hessian_into(hess, np.zeros((n_pt, 3)), np.empty(nq), q, tensions, f, chat, clen, dch, jac, pose, last,
                      m_r, curv, ka, kt)
    return energy, grad, hess, tip.copy(), rot[n_el - 1].copy(), pose, lengths, ljac, wrap


@numba.njit(cache=True, _nrt=False)
def _chain_into(q, le, pos, rot, axes):
    """The joint chain at q (nq,) into pos (n_el, 3), rot (n_el, 3, 3) (the frame after each
    joint: R_i = R_{i−1} Rx(a) Ry(b) Rz(c)) and axes (n_el, 4, 3) (slide, x, y, z axis per
    joint, world). No allocation, no reference counting; R_{i−1} M as BLAS rounds it (_fma)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    p0, p1, p2 = 0.0, 0.0, 0.0
    for i in range(pos.shape[0]):
        e, a, b, c = q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]
        stp = (0.5 * le if i == 0 else le) + e
        p0 += r02 * stp
        p1 += r12 * stp
        p2 += r22 * stp
        ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
        m00, m01, m02 = cb * cc, -cb * sc, sb
        m10, m11, m12 = sa * sb * cc + ca * sc, -sa * sb * sc + ca * cc, -sa * cb
        m20, m21, m22 = -ca * sb * cc + sa * sc, ca * sb * sc + sa * cc, ca * cb
        ax = axes[i]
        ax[0, 0], ax[0, 1], ax[0, 2] = r02, r12, r22
        ax[1, 0], ax[1, 1], ax[1, 2] = r00, r10, r20
        ax[2, 0], ax[2, 1], ax[2, 2] = ca * r01 + sa * r02, ca * r11 + sa * r12, ca * r21 + sa * r22
        r00, r01, r02 = dot3(r00, r01, r02, m00, m10, m20), dot3(r00, r01, r02, m01, m11, m21), \
            dot3(r00, r01, r02, m02, m12, m22)
        r10, r11, r12 = dot3(r10, r11, r12, m00, m10, m20), dot3(r10, r11, r12, m01, m11, m21), \
            dot3(r10, r11, r12, m02, m12, m22)
        r20, r21, r22 = dot3(r20, r21, r22, m00, m10, m20), dot3(r20, r21, r22, m01, m11, m21), \
            dot3(r20, r21, r22, m02, m12, m22)
        ax[3, 0], ax[3, 1], ax[3, 2] = r02, r12, r22
        pos[i, 0], pos[i, 1], pos[i, 2] = p0, p1, p2
        ri = rot[i]
        ri[0, 0], ri[0, 1], ri[0, 2] = r00, r01, r02
        ri[1, 0], ri[1, 1], ri[1, 2] = r10, r11, r12
        ri[2, 0], ri[2, 1], ri[2, 2] = r20, r21, r22


@numba.njit(cache=True, _nrt=False)
def _chords_into(pts, jac, offsets, chat, clen, dch, lengths, ljac, wrap):
    """Eq 5's chords of the three cables from the holes' points pts (3 n_sec + 1, 3) and
    Jacobians jac (n_pt, 3, nq): unit chords chat (3, n_sec, 3), lengths clen (3, n_sec),
    ∇c dch (3, n_sec, 3, nq), and, accumulated into zeros, ℓ (3,), ∂ℓ (3, nq) and the
    wrap angles η (3,) (entry along +z). No allocation, no reference counting."""
    n_sec, nq = chat.shape[1], jac.shape[2]
    for j in range(3):
        prev = offsets[j]
        d0, d1, d2 = 0.0, 0.0, 1.0                         # the entry direction, then ĉ_{m−1}
        for mm in range(n_sec):
            pt = pts[j * n_sec + mm]
            v0, v1, v2 = pt[0] - prev[0], pt[1] - prev[1], pt[2] - prev[2]
            ln = math.sqrt(v0 ** 2 + v1 ** 2 + v2 ** 2)
            clen[j, mm] = ln
            h0, h1, h2 = v0 / ln, v1 / ln, v2 / ln
            chat[j, mm, 0], chat[j, mm, 1], chat[j, mm, 2] = h0, h1, h2
            lengths[j] += ln
            out, here = dch[j, mm], jac[j * n_sec + mm]
            if mm > 0:
                before = jac[j * n_sec + mm - 1]
                for d in range(3):                            # ∇c = ∇h_m − ∇h_{m−1}
                    o, hd, bd = out[d], here[d], before[d]
                    for al in range(nq):
                        o[al] = hd[al] - bd[al]
            else:
                for d in range(3):
                    o, hd = out[d], here[d]
                    for al in range(nq):
                        o[al] = hd[al]
            lj, u0, u1, u2 = ljac[j], out[0], out[1], out[2]
            for al in range(nq):
                lj[al] += h0 * u0[al] + h1 * u1[al] + h2 * u2[al]
            x0, x1, x2 = _cross(h0, h1, h2, d0, d1, d2)
            wrap[j] += math.atan2(math.sqrt(x0 * x0 + x1 * x1 + x2 * x2), dot3(h0, h1, h2, d0, d1, d2))
            d0, d1, d2 = h0, h1, h2
            prev = pt


@numba.njit(cache=True, _nrt=False)
def _point_jacobians(jac, axes, pts, pos, last):
    """∂p/∂q (n_pt, 3, nq) of the points pts (n_pt, 3) into jac (zero on entry): the axial
    axis for an extension, w × (p − p_i) for a rotation about w of joint i (upstream joints
    only, ``last``). No allocation, no reference counting."""
    for pp in range(jac.shape[0]):
        for al in range(4 * (last[pp] + 1)):
            i, t = al // 4, al % 4
            if t == 0:
                for d in range(3):
                    jac[pp, d, al] = axes[i, 0, d]
            else:
                w = axes[i, t]
                x0, x1, x2 = _cross(w[0], w[1], w[2], pts[pp, 0] - pos[i, 0], pts[pp, 1] - pos[i, 1],
                                    pts[pp, 2] - pos[i, 2])
                jac[pp, 0, al], jac[pp, 1, al], jac[pp, 2, al] = x0, x1, x2


@numba.njit(cache=True, _nrt=False)
def _hessian_into(hess, g, proj, q, tensions, f, chat, clen, dch, jac, pose, last, m_r, curv, ka, kt):
    """∇²V (nq, nq) into hess (zero on entry): the point forces' rotation terms, the chords'
    T_j/ℓ (∇cᵀ∇c − (ĉᵀ∇c)ᵀ(ĉᵀ∇c)) and the springs; g (n_pt, 3), proj (nq,): workspaces.
    No allocation, no reference counting (every row view would cost an incref/decref pair).
    Row α of the upper triangle is accumulated from column α rounded down to a multiple of 4
    (the loops vectorise in whole blocks; the up to 3 entries below the diagonal are
    overwritten by the mirror at the end): 1.3× less time than from α, the same numbers.
    A point without force (the holes of a slack cable, T_j = 0) and a chord without tension
    are skipped: their terms are ±0, and an entry accumulated from +0 is never −0."""
    n_sec, n_pt, nq, n_el = chat.shape[1], jac.shape[0], hess.shape[0], m_r.shape[0]
    for j in range(3):
        for mm in range(n_sec):
            for d in range(3):
                g[j * n_sec + mm, d] = tensions[j] * chat[j, mm, d]
            if mm + 1 < n_sec:
                for d in range(3):
                    g[j * n_sec + mm, d] -= tensions[j] * chat[j, mm + 1, d]
    for d in range(3):
        g[3 * n_sec, d] = -f[d]
    for pp in range(n_pt):
        if g[pp, 0] == 0.0 and g[pp, 1] == 0.0 and g[pp, 2] == 0.0:
            continue                                  # a slack cable's hole: adds ±0 only
        top = 4 * (last[pp] + 1)
        for al in range(top):
            if al % 4 == 0:
                continue
            y0, y1, y2 = _cross(g[pp, 0], g[pp, 1], g[pp, 2], pose[3, al], pose[4, al], pose[5, al])
            lo = al - al % 4
            row, j0, j1, j2 = hess[al, lo:top], jac[pp, 0, lo:top], jac[pp, 1, lo:top], jac[pp, 2, lo:top]
            for be in range(top - lo):
                row[be] += y0 * j0[be] + y1 * j1[be] + y2 * j2[be]
    for j in range(3):
        for mm in range(n_sec):
            wgt = tensions[j] / clen[j, mm]
            if wgt == 0.0:
                continue
            u = dch[j, mm]
            ch0, ch1, ch2 = chat[j, mm, 0], chat[j, mm, 1], chat[j, mm, 2]
            top = 4 * (last[j * n_sec + mm] + 1)          # ∇c is 0 beyond the hole's joints
            for al in range(top):
                proj[al] = ch0 * u[0, al] + ch1 * u[1, al] + ch2 * u[2, al]
            for al in range(top):
                u0, u1, u2, pa = u[0, al], u[1, al], u[2, al], proj[al]
                lo = al - al % 4
                row, v0, v1, v2, pr = hess[al, lo:top], u[0, lo:top], u[1, lo:top], u[2, lo:top], proj[lo:top]
                for be in range(top - lo):
                    row[be] += wgt * (u0 * v0[be] + u1 * v1[be] + u2 * v2[be] - pa * pr[be])
    for i in range(n_el):
        a, b = q[4 * i + 1], q[4 * i + 2]
        rr = math.hypot(a, b)
        extra = (curv[i] - m_r[i]) / (rr * rr) if rr > 0 else 0.0
        hess[4 * i, 4 * i] += ka
        hess[4 * i + 3, 4 * i + 3] += kt
        hess[4 * i + 1, 4 * i + 1] += m_r[i] + extra * a * a
        hess[4 * i + 2, 4 * i + 2] += m_r[i] + extra * b * b
        hess[4 * i + 1, 4 * i + 2] += extra * a * b
    for al in range(nq):
        for be in range(al + 1, nq):
            hess[be, al] = hess[al, be]
