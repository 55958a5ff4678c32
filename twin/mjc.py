"""MuJoCo's C functions by address, for compiled code that steps the model itself.

The functions are looked up once in ``libmujoco`` (ctypes) and handed to compiled loops (numba)
as plain integer addresses; :func:`call_md`, :func:`call_integrate` and :func:`call_solve` call
the function at such an address from compiled code, with the ``_address`` of an ``MjModel`` /
``MjData`` (and of numpy arrays for mjtNum*). An integer argument costs the loop's dispatch
nothing, where a ctypes function object is converted on every call (~2.5 µs each).
"""

from __future__ import annotations

import ctypes
import glob
import os

import mujoco
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

__all__ = ["STEP1", "STEP2", "FWD_ACTUATION", "FWD_ACCELERATION", "INTEGRATE_POS", "FACTOR_M", "SOLVE_M",
           "KINEMATICS", "SENSOR_POS", "COM_POS", "TENDON", "QUAT2MAT", "SET_STATE", "GET_STATE", "STATE_TIME",
           "call_md", "call_integrate", "call_solve", "call_state"]


def _library() -> ctypes.CDLL:
    names = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
    if not names:
        raise RuntimeError("libmujoco.so not found next to the mujoco package")
    return ctypes.CDLL(names[0])


_LIB = _library()


def _address(name: str) -> int:
    return int(ctypes.cast(getattr(_LIB, name), ctypes.c_void_p).value)


#: void f(const mjModel*, mjData*): mj_step1, mj_step2, mj_fwdActuation, mj_fwdAcceleration, mj_factorM
STEP1, STEP2 = _address("mj_step1"), _address("mj_step2")
FWD_ACTUATION, FWD_ACCELERATION = _address("mj_fwdActuation"), _address("mj_fwdAcceleration")
FACTOR_M = _address("mj_factorM")
#: mj_integratePos(m, qpos*, qvel*, dt)
INTEGRATE_POS = _address("mj_integratePos")
#: mj_solveM(m, d, x*, y*, n): x = M⁻¹ y for n rows, with the factor in d.qLD
SOLVE_M = _address("mj_solveM")
#: void f(const mjModel*, mjData*): mj_kinematics, mj_sensorPos (the pose readouts); mj_comPos, mj_tendon (the
#: position stages that bring the tendons to a posed readout copy)
KINEMATICS, SENSOR_POS = _address("mj_kinematics"), _address("mj_sensorPos")
COM_POS, TENDON = _address("mj_comPos"), _address("mj_tendon")
#: mju_quat2Mat(mjtNum res[9], const mjtNum quat[4]): two pointers, called through :func:`call_md`
QUAT2MAT = _address("mju_quat2Mat")
#: mj_setState(m, d, const mjtNum* state, int sig), mj_getState(m, d, mjtNum* state, int sig) (both through
#: :func:`call_state`); STATE_TIME: the signature of d->time alone
SET_STATE, GET_STATE = _address("mj_setState"), _address("mj_getState")
STATE_TIME = int(mujoco.mjtState.mjSTATE_TIME)

_P = types.uint64                                        # pointers as integers


def _integers(*tys) -> bool:
    return all(isinstance(t, types.Integer) for t in tys)


def _emit(context, builder, sig, args, params) -> None:
    """Call the void C function at address args[0] with args[1:] cast to the numba types ``params``."""
    fnty = ir.FunctionType(ir.VoidType(), [context.get_value_type(t) for t in params])
    values = [context.cast(builder, v, t, p) for v, t, p in zip(args[1:], sig.args[1:], params)]
    fn = builder.inttoptr(context.cast(builder, args[0], sig.args[0], _P), fnty.as_pointer())
    builder.call(fn, values)


@intrinsic
def call_md(typingctx, f, m, d):
    """f(m, d) for the C function at address ``f``: void (const mjModel*, mjData*)."""
    if not _integers(f, m, d):
        return None

    def codegen(context, builder, sig, args):
        _emit(context, builder, sig, args, (_P, _P))
        return context.get_dummy_value()

    return types.none(f, m, d), codegen


@intrinsic
def call_integrate(typingctx, f, m, qpos, qvel, dt):
    """mj_integratePos at address ``f``: (const mjModel*, mjtNum* qpos, const mjtNum* qvel, mjtNum dt)."""
    if not (_integers(f, m, qpos, qvel) and isinstance(dt, types.Float)):
        return None

    def codegen(context, builder, sig, args):
        _emit(context, builder, sig, args, (_P, _P, _P, types.float64))
        return context.get_dummy_value()

    return types.none(f, m, qpos, qvel, dt), codegen


@intrinsic
def call_solve(typingctx, f, m, d, x, y, n):
    """mj_solveM at address ``f``: (const mjModel*, mjData*, mjtNum* x, const mjtNum* y, int n)."""
    if not _integers(f, m, d, x, y, n):
        return None

    def codegen(context, builder, sig, args):
        _emit(context, builder, sig, args, (_P, _P, _P, _P, types.int32))
        return context.get_dummy_value()

    return types.none(f, m, d, x, y, n), codegen


@intrinsic
def call_state(typingctx, f, m, d, x, sig):
    """mj_setState or mj_getState at address ``f``: (const mjModel*, mjData*, mjtNum* state, int sig)."""
    if not _integers(f, m, d, x, sig):
        return None

    def codegen(context, builder, sig_, args):
        _emit(context, builder, sig_, args, (_P, _P, _P, types.int32))
        return context.get_dummy_value()

    return types.none(f, m, d, x, sig), codegen
