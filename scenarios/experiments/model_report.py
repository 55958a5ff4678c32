"""``ctwin model``: the analytic static deflection under calibration weights on cable 1.

For weights of 100–1500 g (100 g steps, F1 = m g) hung on cable 1 and no external force,
prints β from the analytic model with constant Ea and with the paper's correction of E
(eq 44 for the 3-disc robot, eq 46 for the 7-disc robot, §4.1), the paper's identified
formula β = DC gain · F1 (eq 42: 32/30.456² for 3 discs, eq 43: 79.126/47.892² for 7 discs),
and marks the rows beyond the paper's validity limit β ≤ 0.2n (eq 6). Each β is a
continuation along the loading path (the previous solution starts the next solve).
"""

from __future__ import annotations

import json
import sys

import numpy as np

from estimators import AnalyticModel
from models import load_robot
from scenarios.cli.common import script_main

__all__ = ["COMMAND", "add_arguments", "main", "report"]

COMMAND = "model"  # the ctwin sub-command (scenarios.cli.registry)

# (numerator, ω_n) of the identified transfer functions G(s) = b/(s² + 2ζω s + ω²)
_IDENTIFIED = {3: (32.0, 30.456, "eq 42"), 7: (79.126, 47.892, "eq 43")}
_CORRECTION = {3: ("eq44", "eq 44: the paper's correction for the 3-disc robot without external force"),
               7: ("eq46", "eq 46: the correction the paper uses for the 7-disc robot (fitted with an "
                           "external force present; without one the paper finds constant E adequate)")}


def add_arguments(parser) -> None:
    parser.add_argument("--robot", default="paper-7disc", help="preset name or .toml path")
    parser.add_argument("--modulus", default="paper", choices=["paper", "constant", "eq44", "eq45", "eq46"],
                        help="correction law to compare with constant E (paper: eq44 for 3 discs, eq46 otherwise)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")


def _sweep(model, forces):
    q, out = None, []
    for f in forces:
        try:
            q = model.solve_static([f, 0.0, 0.0], q0=q)
            out.append(float(q[0]))
        except RuntimeError:
            out.append(None)
    return out


def report(robot: str = "paper-7disc", modulus: str = "paper") -> dict:
    """The table as a dict (JSON-ready); ValueError for an unknown robot or law."""
    params = load_robot(robot)
    n = params.n_discs
    if modulus == "paper":
        law, note = _CORRECTION.get(n, ("eq44" if n <= 3 else "eq46", ""))
        note = note or f"{law}: nearest paper robot by disc count (no correction published for {n} discs)"
    else:
        law, note = modulus, f"{modulus}: chosen with --modulus"
    masses = np.round(np.arange(1, 16) * 0.1, 10)
    forces = masses * 9.81
    const = _sweep(AnalyticModel(params), forces)
    corr = _sweep(AnalyticModel(params, modulus=law), forces)
    num, wn, eq = _IDENTIFIED.get(n, (None, None, None))
    gain = None if num is None else num / wn**2
    limit = round(params.validity_beta, 12)
    rows = []
    for m, f, b0, b1 in zip(masses, forces, const, corr):
        rows.append({
            "mass_kg": float(m), "force_N": float(f), "beta_constant_E": b0, "beta_corrected_E": b1,
            "beta_identified": None if gain is None else gain * float(f),
            "beyond_validity": any(b is not None and b > limit for b in (b0, b1)),
        })
    return {
        "robot": params.name, "n_discs": n, "validity_limit_beta": limit,
        "correction": law, "correction_note": note,
        "identified_formula": None if eq is None else f"{eq}: beta = {num}/{wn}^2 * F1",
        "identified_gain_rad_per_N": gain,
        "fitted_slope_constant_E_rad_per_N": float(np.polyfit(forces, const, 1)[0]) if None not in const else None,
        "rows": rows,
    }


def _fmt(x):
    return "     -" if x is None else f"{x:6.4f}"


def main(args) -> int:
    rep = report(args.robot, args.modulus)
    if args.json:
        print(json.dumps(rep, indent=2))
        return 0
    print(f"{rep['robot']}: static beta [rad] under weights on cable 1 (F1 = m g), no external force")
    print(f"correction: {rep['correction_note']}")
    if rep["identified_formula"]:
        print(f"identified: {rep['identified_formula']} ({rep['identified_gain_rad_per_N']:.5f} rad/N)")
    print(f"validity limit beta <= 0.2 n = {rep['validity_limit_beta']:.2f} rad ('*' = beyond)")
    print(f"{'mass g':>7} {'F1 N':>7} {'const E':>8} {rep['correction']:>8} {'formula':>8}")
    for r in rep["rows"]:
        print(f"{r['mass_kg'] * 1000:7.0f} {r['force_N']:7.3f} {_fmt(r['beta_constant_E']):>8} "
              f"{_fmt(r['beta_corrected_E']):>8} {_fmt(r['beta_identified']):>8}"
              f"{' *' if r['beyond_validity'] else ''}")
    return 0


if __name__ == "__main__":
    sys.exit(script_main(sys.modules[__name__]))
