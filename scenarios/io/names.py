"""Series names: the one place entity paths (rerun) and CSV column names are spelled.

A series key is ``<group>/<quantity>/<source>[/<variant>]``; the group picks the CSV file
and the rerun view (``scenarios.io.results``, ``scenarios.io.recording``). Its CSV column
(:func:`column`) is the quantity with its SI unit, then the source, dot-separated:
``q/beta/true`` → ``beta_rad.true``, ``q/Lc/measured`` → ``Lc_m.measured``,
``tension/1/true`` → ``tension_1_N.true``, ``force/x/EIFS/constant`` → ``Fx_N.EIFS.constant``,
``error/norm/EIFS/ideal`` → ``dF_N.EIFS.ideal``, ``model/beta/paper`` → ``beta_rad.paper``.
"""

from __future__ import annotations

__all__ = ["Q_NAMES", "MODEL_GROUP", "TIME_COLUMN", "observer", "q", "model_q", "tension", "force", "force_sigma",
           "error", "error_norm", "describe", "column", "sources"]

Q_NAMES = ("beta", "gamma", "Lc")  # q = [β rad, γ rad, Lc m]
MODEL_GROUP = "model"  # series on the analytic simulation's own time base
TIME_COLUMN = "time_s"
_Q_UNITS = {"beta": "rad", "gamma": "rad", "Lc": "m"}


def observer(estimator: str, lc_mode: str) -> str:
    """An observer run as a series source / force-arrow label: ``<estimator>/<lc_mode>``."""
    return f"{estimator}/{lc_mode}"


def q(k: int | str, source: str) -> str:
    """``q/<beta|gamma|Lc>/<source>``; ``k`` is the index into q or the name."""
    return f"q/{Q_NAMES[k] if isinstance(k, int) else k}/{source}"


def tension(cable: int, source: str) -> str:
    """``tension/<cable 1..3>/<source>``."""
    return f"tension/{cable}/{source}"


def force(axis: str, source: str) -> str:
    """``force/<x|y|z>/<source>``, e.g. source ``true`` or an observer label ``EIFS/constant``."""
    return f"force/{axis}/{source}"


def force_sigma(axis: str, source: str) -> str:
    """``sigma/<x|y|z>/<source>``: predicted 1σ (N) of an observer's force, e.g. ``SAFE/shape``."""
    return f"sigma/{axis}/{source}"


def error(axis: str, source: str) -> str:
    """``error/<x|y|z>/<source>``: estimated − true force."""
    return f"error/{axis}/{source}"


def error_norm(source: str, variant: str) -> str:
    """``error/norm/<source>/<variant>``: |ΔF| of one estimator in one variant."""
    return f"error/norm/{source}/{variant}"


def model_q(k: int | str, variant: str) -> str:
    """``model/<beta|gamma|Lc>/<variant>``: the analytic model's own-time-base series."""
    return f"{MODEL_GROUP}/{Q_NAMES[k] if isinstance(k, int) else k}/{variant}"


def describe(key: str) -> tuple[str, str, str]:
    """(quantity, SI unit, source) of a series key, e.g. ``("Fx", "N", "EIFS/constant")``;
    a key outside the standard groups: (its path up to the source, "", source)."""
    group, _, rest = key.partition("/")
    name, _, source = rest.partition("/")
    if group in ("q", MODEL_GROUP) and name in _Q_UNITS:
        return name, _Q_UNITS[name], source
    if group == "tension":
        return f"tension_{name}", "N", source
    if group == "force":
        return f"F{name}", "N", source
    if group == "error":
        return ("dF" if name == "norm" else f"dF{name}"), "N", source
    if group == "sigma":
        return f"sigmaF{name}", "N", source
    return f"{group}.{name}" if name else group, "", source


def column(key: str) -> str:
    """CSV column of series ``key``: ``<quantity>_<unit>.<source with dots>`` (see the module doc)."""
    quantity, unit, source = describe(key)
    head = f"{quantity}_{unit}" if unit else quantity
    return f"{head}.{source.replace('/', '.')}" if source else head


def sources(header, head: str) -> dict[str, str]:
    """{source label ("EIFS/constant"): column} of the columns of ``header`` whose head is
    ``head`` (a quantity with unit, e.g. ``column(force("x", ""))`` = ``"Fx_N"``)."""
    return {c[len(head) + 1:].replace(".", "/"): c for c in header if c.startswith(head + ".")}
