"""The twin's hanging-weight β–F1 curve read back as the paper read it: a secant modulus E(β).

For each weight on cable 1 the twin (``material``, default "niti") settles; the secant modulus
that a constant-curvature, chord-routed model (eq 5) needs for that β is

    E(β) = (F·∂ΔL1/∂β·L0/β − 3·Es·Is) / Ip,      ΔL1 = Rβ − 2n(R − d)·sin(β/2n), R = L0/β,

and the paper's piecewise form (Ea below β1, linear from Ea at β1 down to Em at β2, Em
beyond, as eq 44/46) is fitted to it by least squares over (β1, β2). Also reported: the
largest fibre strain of the backbone (joint curvature × radius) against σAs/Ea.
``ctwin niti-fit [--robot R] [--material M]`` (= ``python -m scenarios.experiments.niti_fit``)
prints JSON.
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np

from models import load_robot
from scenarios.cli.common import script_main
from twin import Twin

__all__ = ["COMMAND", "secant_modulus", "fit_piecewise", "read_back", "add_arguments", "main"]

COMMAND = "niti-fit"  # the ctwin sub-command (scenarios.cli.registry)


def _lever(robot, beta: float) -> float:
    """∂ΔL1/∂β of the chord routing (eq 5), by a central difference, m/rad."""
    n, ell, d = robot.n_sections, robot.length, robot.pitch_radius

    def dl(b):
        r = ell / b
        return r * b - 2 * n * (r - d) * math.sin(b / (2 * n))

    eps = 1e-6 * max(beta, 1e-3)
    return (dl(beta + eps) - dl(beta - eps)) / (2 * eps)


def secant_modulus(robot, beta: float, force: float) -> float:
    """E(β), Pa, that the chord-routed constant-curvature statics needs for β under F1 = force."""
    steel = 3.0 * robot.cable_youngs_modulus * robot.cable_second_moment
    return (force * _lever(robot, beta) * robot.length / beta - steel) / robot.backbone_second_moment


def fit_piecewise(beta: np.ndarray, e: np.ndarray, ea: float, em: float) -> dict:
    """Least-squares (β1, β2) of E = Ea | Ea + (Em − Ea)(β − β1)/(β2 − β1) | Em on a grid."""
    best = None
    grid = np.linspace(0.0, 3.0, 301)
    for b1 in grid:
        for b2 in grid[grid > b1]:
            model = np.where(beta < b1, ea, np.where(beta < b2, ea + (em - ea) * (beta - b1) / (b2 - b1), em))
            err = float(np.sum((model - e) ** 2))
            if best is None or err < best[0]:
                best = (err, b1, b2)
    return {"beta1": round(best[1], 3), "beta2": round(best[2], 3),
            "rms_Pa": float(math.sqrt(best[0] / len(beta)))}


def add_arguments(parser) -> None:
    parser.add_argument("--robot", default="paper-7disc", help="preset name or .toml path")
    parser.add_argument("--material", default="niti", choices=["linear", "niti", "eq44", "eq45", "eq46"],
                        help="the twin's bending law")


def read_back(robot_name: str = "paper-7disc", material: str = "niti") -> dict:
    """Weights 100–1500 g on cable 1: the twin's β, secant E(β), largest fibre strain; the piecewise fit."""
    robot = load_robot(robot_name)
    twin = Twin.from_robot(robot, material=material)
    g, c = 9.81, 0.5 * robot.backbone_diameter
    rows = []
    for grams in range(100, 1501, 100):
        twin.set_hanging_masses([grams / 1000.0, 0, 0])
        twin.settle(damping_time=0.5)
        beta = float(twin.truth().q[0])
        phi = twin.joint_rotations()                               # bend of each joint: φ⊥
        strain = float(np.hypot(phi[:, 0], phi[:, 1]).max() / twin.layout.element_length * c)
        rows.append({"grams": grams, "beta": round(beta, 5), "E_secant_Pa": secant_modulus(robot, beta, grams / 1000 * g),
                     "max_fibre_strain": round(strain, 6)})
    beta = np.array([r["beta"] for r in rows])
    e = np.array([r["E_secant_Pa"] for r in rows])
    ea, em = robot.backbone_youngs_modulus, robot.backbone_martensite_modulus
    return {"robot": robot.name, "material": material, "rows": rows,
            "transformation_start_strain": robot.niti_loading_start_stress / ea,
            "E_secant_range_Pa": [float(e.min()), float(e.max())],
            "fit": fit_piecewise(beta, e, ea, em),
            "paper": {"eq44": {"beta1": 0.1, "beta2": 0.9}, "eq46": {"beta1": 0.2, "beta2": 1.7}}}


def main(args) -> int:
    print(json.dumps(read_back(args.robot, args.material), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(script_main(sys.modules[__name__]))
