"""The piecewise-linear modulus laws' piece lookup against a binary search of the breaks."""

import numpy as np
import pytest

from estimators.modulus import PiecewiseLinearModulus, modulus_law


def _reference(law: PiecewiseLinearModulus, beta):
    """E(β), W(β) with the piece found by a binary search (np.searchsorted) of the breaks."""
    b, c0, c1 = np.asarray(law.breaks), np.asarray(law.c0), np.asarray(law.c1)
    a = np.abs(np.asarray(beta, dtype=float))
    k = np.searchsorted(b, a, side="right") - 1
    w_breaks = [0.0]
    for j in range(len(b) - 1):
        w_breaks.append(w_breaks[-1] + c0[j] * (b[j + 1] ** 2 - b[j] ** 2) / 2 + c1[j] * (b[j + 1] ** 3 - b[j] ** 3) / 3)
    lo = b[k]
    return c0[k] + c1[k] * a, np.asarray(w_breaks)[k] + c0[k] * (a * a - lo * lo) / 2 + c1[k] * (a**3 - lo**3) / 3


@pytest.mark.parametrize("name", ["constant", "eq44", "eq45", "eq46"])
def test_piece_lookup_equals_a_binary_search(name):
    law = modulus_law(name, youngs_modulus=4.8e10, martensite_modulus=3.15e10)
    breaks = np.asarray(law.breaks)
    beta = np.concatenate([np.linspace(-7.0, 7.0, 20001), breaks, -breaks, np.nextafter(breaks, -1.0),
                           np.nextafter(breaks, 9.0)])
    e_ref, w_ref = _reference(law, beta)
    assert np.array_equal(law(beta), e_ref) and np.array_equal(law.work(beta), w_ref)
    grid = beta[:20001].reshape(3, 6667)   # any shape; a 0-d β gives a scalar
    assert np.array_equal(law(grid), e_ref[:20001].reshape(3, 6667))
    assert law(0.35).shape == () and float(law(0.35)) == float(_reference(law, 0.35)[0])
    assert float(law.work(-0.35)) == float(_reference(law, 0.35)[1])
