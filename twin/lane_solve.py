"""``mj_solveM`` for several right-hand sides at once, side by side in vector lanes, bit for bit.

MuJoCo's ``mj_solveLD`` solves x = (LᵀDL)⁻¹ y one vector after the other (qLD in the CSR layout of
``M_rownnz``/``M_rowadr``/``M_colind``, row i holding L(i, j<i) then D(i)):

    x ← L⁻ᵀ x:  for i = nv−1 … 1, if x_i ≠ 0:  x_j ← x_j − L_ij·x_i  over row i's columns j,
    x ← D⁻¹ x:  x_i ← x_i·(1/D_i),
    x ← L⁻¹ x:  for i = 0 … nv−1:  x_i ← x_i − s_i,  s_i = Σ_j L_ij·x_j over row i (d entries) as
                ``mju_dotSparse``: four partial sums p_k of the products j ≡ k (mod 4) of the
                first 4·⌊d/4⌋ (if d ≥ 4), s = (p_0 + p_2) + (p_1 + p_3), then s ← s + L_ij·x_j for
                the rest in order (from s = 0 if d < 4). Each p_k starts at its first product,
                as in MuJoCo's AVX build (the x86 wheels); a build without AVX starts it at
                0 + product, which differs only in the sign of an all-zero sum.

:func:`solve_lanes` takes the same operations in the same order for every vector, eight vectors
per pass as two 4-lane LLVM vectors (numba intrinsics per row: a multiply and a subtract or
add, never fused, so each lane is IEEE-754 bit for bit the scalar value); the skip of x_i = 0 is a
lane select (NaN ≠ 0, as in C). Layout: x (blocks, nv, 8), vector c in block c // 8, lane c % 8.
tests/test_lane_solve.py checks it against ``mujoco.mj_solveM`` bit for bit (signed zeros and
all-zero vectors included) on the twin's matrices and on a branched model with simple dofs.
"""

from __future__ import annotations

import numba
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["LANES", "solve_lanes"]

LANES = 8                                   # vectors per pass: two 256-bit vectors
_VEC = ir.VectorType(ir.DoubleType(), 4)
_HALVES = (0, 4)


def _pointer(context, builder, sig, args, k, offset):
    """Element pointer of array argument k at integer argument ``offset``, as a <4 x double>*."""
    data = context.make_array(sig.args[k])(context, builder, args[k]).data
    at = context.cast(builder, args[offset], sig.args[offset], types.intp)
    return data, at


def _load(builder, data, at, half):
    ptr = builder.gep(data, [builder.add(at, ir.Constant(at.type, half))])
    return builder.load(builder.bitcast(ptr, _VEC.as_pointer()), align=8)


def _store(builder, value, data, at, half):
    ptr = builder.gep(data, [builder.add(at, ir.Constant(at.type, half))])
    builder.store(value, builder.bitcast(ptr, _VEC.as_pointer()), align=8)


def _splat(builder, value):
    vec = ir.Constant(_VEC, ir.Undefined)
    for i in range(4):
        vec = builder.insert_element(vec, value, ir.Constant(ir.IntType(32), i))
    return vec


def _arrays_ok(*arrays) -> bool:
    return all(isinstance(a, types.Array) and a.dtype == types.float64 and a.layout == "C" for a in arrays)


class _Row:
    """The arguments (x, base, row, qld, colind, first, count) of a row intrinsic, in IR: the data
    pointer of x, the row's offset, and per entry adr of qld its value and its column's offset."""

    def __init__(self, context, builder, sig, args):
        self.builder, self.intp = builder, context.get_value_type(types.intp)
        self.data, self.at_row = _pointer(context, builder, sig, args, 0, 2)
        self.at_base = context.cast(builder, args[1], sig.args[1], types.intp)
        self.first = context.cast(builder, args[5], sig.args[5], types.intp)
        self.count = context.cast(builder, args[6], sig.args[6], types.intp)
        self.qld = context.make_array(sig.args[3])(context, builder, args[3]).data
        self.colind = context.make_array(sig.args[4])(context, builder, args[4]).data
        self._cast = lambda value: context.cast(builder, value, sig.args[4].dtype, types.intp)

    def entry(self, j):
        """(qld[first + j] splatted, the offset base + LANES·colind[first + j] of its column)."""
        b = self.builder
        adr = b.add(self.first, j)
        column = self._cast(b.load(b.gep(self.colind, [adr])))
        offset = b.add(self.at_base, b.mul(column, ir.Constant(self.intp, LANES)))
        return _splat(b, b.load(b.gep(self.qld, [adr]))), offset


def _row_ok(x, qld, colind) -> bool:
    return _arrays_ok(x, qld) and isinstance(colind, types.Array) and isinstance(colind.dtype, types.Integer)


@intrinsic
def _transpose_row(typingctx, x, base, src, qld, colind, start, count):
    """x ← L⁻ᵀ step of row i for 8 lanes: for adr in [start, start + count), j = colind[adr]:
    x[base + 8j + k] ← x_i,k ≠ 0 ? x[base + 8j + k] − qld[adr]·x_i,k : x[base + 8j + k],
    x_i = x[src : src + 8] (read once: row i is not among its own columns)."""
    if not _row_ok(x, qld, colind):
        return None
    sig = types.void(x, base, src, qld, colind, start, count)

    def codegen(context, builder, sig, args):
        row = _Row(context, builder, sig, args)
        zero = ir.Constant(_VEC, [0.0] * 4)
        xs = [_load(builder, row.data, row.at_row, half) for half in _HALVES]
        keep = [builder.fcmp_unordered("!=", v, zero) for v in xs]
        with cgutils.for_range(builder, row.count) as loop:
            s, at = row.entry(loop.index)
            for half, v, k in zip(_HALVES, xs, keep):
                xd = _load(builder, row.data, at, half)
                _store(builder, builder.select(k, builder.fsub(xd, builder.fmul(s, v)), xd), row.data, at, half)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _scale(typingctx, x, at, scale):
    """x[at:at+8] ← x[at+k]·scale."""
    if not _arrays_ok(x):
        return None
    sig = types.void(x, at, scale)

    def codegen(context, builder, sig, args):
        data, off = _pointer(context, builder, sig, args, 0, 1)
        s = _splat(builder, context.cast(builder, args[2], sig.args[2], types.float64))
        for half in _HALVES:
            _store(builder, builder.fmul(_load(builder, data, off, half), s), data, off, half)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _forward_row(typingctx, x, base, dst, qld, colind, adr, count):
    """x ← L⁻¹ step of row i for 8 lanes: x[dst + k] ← x[dst + k] − s_k, s = ``mju_dotSparse`` of
    qld[adr : adr + count] with x at columns colind[adr …] (four partial sums, then the rest)."""
    if not _row_ok(x, qld, colind):
        return None
    sig = types.void(x, base, dst, qld, colind, adr, count)

    def codegen(context, builder, sig, args):
        row = _Row(context, builder, sig, args)
        intp, count = row.intp, row.count
        four = ir.Constant(intp, 4)

        def product(j):                                  # (L_j · x_j) for both halves
            s, at = row.entry(j)
            return [builder.fmul(s, _load(builder, row.data, at, half)) for half in _HALVES]

        total = [cgutils.alloca_once_value(builder, ir.Constant(_VEC, [0.0] * 4)) for _ in _HALVES]
        done = cgutils.alloca_once_value(builder, ir.Constant(intp, 0))
        blocks = builder.sdiv(count, four)
        with builder.if_then(builder.icmp_signed(">=", count, four)):
            part = [[cgutils.alloca_once(builder, _VEC) for _ in _HALVES] for _ in range(4)]
            for k in range(4):
                for slot, value in zip(part[k], product(ir.Constant(intp, k))):
                    builder.store(value, slot)
            with cgutils.for_range(builder, builder.sub(blocks, ir.Constant(intp, 1))) as loop:
                j0 = builder.mul(builder.add(loop.index, ir.Constant(intp, 1)), four)
                for k in range(4):
                    for slot, value in zip(part[k], product(builder.add(j0, ir.Constant(intp, k)))):
                        builder.store(builder.fadd(builder.load(slot), value), slot)
            for h in range(len(_HALVES)):
                p = [builder.load(part[k][h]) for k in range(4)]
                builder.store(builder.fadd(builder.fadd(p[0], p[2]), builder.fadd(p[1], p[3])), total[h])
            builder.store(builder.mul(blocks, four), done)
        start = builder.load(done)
        with cgutils.for_range(builder, builder.sub(count, start)) as loop:
            for slot, value in zip(total, product(builder.add(start, loop.index))):
                builder.store(builder.fadd(builder.load(slot), value), slot)
        for half, slot in zip(_HALVES, total):
            value = builder.fsub(_load(builder, row.data, row.at_row, half), builder.load(slot))
            _store(builder, value, row.data, row.at_row, half)
        return context.get_dummy_value()

    return sig, codegen


@numba.njit(cache=True, _nrt=False)
def solve_lanes(x, qld, diag_inv, rownnz, rowadr, colind):
    """x ← (LᵀDL)⁻¹ x in place for every lane: x (blocks, nv, LANES) C order, qld (nM,), diag_inv
    (nv,) = data.qLD, data.qLDiagInv; rownnz, rowadr, colind = model.M_* (int arrays)."""
    nb, nv = x.shape[0], x.shape[1]
    flat = x.reshape(nb * nv * LANES)
    for b in range(nb):
        base = b * nv * LANES
        for i in range(nv - 1, 0, -1):                   # x ← L⁻ᵀ x
            if rownnz[i] > 1:
                _transpose_row(flat, base, base + i * LANES, qld, colind, rowadr[i], rownnz[i] - 1)
        for i in range(nv):                              # x ← D⁻¹ x
            _scale(flat, base + i * LANES, diag_inv[i])
        for i in range(nv):                              # x ← L⁻¹ x
            if rownnz[i] > 1:
                _forward_row(flat, base, base + i * LANES, qld, colind, rowadr[i], rownnz[i] - 1)
