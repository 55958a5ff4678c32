"""models.validation: each check accepts the allowed range and names field, value and range otherwise."""

import math

import numpy as np
import pytest

from models import validation as v


def test_number_bounds_and_types():
    assert v.number("x", 2, 0, 2) == 2.0 and isinstance(v.number("x", np.float32(1.5)), float)
    with pytest.raises(ValueError, match=r"x = 0 is out of range: allowed \(0, 2\]"):
        v.number("x", 0, 0, 2, lo_open=True)
    for bad in (True, "1", None, [1.0]):
        with pytest.raises(ValueError, match="x = .* must be a number"):
            v.number("x", bad)
    for bad in (math.nan, math.inf):
        with pytest.raises(ValueError, match="out of range"):
            v.number("x", bad)


def test_integer_boolean_choice():
    assert v.integer("n", np.int64(3), 1, 5) == 3
    with pytest.raises(ValueError, match=r"n = 0 is out of range: allowed an integer in \[1, inf\]"):
        v.integer("n", 0, 1)
    with pytest.raises(ValueError, match="must be an integer"):
        v.integer("n", 2.0)
    assert v.boolean("b", np.bool_(True)) is True
    with pytest.raises(ValueError, match="b = 1 must be True or False"):
        v.boolean("b", 1)
    assert v.choice("c", "a", ("a", "b")) == "a"
    with pytest.raises(ValueError, match=r"c = 'z' is out of range: allowed one of \('a', 'b'\)"):
        v.choice("c", "z", ("a", "b"))


def test_vector_and_array():
    out = v.vector("w", [0, 1, 2], 3, 0, 2)
    assert out.dtype == float and out.tolist() == [0, 1, 2]
    with pytest.raises(ValueError, match=r"w\[2\] = 3.0 is out of range: allowed \[0, 2\]"):
        v.vector("w", [0, 1, 3], 3, 0, 2)
    for bad, got in (("abc", "a string"), ([1, 2], r"shape \(2,\)"), ([[1], [2, 3]], "not numeric")):
        with pytest.raises(ValueError, match=rf"w must have shape \(3,\), got {got}"):
            v.vector("w", bad, 3)
    with pytest.raises(ValueError, match="NaN or inf"):
        v.array("a", [[0.0, math.nan]], (1, 2))
