"""twin.convergence: the statics converge in the elements per section like the midpoint chain, 1/N²."""

import pytest

from twin.convergence import convergence_study


def test_beta_error_falls_like_one_over_n_squared():
    """3 discs (n = 2), k = 1, 2, 4 (N = 2, 4, 8), reference the finest: with β_N = β∞(1 + c/N²),
    d(k) = β_k/β_4 − 1 ∝ 1/N_k² − 1/8², so d(1)/d(2) = (1/4 − 1/64)/(1/16 − 1/64) = 5."""
    rows = [r for r in convergence_study("paper-3disc", (1, 2, 4), masses=(0.5,), tip_force=0.02)
            if r["load"].startswith("cable")]
    d = {r["k"]: r["d_beta"] for r in rows}
    assert d[4] == 0.0 and abs(d[1]) > abs(d[2]) > 0.0
    assert d[1] / d[2] == pytest.approx(5.0, rel=0.15)  # measured 5.49: higher orders at N = 2
