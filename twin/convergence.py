"""Convergence of the twin's statics in the number of elements per section, k.

``python -m twin.convergence`` prints the markdown table of docs/twin.md: the settled β and
tip position under a hanging weight on cable 1, under a small tip force and under a 3D tip
wrench (force and moment, bending in two planes and twist), for each k, and their change
against the finest k. Errors fall like 1/N² (N = n·k elements, midpoint chain, ball joints).
"""

from __future__ import annotations

import argparse

import numpy as np

from .twin import Twin

__all__ = ["static_pose", "convergence_study", "main"]


#: 3D tip wrench of the study, [N, N·m], base frame.
WRENCH_3D = (0.3, -0.2, 0.1, 0.02, 0.01, 0.02)


def static_pose(robot: str, k: int, *, mass: float = 0.0, tip_force: float = 0.0,
                tip_wrench=None) -> tuple[float, np.ndarray]:
    """(β rad, tip (3,) m) at rest with ``mass`` kg on cable 1 and ``tip_force`` N along +x
    (or the (6,) ``tip_wrench`` [N, N·m], base frame, if given)."""
    twin = Twin.from_robot(robot, elements_per_section=k, hanging_masses=(mass, 0.0, 0.0))
    twin.set_tip_wrench([tip_force, 0, 0, 0, 0, 0] if tip_wrench is None else tip_wrench)
    twin.settle()
    truth = twin.truth()
    return float(truth.q[0]), truth.tip_position


def convergence_study(robot: str, ks=(1, 2, 3, 4, 6, 8), *, masses=(0.5, 1.5), tip_force: float = 0.02) -> list[dict]:
    """Rows {k, load, beta, tip, d_beta (relative to the finest k), d_tip (m, to the finest k)}."""
    rows, ks = [], sorted(ks)
    loads = [("cable 1: %.1f kg" % m, {"mass": m}) for m in masses] + [
        ("tip: %.2f N" % tip_force, {"tip_force": tip_force}), ("tip: 3D wrench", {"tip_wrench": WRENCH_3D})]
    for label, kw in loads:
        poses = [static_pose(robot, k, **kw) for k in ks]
        b_ref, p_ref = poses[-1]
        for k, (b, p) in zip(ks, poses):
            rows.append({"k": k, "load": label, "beta": b, "tip": p, "d_beta": b / b_ref - 1.0,
                         "d_tip": float(np.linalg.norm(p - p_ref))})
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robot", nargs="*", default=["paper-7disc", "paper-3disc"])
    parser.add_argument("--ks", default="1,2,3,4,6,8", help="comma-separated k values")
    args = parser.parse_args(argv)
    ks = [int(x) for x in args.ks.split(",")]
    for robot in args.robot:
        n = Twin.from_robot(robot, elements_per_section=1).robot.n_sections
        print(f"\n{robot} (n = {n}); reference: k = {max(ks)}\n")
        print("| load | k | N | β [rad] | β − β_ref [%] | tip x [mm] | tip z [mm] | |tip − tip_ref| [µm] |")
        print("|---|---|---|---|---|---|---|---|")
        for row in convergence_study(robot, ks):
            print(f"| {row['load']} | {row['k']} | {n * row['k']} | {row['beta']:.5f} | {100 * row['d_beta']:+.3f} "
                  f"| {1e3 * row['tip'][0]:.3f} | {1e3 * row['tip'][2]:.3f} | {1e6 * row['d_tip']:.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
