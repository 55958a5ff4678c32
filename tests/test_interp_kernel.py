"""estimators._interp.interp_columns against its reference, np.interp column by column (bit for bit)."""

import numpy as np
import pytest

from estimators._interp import interp_columns


def _reference(times, xp, fp):
    return np.stack([np.interp(times, xp, fp[:, k]) for k in range(fp.shape[1])], axis=1)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_equals_np_interp_bit_for_bit(seed):
    """Sorted stage-like times (the RK4's use), exact knot hits, both ends and beyond them,
    unsorted times (the pointer goes back), a NaN time, constant and NaN-free columns."""
    rng = np.random.default_rng(seed)
    xp = np.cumsum(rng.uniform(1e-3, 1e-2, 200)) + 3.0
    fp = rng.normal(0.0, 5.0, (200, 6))
    fp[:, 4] = 2.5                                   # a constant column
    fp[:, 1] = 0.0                                   # +0.0 throughout: left as zeros
    fp[:, 2] = 0.0
    fp[7, 2] = -0.0                                  # a −0.0 in it: interpolated
    m = 2 * 84                                       # stage times per interval (1/120 s, 0.1 ms steps)
    stage = (np.repeat(xp[:-1], m) + (np.tile(np.arange(m), xp.size - 1) / m) * np.repeat(np.diff(xp), m))
    for times in (np.r_[stage, xp[-1]], xp.copy(), np.r_[xp[0] - 1.0, xp[0], xp[-1], xp[-1] + 1.0],
                  rng.permutation(np.r_[stage[::7], xp[::3]]), np.array([xp[5], np.nan, xp[7] + 1e-4])):
        out = interp_columns(times, xp, fp)
        ref = _reference(times, xp, fp)
        assert out.shape == ref.shape
        np.testing.assert_array_equal(out, ref)
        assert out.tobytes() == ref.tobytes()        # -0.0 vs 0.0 and NaN payloads included


def test_one_knot_and_views():
    xp, fp = np.array([1.0]), np.array([[2.0, -3.0]])
    t1 = np.array([0.0, 1.0, 2.0, np.nan])       # numpy's one-knot branch gives fp[0] at a NaN time too
    np.testing.assert_array_equal(interp_columns(t1, xp, fp), _reference(t1, xp, fp))
    big = np.arange(40.0).reshape(10, 4)             # a column slice: not contiguous
    xp = np.arange(10.0)
    t = np.linspace(-1.0, 11.0, 57)
    np.testing.assert_array_equal(interp_columns(t, xp, big[:, 1:3]), _reference(t, xp, big[:, 1:3]))


def test_bad_shapes_raise():
    with pytest.raises(ValueError, match="interp_columns"):
        interp_columns(np.zeros(3), np.zeros(4), np.zeros((5, 2)))


@pytest.mark.parametrize("xp", [[0.0, 2.0, 1.0], [0.0, np.nan, 1.0]])
def test_decreasing_or_nan_knots_raise(xp):
    with pytest.raises(ValueError, match="non-decreasing"):
        interp_columns(np.zeros(3), np.array(xp), np.ones((3, 2)))
