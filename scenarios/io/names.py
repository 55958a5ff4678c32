"""Series names: the one place entity paths (rerun) and CSV column names are spelled.

A series key is ``<group>/<quantity>/<source>[/<variant>]``; the group picks the CSV file
and the rerun view (``scenarios.io.results``, ``scenarios.io.recording``).
"""

from __future__ import annotations

__all__ = ["Q_NAMES", "MODEL_GROUP", "observer", "q", "model_q", "tension", "force", "force_sigma", "error",
           "error_norm"]

Q_NAMES = ("beta", "gamma", "Lc")  # q = [β rad, γ rad, Lc m]
MODEL_GROUP = "model"  # series on the analytic simulation's own time base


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
