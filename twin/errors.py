"""Divergence of the simulation: a MuJoCo warning or a non-finite state."""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["SimulationDiverged", "SettleTimeout", "warning_counts", "diagnose"]


class SimulationDiverged(RuntimeError):
    """The simulation blew up.

    Attributes:
        time: s, simulated time at the start of the failing step.
        joint: name of the offending joint (or "" if MuJoCo names none).
        warning: MuJoCo warning name, e.g. "mjWARN_BADQACC", or "non-finite state".
    """

    def __init__(self, time: float, joint: str, warning: str) -> None:
        self.time, self.joint, self.warning = float(time), joint, warning
        where = f"joint {joint!r}" if joint else "no joint named"
        super().__init__(f"simulation diverged at t = {self.time:.6f} s: {warning} ({where})")


class SettleTimeout(RuntimeError):
    """:meth:`twin.twin.Twin.settle` did not come to rest in time.

    Attributes:
        time: s, simulated time when it gave up.  max_time: s, the settle budget.
        speed: m/s, the largest backbone / weight speed then.
    """

    def __init__(self, time: float, max_time: float, speed: float) -> None:
        self.time, self.max_time, self.speed = float(time), float(max_time), float(speed)
        super().__init__(f"settle: not at rest after {self.max_time:g} s of simulated time "
                         f"(t = {self.time:.3f} s, speed {self.speed:.3g} m/s)")


def warning_counts(data: mujoco.MjData) -> np.ndarray:
    """(mjNWARNING,) how often each MuJoCo warning has fired (a copy of ``data.warning.number``)."""
    return data.warning.number.astype(np.int64)


def _joint_of_dof(model: mujoco.MjModel, dof: int) -> str:
    return model.joint(int(model.dof_jntid[dof])).name if 0 <= dof < model.nv else ""


def _joint_of_qpos(model: mujoco.MjModel, adr: int) -> str:
    if not 0 <= adr < model.nq:
        return ""
    jnt = int(np.searchsorted(model.jnt_qposadr, adr, side="right") - 1)
    return model.joint(jnt).name


def diagnose(model: mujoco.MjModel, data: mujoco.MjData, before: np.ndarray) -> tuple[str, str] | None:
    """(warning name, joint name) if a warning fired since ``before`` or the state is non-finite."""
    now = warning_counts(data)
    for i in np.flatnonzero(now > before):
        kind = mujoco.mjtWarning(int(i))
        info = int(data.warning[int(i)].lastinfo)
        if kind == mujoco.mjtWarning.mjWARN_BADQPOS:
            return kind.name, _joint_of_qpos(model, info)
        if kind in (mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC):
            return kind.name, _joint_of_dof(model, info)
        return kind.name, ""
    bad = np.flatnonzero(~np.isfinite(data.qvel))
    if bad.size:
        return "non-finite state", _joint_of_dof(model, int(bad[0]))
    return None
