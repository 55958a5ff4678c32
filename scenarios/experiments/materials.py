"""The twin's NiTi law per robot when a scenario says "auto"."""

from __future__ import annotations

__all__ = ["AUTO_LAW", "twin_material"]

AUTO_LAW = {3: "eq45", 7: "eq46"}  # the paper's with-external-force corrections


def twin_material(value: str, robot) -> str:
    """``value`` ("linear", "eq44", "eq45", "eq46") or, for "auto", the paper's law for ``robot``'s disc count."""
    return AUTO_LAW.get(robot.n_discs, "eq46") if value == "auto" else value
