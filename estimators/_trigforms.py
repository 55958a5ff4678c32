"""Entire functions of the form Σ c·x^p·{1, cos mx, sin mx} (p may be negative), evaluated
exactly-to-rounding for every x, including x = 0.

Closed forms such as K1(β) = (β³ + 6β + 6β cos β − 12 sin β)/β⁵ lose all digits as β → 0.
A :class:`TrigForm` holds such a closed form with exact rational coefficients; from it we
derive (symbolically, at import) its derivatives and its Taylor series. The negative powers
of the series must cancel exactly — this is checked, so a wrong closed form fails at import
instead of producing silent garbage. A :class:`FormBank` evaluates many forms at once (forms first: (n_forms, ...)):
closed form for |x| ≥ ``switch``, the Taylor polynomial (degree ``order``) below it
(truncation < 1e-25 at |x| = 1 for the forms used here).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

__all__ = ["TrigForm", "FormBank"]

_KINDS = ("1", "c", "s")  # 1, cos(m x), sin(m x)


class TrigForm:
    """f(x) = Σ coef · x^p · t(m x), terms (coef, p, kind, m), kind ∈ {"1", "c", "s"}."""

    def __init__(self, terms):
        acc: dict[tuple[int, str, int], Fraction] = {}
        for coef, p, kind, m in terms:
            if kind not in _KINDS:
                raise ValueError(f"term kind {kind!r} not in {_KINDS}")
            key = (int(p), kind, 0 if kind == "1" else int(m))
            acc[key] = acc.get(key, Fraction(0)) + Fraction(coef)
        self.terms = tuple((c, p, k, m) for (p, k, m), c in sorted(acc.items()) if c != 0)

    def derivative(self) -> "TrigForm":
        out = []
        for c, p, kind, m in self.terms:
            if p:
                out.append((c * p, p - 1, kind, m))
            if kind == "c":  # d cos(mx) = −m sin(mx)
                out.append((-c * m, p, "s", m))
            elif kind == "s":
                out.append((c * m, p, "c", m))
        return TrigForm(out)

    def taylor(self, order: int) -> list[Fraction]:
        """Coefficients of x^0..x^order; raises if the negative powers do not cancel."""
        coef: dict[int, Fraction] = {}
        for c, p, kind, m in self.terms:
            if kind == "1":
                coef[p] = coef.get(p, Fraction(0)) + c
                continue
            start = 0 if kind == "c" else 1
            for k in range(start, order - p + 1, 2):  # cos: even k, sin: odd k
                sign = -1 if (k // 2) % 2 else 1
                coef[p + k] = coef.get(p + k, Fraction(0)) + c * sign * Fraction(m**k, math.factorial(k))
        bad = {k: v for k, v in coef.items() if k < 0 and v != 0}
        if bad:
            raise ArithmeticError(f"closed form is singular at 0: x^{min(bad)} coefficient {bad[min(bad)]}")
        return [coef.get(k, Fraction(0)) for k in range(order + 1)]


class FormBank:
    """Evaluate named forms f_k(x) together; ``bank(x)`` → (..., n) or (n,) for a float x."""

    def __init__(self, forms: dict[str, TrigForm], *, switch: float = 1.0, order: int = 26):
        self.names = tuple(forms)
        self.index = {n: i for i, n in enumerate(self.names)}
        self.switch = float(switch)
        basis = sorted({(p, kind, m) for f in forms.values() for _, p, kind, m in f.terms})
        self._basis = basis
        self._pmin = min(0, min(p for p, _, _ in basis))
        self._pmax = max(0, max(p for p, _, _ in basis))
        self._mmax = max([m for _, _, m in basis] + [1])
        closed = np.zeros((len(basis), len(forms)))
        even = np.zeros((order // 2 + 1, len(forms)))
        odd = np.zeros((order // 2 + 1, len(forms)))
        for j, f in enumerate(forms.values()):
            for c, p, kind, m in f.terms:
                closed[basis.index((p, kind, m)), j] = float(c)
            t = f.taylor(order)
            has_even, has_odd = any(t[0::2]), any(t[1::2])
            if has_even and has_odd:
                raise ValueError(f"form {self.names[j]!r} has no definite parity")
            even[:, j] = [float(v) for v in t[0::2]]
            odd[: len(t[1::2]), j] = [float(v) for v in t[1::2]]
        self._closed, self._even, self._odd = closed, even, odd
        full = np.zeros((order + 1, len(forms)))
        full[0::2], full[1::2] = even, odd[: (order + 1) // 2]
        self._full = full  # all powers x^0..x^order, for the scalar path
        self._full_t = np.ascontiguousarray(full.T)  # (n_forms, order + 1): one small dot
        self._exponents = np.arange(order + 1, dtype=float)
        # scalar plan: basis k = powers[p − pmin] · trig[t], trig = [1, cos x, sin x, cos 2x, ...]
        self._plan = [(p - self._pmin, 0 if kind == "1" else 2 * m - (kind == "c"))
                      for p, kind, m in basis]
        self._plan_p = np.array([i for i, _ in self._plan], dtype=np.intp)
        self._plan_t = np.array([t for _, t in self._plan], dtype=np.intp)
        self._nterm = order // 2 + 1
        is_odd = np.any(odd != 0, axis=0)
        self._parity = np.where(is_odd, odd, even)
        self._odd_rows = np.flatnonzero(is_odd)

    # ---- evaluation ---------------------------------------------------------------------
    def _closed_rows(self, x):
        """Basis values x^p t(m x) (numpy), one row per basis function."""
        c, s = np.cos(x), np.sin(x)
        trig = {("c", 1): c, ("s", 1): s}
        if self._mmax >= 2:  # double angle: cheaper than two more trig calls
            trig["c", 2], trig["s", 2] = (c - s) * (c + s), 2 * s * c
        for m in range(3, self._mmax + 1):
            trig["c", m], trig["s", m] = np.cos(m * x), np.sin(m * x)
        powers, up, down = {0: 1.0}, 1.0, 1.0
        ix = 1.0 / x
        for p in range(1, self._pmax + 1):
            up = up * x
            powers[p] = up
        for p in range(-1, self._pmin - 1, -1):
            down = down * ix
            powers[p] = down
        return [powers[p] if kind == "1" else powers[p] * trig[kind, m] for p, kind, m in self._basis]

    def _scalar(self, x: float) -> np.ndarray:
        if abs(x) >= self.switch:
            trig = [1.0]
            for m in range(1, self._mmax + 1):
                trig += [math.cos(m * x), math.sin(m * x)]
            ix, pw = 1.0 / x, [1.0] * (self._pmax - self._pmin + 1)
            for k in range(-self._pmin - 1, -1, -1):
                pw[k] = pw[k + 1] * ix
            for k in range(1 - self._pmin, len(pw)):
                pw[k] = pw[k - 1] * x
            basis = np.array(pw)[self._plan_p] * np.array(trig)[self._plan_t]
            return basis @ self._closed
        return self._full_t.dot(x ** self._exponents)  # Σ_k t_k x^k, k = 0..order

    def __call__(self, x) -> np.ndarray:
        """Values (n_forms,) for a float x, (n_forms, ...) for an array x (forms first)."""
        if isinstance(x, float) or (isinstance(x, np.ndarray) and x.ndim == 0):
            return self._scalar(float(x))
        x = np.asarray(x, dtype=float)
        shape = x.shape
        x = x.ravel()
        small = np.abs(x) < self.switch
        out = np.empty((len(self.names), x.size))
        if not np.all(small):  # closed forms (skipped when the series covers every x)
            xc = np.where(small, self.switch, x)  # keep the closed form away from 0
            basis = np.empty((len(self._basis), x.size))
            for k, r in enumerate(self._closed_rows(xc)):
                basis[k] = r
            out = self._closed.T @ basis
        if np.any(small):
            idx = np.flatnonzero(small)
            xs = x[idx]
            x2 = xs * xs
            pw = np.empty((self._nterm, xs.size))
            pw[0] = 1.0
            for k in range(1, self._nterm):
                pw[k] = pw[k - 1] * x2
            series = self._parity.T @ pw  # even forms: Σ a_k x^2k; odd forms: x Σ b_k x^2k
            series[self._odd_rows] *= xs
            out[:, idx] = series
        return out.reshape((-1,) + shape)
