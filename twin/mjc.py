"""MuJoCo's C functions as ctypes pointers, for compiled code that steps the model itself.

Called with the ``_address`` of an ``MjModel`` / ``MjData`` (and of numpy arrays for mjtNum*),
so compiled loops (numba) can run MuJoCo's step halves without returning to Python.
"""

from __future__ import annotations

import ctypes
import glob
import os

import mujoco

__all__ = ["STEP1", "STEP2", "FWD_ACTUATION", "FWD_ACCELERATION", "INTEGRATE_POS", "FACTOR_M", "SOLVE_M"]


def _library() -> ctypes.CDLL:
    names = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
    if not names:
        raise RuntimeError("libmujoco.so not found next to the mujoco package")
    return ctypes.CDLL(names[0])


_LIB = _library()
_P = ctypes.c_uint64                                     # pointers passed as integers
_MD = ctypes.CFUNCTYPE(None, _P, _P)
STEP1, STEP2 = _MD(("mj_step1", _LIB)), _MD(("mj_step2", _LIB))
FWD_ACTUATION, FWD_ACCELERATION = _MD(("mj_fwdActuation", _LIB)), _MD(("mj_fwdAcceleration", _LIB))
FACTOR_M = _MD(("mj_factorM", _LIB))
#: mj_integratePos(m, qpos*, qvel*, dt)
INTEGRATE_POS = ctypes.CFUNCTYPE(None, _P, _P, _P, ctypes.c_double)(("mj_integratePos", _LIB))
#: mj_solveM(m, d, x*, y*, n): x = M⁻¹ y for n rows, with the factor in d.qLD
SOLVE_M = ctypes.CFUNCTYPE(None, _P, _P, _P, _P, ctypes.c_int)(("mj_solveM", _LIB))
