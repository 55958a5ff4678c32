"""scenarios.io.float_text.format_rows against its reference, Python's repr (text for text), and the
wide CSV written with it against the csv.writer-of-repr path it replaces."""

import csv
import io

import numpy as np
import pytest

from scenarios.io import series_files
from scenarios.io.float_text import MAX_CHARS, format_rows
from scenarios.io.results import ScenarioResult


def _reference(values: np.ndarray) -> str:
    return "".join(",".join(map(repr, row)) + "\n" for row in values.tolist())


def _normal_or_zero(v):
    return v[~np.isfinite(v) | (np.abs(v) >= np.finfo(float).tiny) | (v == 0.0)]


def test_random_doubles_of_every_exponent_read_as_repr():
    """Random bit patterns (every sign, exponent, significand), NaN and inf among them."""
    rng = np.random.default_rng(0)
    bits = rng.integers(0, np.iinfo(np.uint64).max, 400_000, dtype=np.uint64, endpoint=True)
    v = _normal_or_zero(bits.view(np.float64))
    v = v[: v.size // 8 * 8].reshape(-1, 8)
    assert format_rows(v) == _reference(v)


@pytest.mark.parametrize("scale", [1.0, 1e-3, 1e-6, 1e3, 1e12])
def test_measurement_like_values_read_as_repr(scale):
    rng = np.random.default_rng(1)
    v = rng.normal(0.0, scale, (2000, 37))
    v[:, 3] = np.round(v[:, 3], 3)                   # short decimals
    v[:, 4] = 0.0
    v[:, 5] = np.arange(2000) / 120.0                # a time column
    assert format_rows(v) == _reference(v)


def test_edges_of_the_shortest_digits_and_of_the_notation():
    """Powers of 2 (the asymmetric rounding interval) and of 10, integers up to 2^53 and beyond,
    short decimals and both their neighbours, the positional / exponent switch at 1e-4 and 1e16,
    the longest texts, ±0, ±inf, NaN."""
    short = np.array([float(f"{m}e{e}") for m in (1, 2, 3, 5, 7, 9, 11, 125, 999, 12345) for e in range(-25, 25)])
    specials = [0.0, -0.0, np.inf, -np.inf, np.nan, 1e16, 9999999999999998.0, 1e15, 1e-4, 9.999999999999999e-05,
                1e-5, 2.0 ** 53, 2.0 ** 53 + 2, 2.0 ** 63, 1 / 3, 2 / 3, 0.1, 0.2, 0.3, 1.7976931348623157e308,
                -2.2250738585072014e-308, 2.2250738585072014e-308, 123456789012345680.0]
    v = np.concatenate([[2.0 ** e for e in range(-1022, 1024)], [10.0 ** e for e in range(-307, 309)],
                        np.arange(-3000.0, 3000.0), short, np.nextafter(short, np.inf), np.nextafter(short, -np.inf),
                        specials, -short])
    assert format_rows(v.reshape(-1, 1)) == _reference(v.reshape(-1, 1))
    assert max(len(repr(x)) for x in v.tolist()) <= MAX_CHARS


def test_a_subnormal_is_left_to_repr():
    v = np.array([[1.0, 5e-324], [2.0, 3.0]])
    assert format_rows(v) is None
    assert format_rows(np.zeros((0, 3))) == ""
    with pytest.raises(ValueError, match="format_rows"):
        format_rows(np.zeros(3))


def _csv_by_repr(result, keys):
    """The wide CSV as written before the compiled formatter: csv.writer rows of repr."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["time_s", *(series_files.names.column(k) for k in keys)])
    cols = [result.time_of(keys[0])] + [np.asarray(result.series[k]) for k in keys]
    w.writerows(zip(*(map(repr, c.tolist()) for c in cols)))
    return buf.getvalue()


def test_group_csv_equals_the_repr_writer_in_blocks_and_fallbacks(monkeypatch):
    """Blocks of rows (the block size does not show), a block with a subnormal and a
    non-float64 column (both written by repr) give the same bytes."""
    monkeypatch.setattr(series_files, "ROWS_PER_WRITE", 7)
    monkeypatch.setattr(series_files, "COMPILED_CELLS", 25)   # full blocks (7 x 4) compiled, the last (5 x 4) by repr
    rng = np.random.default_rng(2)
    n = 40
    series = {"force/x/true": rng.normal(size=n), "force/x/IFS/constant": rng.normal(size=n) * 1e-7,
              "force/y/true": np.round(rng.normal(size=n), 2)}
    series["force/y/true"][9] = 1e-310                    # subnormal: block 7..13 by repr
    result = ScenarioResult(name="t", config={}, time=np.arange(n) / 120.0, series=series)
    keys = list(series)
    buf = io.StringIO()
    series_files.write_group_csv(buf, result, keys)
    assert buf.getvalue() == _csv_by_repr(result, keys)
    ints = {"force/x/true": np.arange(n)}                 # not float64: repr writes "3", not "3.0"
    result = ScenarioResult(name="t", config={}, time=np.arange(n) / 120.0, series=ints)
    result.series = ints                                  # as a caller may hand it over unconverted
    buf = io.StringIO()
    series_files.write_group_csv(buf, result, list(ints))
    assert buf.getvalue() == _csv_by_repr(result, list(ints))
