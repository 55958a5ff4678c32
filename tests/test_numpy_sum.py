"""models/numpy_sum.py: compiled sums in numpy's pairwise order, bit for bit ``ndarray.sum``."""

import numpy as np
import pytest

from models.numpy_sum import BLOCK, block_sum, pairwise_sum


def _workspace():
    return np.empty((64, 3), dtype=np.int64), np.empty(64)


def test_block_sum_is_numpys_order_up_to_a_block():
    rng = np.random.default_rng(0)
    for n in range(0, BLOCK + 1):
        for _ in range(20):
            a = rng.normal(size=n + 3) * 10.0 ** rng.integers(-12, 12, n + 3)
            assert block_sum(a, 0, n) == a[:n].sum(), n
            assert block_sum(a, 3, n) == a[3:].sum(), n


def test_pairwise_sum_follows_every_split_of_numpys_tree():
    rng = np.random.default_rng(7)
    for n in list(range(0, 3000, 7)) + [4096, 5003, 70_001]:
        a = rng.normal(size=n) * 10.0 ** rng.uniform(-6, 6, n)
        assert pairwise_sum(a, 0, n, *_workspace()) == a.sum(), n
        if n > 1:
            assert pairwise_sum(a, 1, n - 1, *_workspace()) == a[1:].sum(), n


@pytest.mark.parametrize("n", [1, 7, 8, 15, 18, 21, 24, 40, 128, 129, 448])
def test_pairwise_sum_of_a_strided_view_as_np_sum(n):
    """SAFE's Lc sums the axial slides q[0::4] as np.sum does."""
    v = np.random.default_rng(n).normal(size=4 * n) * 10.0 ** np.random.default_rng(n + 1).integers(-8, 2, 4 * n)
    assert pairwise_sum(v[0::4], 0, n, *_workspace()) == np.sum(v[0::4])
