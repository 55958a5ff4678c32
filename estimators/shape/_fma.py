"""Fused multiply-add (numba intrinsic) and the 3×3 products that round as the BLAS kernels.

numba's ``@`` on a 3×3 matrix or two 3-vectors calls BLAS (dgemm / ddot), ~0.1 µs of call
and allocation each; the SAFE rod makes ~40 such products per state. OpenBLAS forms each
entry as fused multiply-adds in ascending k, c = fma(a2, b2, fma(a1, b1, a0 b0)); written
out in that order here the products give the same numbers bit for bit on this project's
x86-64 OpenBLAS (its FMA kernels; verified by the x-push comparison), without the calls. Another
BLAS kernel may order or fuse differently: tests/test_shape_observer_kernel.py checks agreement
with ``@`` to the rounding bound of a k-term dot product, which holds for any order. A plain a0 b0 + a1 b1 + a2 b2
(numba does not contract it) would round differently.
"""

from __future__ import annotations

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

_D = ir.DoubleType()


@intrinsic
def fma(typingctx, a, b, c):
    """a b + c rounded once (llvm.fma.f64): float64."""
    if not all(isinstance(x, types.Float) for x in (a, b, c)):
        return None

    def codegen(context, builder, sig, args):
        fn = builder.module.declare_intrinsic("llvm.fma", [_D], ir.FunctionType(_D, [_D, _D, _D]))
        return builder.call(fn, [context.cast(builder, v, t, types.float64) for v, t in zip(args, sig.args)])

    return types.float64(types.float64, types.float64, types.float64), codegen


@numba.njit(cache=True, _nrt=False, inline="always")
def dot3(a0, a1, a2, b0, b1, b2):
    """a · b of two 3-vectors as BLAS ddot rounds it."""
    return fma(a2, b2, fma(a1, b1, a0 * b0))


@numba.njit(cache=True)
def matmul(a, b):
    """a (n, k) @ b (k, m) as OpenBLAS's small-matrix dgemm rounds it (any layout of a, b;
    checked against ``@`` for the filter's shapes, k <= 6): c_ij = fma(a_ik, b_kj, …).
    A single row or column (n or m = 1) is ``@`` itself (OpenBLAS hands it to dgemv, which
    rounds otherwise)."""
    n, k = a.shape
    m = b.shape[1]
    if n == 1 or m == 1:
        return a @ b
    out = np.empty((n, m))
    for i in range(n):
        for j in range(m):
            s = a[i, 0] * b[0, j]
            for l in range(1, k):
                s = fma(a[i, l], b[l, j], s)
            out[i, j] = s
    return out


@numba.njit(cache=True, _nrt=False)
def dot(a, b):
    """a · b (n,) as BLAS ddot rounds it for n <= 6 (ascending fused multiply-adds)."""
    s = a[0] * b[0]
    for l in range(1, a.shape[0]):
        s = fma(a[l], b[l], s)
    return s


@numba.njit(cache=True)
def matvec(a, v):
    """a (n, k) @ v (k,) as OpenBLAS's dgemv rounds it for a C-contiguous a with k = 2 or 3
    (y_i = fma(a_i0, v_0, a_i1 v_1), then fma(a_i2, v_2, ·); checked against ``@``); ``@``
    itself for any other a."""
    n, k = a.shape
    if not a.flags.c_contiguous or k < 2 or k > 3:
        return a @ v
    out = np.empty(n)
    for i in range(n):
        y = fma(a[i, 0], v[0], a[i, 1] * v[1])
        out[i] = fma(a[i, 2], v[2], y) if k == 3 else y
    return out
