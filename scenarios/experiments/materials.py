"""The twin's NiTi law when a scenario says "auto"."""

from __future__ import annotations

__all__ = ["AUTO_MATERIAL", "twin_material"]

AUTO_MATERIAL = "niti"  # the superelastic fibre law (twin/niti.py), the real robot's backbone


def twin_material(value: str, robot) -> str:
    """``value`` ("linear", "niti", "eq44", "eq45", "eq46") or, for "auto", :data:`AUTO_MATERIAL`.

    ``robot`` (RobotParams) is accepted for a per-robot default; every robot uses the same law."""
    return AUTO_MATERIAL if value == "auto" else value
