"""CSV rows of float64 values as ``repr`` writes them, compiled: the same text, ~10x faster.

Python's ``repr(float)`` is the shortest decimal that reads back as the same double (the one
nearest to it among the shortest, ties to an even last digit), written positionally for
1e-4 <= |x| < 1e16 (``0.0001``, ``1234.5``, ``2.0``) and with an exponent of at least two
digits otherwise (``1e-05``, ``1.5e+16``). :func:`format_rows` produces exactly that text for
a block of rows (values joined by ``,``, rows ended by ``\\n``: what ``csv.writer`` makes of
``map(repr, row)``, since no such text needs quoting) and returns None for a block holding a
subnormal (|x| < 2.2250738585072014e-308; the caller falls back to ``repr``).

The shortest digits come from R. Giulietti's *Schubfach* method (The Schubfach way to
render doubles, 2020): for v = c·2^q (c the 53-bit significand) the rounding interval
R_v = [(c − ½)·2^q, (c + ½)·2^q] (closed for even c; [c − ¼, c + ½] at a power of two)
is scaled by 10^−k, k = ⌊log₁₀ 2^q⌋ (⌊log₁₀ ¾·2^q⌋ at a power of two), so that R_v holds
1 to 9 integers and at most one multiple of 10; the scaled bounds are products with a
126-bit g ≈ 10^−k·2^−r, rounded to odd (``_rop``), which keeps every comparison with an
integer exact. The multiple of 10 in R_v (then trailing zeros are dropped) or else the
integer nearest v·10^−k is the result. The tables (k, h per binary exponent; g per k) are
computed here with exact integer arithmetic. Tested against ``repr`` on millions of doubles
(tests/test_float_text.py).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["format_rows", "MAX_CHARS"]

MAX_CHARS = 24  # the longest repr of a double: "-2.2250738585072014e-308"

_Q_MIN, _Q_MAX = -1074, 971          # binary exponents q of v = c·2^q, c < 2^53
_C_MIN = 1 << 52


def _floor_log10_fraction(num: int, den: int) -> int:
    """⌊log₁₀(num/den)⌋ for positive integers, exactly."""
    k = len(str(num)) - len(str(den))
    while 10 ** max(k, 0) * den > num * 10 ** max(-k, 0):    # 10^k > num/den
        k -= 1
    while 10 ** max(k + 1, 0) * den <= num * 10 ** max(-k - 1, 0):
        k += 1
    return k


def _floor_log2_pow10(e: int) -> int:
    """⌊log₂ 10^e⌋, exactly."""
    return (10 ** e).bit_length() - 1 if e >= 0 else -((10 ** -e - 1).bit_length())


def _tables():
    qs = range(_Q_MIN, _Q_MAX + 1)
    k_even = [_floor_log10_fraction(2 ** max(q, 0), 2 ** max(-q, 0)) for q in qs]           # ⌊log₁₀ 2^q⌋
    k_pow2 = [_floor_log10_fraction(3 * 2 ** max(q, 0), 4 * 2 ** max(-q, 0)) for q in qs]   # ⌊log₁₀ ¾·2^q⌋
    k_lo, k_hi = min(k_pow2 + k_even), max(k_pow2 + k_even)
    g_hi, g_lo = [], []
    for k in range(k_lo, k_hi + 1):
        r = _floor_log2_pow10(-k) - 125                        # g·2^r ≈ 10^−k, 2^125 <= g < 2^126
        num, den = 10 ** max(-k, 0), 10 ** max(k, 0)
        num, den = (num << -r, den) if r <= 0 else (num, den << r)
        g = num // den + 1
        assert (1 << 125) <= g <= (1 << 126)
        g_hi.append(g >> 63)
        g_lo.append(g & ((1 << 63) - 1))
    h = [[q + _floor_log2_pow10(-k) + 2 for q, k in zip(qs, ks)] for ks in (k_even, k_pow2)]
    assert all(2 <= v <= 5 for row in h for v in row)  # (4c + 2) << h < 2^61: the products fit
    return (np.array(k_even, dtype=np.int64), np.array(k_pow2, dtype=np.int64), np.array(h[0], dtype=np.int64),
            np.array(h[1], dtype=np.int64), np.array(g_hi, dtype=np.uint64), np.array(g_lo, dtype=np.uint64),
            k_lo)


_K_EVEN, _K_POW2, _H_EVEN, _H_POW2, _G_HI, _G_LO, _K_LO = _tables()

_M32 = np.uint64(0xFFFFFFFF)
_M63 = np.uint64((1 << 63) - 1)
_U1, _U2, _U4, _U10 = np.uint64(1), np.uint64(2), np.uint64(4), np.uint64(10)
_S32, _S52, _S63 = np.uint64(32), np.uint64(52), np.uint64(63)
_FRAC = np.uint64((1 << 52) - 1)
_C_MIN_U = np.uint64(_C_MIN)
_U100 = np.uint64(100)
_PAIRS = np.frombuffer("".join(f"{i:02d}" for i in range(100)).encode("ascii"), dtype=np.uint8).copy()  # "00".."99"
_POW10 = np.array([10 ** i for i in range(18)], dtype=np.uint64)


@njit(cache=True, _nrt=False)
def _mul_high(a, b):
    """⌊a·b / 2^64⌋ of two uint64."""
    a_lo, a_hi, b_lo, b_hi = a & _M32, a >> _S32, b & _M32, b >> _S32
    hi_lo = a_hi * b_lo
    cross = ((a_lo * b_lo) >> _S32) + (hi_lo & _M32) + a_lo * b_hi
    return a_hi * b_hi + (hi_lo >> _S32) + (cross >> _S32)


@njit(cache=True, _nrt=False)
def _rop(g1, g0, cp):
    """⌊g·cp / 2^127⌋ rounded to odd (g = g1·2^63 + g0, the low bits as Schubfach keeps them)."""
    x1 = _mul_high(g0, cp)
    y0 = g1 * cp
    y1 = _mul_high(g1, cp)
    z = (y0 >> _U1) + x1
    return (y1 + (z >> _S63)) | (((z & _M63) + _M63) >> _S63)


@njit(cache=True, _nrt=False)
def _shortest(c, q, k_even, k_pow2, h_even, h_pow2, g_hi, g_lo, k_lo):
    """(f, e): v = c·2^q (normal double) is read back from f·10^e, f with the fewest digits."""
    if 0 < -q < 53:                                  # an integer below 2^53: itself
        f = c >> np.uint64(-q)
        if (f << np.uint64(-q)) == c:
            return f, 0
    i = q - (-1074)
    odd = c & _U1
    cb = c << np.uint64(2)
    cbr = cb + _U2
    if c != _C_MIN_U:
        cbl, k, h = cb - _U2, k_even[i], h_even[i]
    else:                                            # a power of two: the lower neighbour is ½ as far
        cbl, k, h = cb - _U1, k_pow2[i], h_pow2[i]
    g1, g0 = g_hi[k - k_lo], g_lo[k - k_lo]
    hs = np.uint64(h)
    vb, vbl, vbr = _rop(g1, g0, cb << hs), _rop(g1, g0, cbl << hs), _rop(g1, g0, cbr << hs)
    s = vb >> _U2                                    # ⌊v·10^−k⌋
    if s >= np.uint64(100):
        sp10 = (s // _U10) * _U10
        tp10 = sp10 + _U10
        upin = vbl + odd <= (sp10 << _U2)
        wpin = (tp10 << _U2) + odd <= vbr
        if upin != wpin:                             # one multiple of 10 in R_v
            return (sp10 if upin else tp10), k
    t = s + _U1
    uin = vbl + odd <= (s << _U2)
    win = (t << _U2) + odd <= vbr
    if uin != win:
        return (s if uin else t), k
    # both in R_v: the nearer to v, ties to even (vb and 2(s + t) compare as signed)
    two = (s + t) << _U1
    if vb < two or (vb == two and (s & _U1) == np.uint64(0)):
        return s, k
    return t, k


@njit(cache=True, _nrt=False)
def _put_digits(buf, pos, f, nd):
    """The nd decimal digits of f into buf[pos:pos + nd], two at a time."""
    j = pos + nd
    while f >= _U100:
        r = np.int64(f % _U100)
        f //= _U100
        j -= 2
        buf[j], buf[j + 1] = _PAIRS[2 * r], _PAIRS[2 * r + 1]
    if f >= _U10:
        r = np.int64(f)
        buf[j - 2], buf[j - 1] = _PAIRS[2 * r], _PAIRS[2 * r + 1]
    else:
        buf[j - 1] = 48 + np.uint8(f)
    return pos + nd


@njit(cache=True, _nrt=False)
def _put(buf, pos, bits, k_even, k_pow2, h_even, h_pow2, g_hi, g_lo, k_lo):
    """repr of the double with these bits at buf[pos:]; → the new end, or −1 for a subnormal."""
    be = np.int64((bits >> _S52) & np.uint64(0x7FF))
    frac = bits & _FRAC
    neg = (bits >> _S63) != np.uint64(0)
    if be == 0x7FF:
        if frac != np.uint64(0):                     # repr(nan) = "nan", whatever its sign
            buf[pos], buf[pos + 1], buf[pos + 2] = 110, 97, 110
            return pos + 3
        if neg:
            buf[pos] = 45
            pos += 1
        buf[pos], buf[pos + 1], buf[pos + 2] = 105, 110, 102
        return pos + 3
    if neg:
        buf[pos] = 45
        pos += 1
    if be == 0:
        if frac != np.uint64(0):
            return -1
        buf[pos], buf[pos + 1], buf[pos + 2] = 48, 46, 48   # "0.0"
        return pos + 3
    f, e = _shortest(frac | _C_MIN_U, be - 1075, k_even, k_pow2, h_even, h_pow2, g_hi, g_lo, k_lo)
    while f % _U10 == np.uint64(0):
        f //= _U10
        e += 1
    nd = 17                                          # f < 10^17 (v·10^−k < 10·2^53)
    while nd > 1 and f < _POW10[nd - 1]:
        nd -= 1
    decpt = nd + e                                   # v = 0.d₁d₂…d_nd · 10^decpt
    if decpt <= -4 or decpt > 16:                    # d₁[.d₂…]e±XX
        end = _put_digits(buf, pos + 1, f, nd)       # leaves room for the point
        buf[pos] = buf[pos + 1]
        if nd > 1:
            buf[pos + 1] = 46
            pos = end
        else:
            pos += 1
        x = decpt - 1
        buf[pos] = 101
        buf[pos + 1] = 45 if x < 0 else 43
        x = -x if x < 0 else x
        if x >= 100:
            buf[pos + 2], buf[pos + 3], buf[pos + 4] = 48 + x // 100, 48 + (x // 10) % 10, 48 + x % 10
            return pos + 5
        buf[pos + 2], buf[pos + 3] = 48 + x // 10, 48 + x % 10
        return pos + 4
    if decpt <= 0:                                   # 0.00ddd
        buf[pos], buf[pos + 1] = 48, 46
        pos += 2
        for _ in range(-decpt):
            buf[pos] = 48
            pos += 1
        return _put_digits(buf, pos, f, nd)
    if decpt >= nd:                                  # ddd00.0
        pos = _put_digits(buf, pos, f, nd)
        for _ in range(decpt - nd):
            buf[pos] = 48
            pos += 1
        buf[pos], buf[pos + 1] = 46, 48
        return pos + 2
    end = _put_digits(buf, pos + 1, f, nd)           # dd.ddd: digits shifted in by one
    for j in range(decpt):
        buf[pos + j] = buf[pos + 1 + j]
    buf[pos + decpt] = 46
    return end


@njit(cache=True, _nrt=False)
def _format_into(bits, buf, k_even, k_pow2, h_even, h_pow2, g_hi, g_lo, k_lo):
    """Rows of bits (R, C) as CSV text into buf; → bytes used, or −1 (a subnormal)."""
    pos = 0
    for r in range(bits.shape[0]):
        for c in range(bits.shape[1]):
            if c:
                buf[pos] = 44
                pos += 1
            pos = _put(buf, pos, bits[r, c], k_even, k_pow2, h_even, h_pow2, g_hi, g_lo, k_lo)
            if pos < 0:
                return -1
        buf[pos] = 10
        pos += 1
    return pos


def format_rows(values: np.ndarray) -> str | None:
    """CSV text of the rows of ``values`` (R, C) float64: ``",".join(map(repr, row)) + "\\n"`` per row,
    or None if a value is subnormal (the caller writes that block with ``repr``)."""
    v = np.ascontiguousarray(values, dtype=np.float64)
    if v.ndim != 2:
        raise ValueError(f"format_rows: values must have shape (R, C), got {v.shape}")
    buf = np.empty(v.shape[0] * (v.shape[1] * (MAX_CHARS + 1) + 1), dtype=np.uint8)
    n = _format_into(v.view(np.uint64), buf, _K_EVEN, _K_POW2, _H_EVEN, _H_POW2, _G_HI, _G_LO, _K_LO)
    return None if n < 0 else buf[:n].tobytes().decode("ascii")
