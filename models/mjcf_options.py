"""Generator options of the MJCF robot: the one table of defaults and their checks (no MuJoCo).

``models.mjcf.build_spec`` and ``twin.TwinOptions`` both take their defaults and their
validation from here, so a default changes in one place.
"""

from __future__ import annotations

from . import validation as check
from .mjcf_layout import MAX_TIMESTEP

__all__ = ["DEFAULTS", "check_options"]

#: Generator defaults (SI; chosen in docs/twin.md: convergence study, stability, benchmark).
DEFAULTS = {
    "elements_per_section": None,       # None: ceil(12 / n)
    "timestep": 2e-3,                   # s, at most MAX_TIMESTEP
    "gravity": (0.0, 0.0, -9.81),       # m/s², base frame: pulls the weights (|g|) and, if on, the robot
    "gravity_on_robot": False,          # off: every robot body is gravity-compensated
    "hanging_masses": (0.0, 0.0, 0.0),  # kg on cables 1..3
    "max_tension": 50.0,                # N
    "damping_time": 5e-4,               # s: bending/torsion damping = damping_time · bending stiffness
    "axial_damping_time": 2e-3,         # s: axial damping = axial_damping_time · E·A/le
    "armature_time": 2e-3,              # s: ball-joint armature = armature_time² · bending stiffness
    "secondary_backbones": True,        # off: a plain rod (no secondary-backbone stiffness or mass)
    "disc_mass": None,                  # kg per disc; None: the robot's disc_mass (0: massless discs)
}


def check_options(opts: dict) -> dict:
    """``DEFAULTS`` updated with ``opts``, each value validated and in its canonical type.

    Raises:
        ValueError: an unknown option or a value outside its range (the message names it).
    """
    unknown = sorted(set(opts) - set(DEFAULTS))
    if unknown:
        raise ValueError(f"unknown generator option(s) {unknown}; allowed {sorted(DEFAULTS)}")
    o = {**DEFAULTS, **opts}
    if o["elements_per_section"] is not None:
        o["elements_per_section"] = check.integer("elements_per_section", o["elements_per_section"], 1, 64)
    o["timestep"] = check.number("timestep", o["timestep"], 1e-5, MAX_TIMESTEP)
    o["gravity"] = tuple(check.vector("gravity", o["gravity"], 3, -100.0, 100.0).tolist())
    o["gravity_on_robot"] = check.boolean("gravity_on_robot", o["gravity_on_robot"])
    o["secondary_backbones"] = check.boolean("secondary_backbones", o["secondary_backbones"])
    o["hanging_masses"] = tuple(check.vector("hanging_masses", o["hanging_masses"], 3, 0.0, 10.0).tolist())
    o["max_tension"] = check.number("max_tension", o["max_tension"], 0.0, 1e4, lo_open=True)
    for name in ("damping_time", "axial_damping_time", "armature_time"):
        o[name] = check.number(name, o[name], 0.0, 1.0)
    if o["disc_mass"] is not None:
        o["disc_mass"] = check.number("disc_mass", o["disc_mass"], 0.0, 10.0)
    return o
