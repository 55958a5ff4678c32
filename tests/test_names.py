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
