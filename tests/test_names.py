"""CSV column names carry SI units and map back to their sources (scenarios.io.names)."""

import pytest

from scenarios.io import names


@pytest.mark.parametrize("key, column", [
    (names.q("beta", "true"), "beta_rad.true"), (names.q(1, "measured"), "gamma_rad.measured"),
    (names.q("Lc", "EIFS"), "Lc_m.EIFS"), (names.tension(2, "true"), "tension_2_N.true"),
    (names.force("x", names.observer("EIFS", "constant")), "Fx_N.EIFS.constant"),
    (names.error_norm("EFOGM", "ideal"), "dF_N.EFOGM.ideal"), (names.model_q("Lc", "paper"), "Lc_m.paper"),
    ("static/beta", "static.beta"),
])
def test_columns_have_units(key, column):
    assert names.column(key) == column


def test_sources_recover_the_labels():
    header = ["time_s", "Fx_N.true", "Fx_N.EIFS.constant", "Fz_N.EIFS.constant", "Fx_N.EFOGM.oracle"]
    assert names.sources(header, names.column(names.force("x", ""))) == {
        "true": "Fx_N.true", "EIFS/constant": "Fx_N.EIFS.constant", "EFOGM/oracle": "Fx_N.EFOGM.oracle"}


def test_tidy_parquet_holds_every_wide_column(tmp_path):
    """series.parquet (long form) and the wide CSVs hold the same numbers, with units."""
    import csv

    import numpy as np
    import pyarrow.parquet as pq

    from scenarios.io.results import ScenarioResult, write_outputs

    t = np.arange(5) * 0.002
    res = ScenarioResult(name="demo", config={}, time=t, series={
        names.force("x", "true"): t ** 2, names.force("x", "EIFS/constant"): t + 1,
        names.q("Lc", "measured"): np.full(5, 0.37), names.model_q("beta", "paper"): [0.1, 0.2]},
        group_time={names.MODEL_GROUP: [0.0, 0.5]})
    write_outputs(res, tmp_path)
    long = pq.read_table(tmp_path / "series.parquet").to_pylist()
    assert len(long) == 3 * 5 + 2
    for group in ("force", "q", names.MODEL_GROUP):
        with open(tmp_path / f"{group}.csv", newline="") as fh:
            rows = list(csv.reader(fh))
        for j, col in enumerate(rows[0][1:], start=1):
            mine = [r for r in long if f"{r['quantity']}_{r['unit']}.{r['source'].replace('/', '.')}" == col]
            assert [m["value"] for m in mine] == [float(r[j]) for r in rows[1:]], col
            assert [m["time_s"] for m in mine] == [float(r[0]) for r in rows[1:]], col
    assert {(r["quantity"], r["unit"]) for r in long} == {("Fx", "N"), ("Lc", "m"), ("beta", "rad")}


def test_step_times_are_exact_on_the_grid():
    import numpy as np

    from scenarios.experiments.lab import step_times

    h, clock = 0.002, np.cumsum(np.full(2000, 0.002))          # a clock that sums h drifts ...
    assert clock[0] == 0.002 and clock[17] != 0.036
    t = step_times(clock, h)
    assert t[17] == 0.036 and repr(float(t[0])) == "0.002"        # ... its step times do not
    assert np.array_equal(t, np.arange(1, 2001) / 500)
    assert np.array_equal(step_times(clock, h, origin=clock[99]), np.arange(-99, 1901) / 500)
    assert np.array_equal(step_times([0.0, 0.003], 1.5e-3), [0.0, 2 * 1.5e-3])   # 1/h not whole


def test_step_time_is_step_times_of_one_time():
    import math

    import numpy as np

    from scenarios.experiments.lab import step_time, step_times

    rng = np.random.default_rng(3)
    times = np.concatenate([np.cumsum(np.full(3000, 0.002)), rng.uniform(-5.0, 30.0, 3000),
                            [0.0, -0.0, 0.001, -0.001, 0.003, -0.003, 1e-300, -1e-300, 0.5e-3 * 7, 1e6]])
    for h, origin in ((0.002, 0.0), (0.002, 0.5600000000000004), (1.5e-3, 0.0), (1.5e-3, -0.0031), (1e-4, 2.0)):
        ref = step_times(times, h, origin)
        got = np.array([step_time(float(t), h, origin) for t in times])
        assert np.array_equal(got, ref)
        assert all(math.copysign(1.0, a) == math.copysign(1.0, b) for a, b in zip(got, ref))
        assert type(step_time(0.01, h, origin)) is float
