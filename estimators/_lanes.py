"""Horner chains side by side as LLVM vector instructions (a numba intrinsic).

The σ-integral forms below the switch are n_forms Taylor polynomials in x², evaluated by
Horner's rule a_j ← a_j x² + c[k, j] (k = n_terms − 1 … 0, a_j = 0 at the start). Written as
scalars, numba emits 2 n_forms n_terms scalar operations (LLVM's loop vectoriser does not pack
independent scalar chains, and numba runs no SLP vectoriser). :func:`horner_lanes` emits the
same chains as vector multiplies and adds over the forms (blocks of 4, 2, 1 lanes): lane by
lane the same IEEE-754 multiply and add in the same order, without contraction into fused
multiply-adds (LLVM contracts only under fast-math flags, which are not set), so every value
is bit for bit the scalar one (tests/test_rhs_pieces.py: against Horner's rule in Python
floats). 256-bit vectors at most: with 512-bit ones the forms alone ran 2.6× faster, but the
RK4 loop around them 10 % slower (the core's lower clock for 512-bit arithmetic); with 256-bit
ones the nine segment forms take ~17 instead of ~45 ns and the RK4 step ~8 % less.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["horner_lanes"]

_DOUBLE = ir.DoubleType()


def _chunks(n: int) -> list[tuple[int, int]]:
    """(first lane, width) blocks of 4, 2, 1 lanes covering n lanes."""
    out, at = [], 0
    for width in (4, 2, 1):
        while n - at >= width:
            out.append((at, width))
            at += width
    return out


@intrinsic(prefer_literal=True)
def horner_lanes(typingctx, coef, start, n_terms, x2, lanes):
    """(Σ_k coef[start + lanes·k + j] x2^k for j < lanes), a ``lanes``-tuple of float64 by
    Horner's rule from k = n_terms − 1 down to 0 starting at 0; coef: float64 array (C order),
    start, n_terms: integers (no bounds check), lanes: a literal integer."""
    if not isinstance(lanes, types.IntegerLiteral) or coef.dtype != types.float64 or coef.layout != "C":
        return None
    n = lanes.literal_value
    sig = types.UniTuple(types.float64, n)(coef, start, n_terms, x2, lanes)

    def codegen(context, builder, signature, args):
        data = context.make_array(signature.args[0])(context, builder, args[0]).data
        intp = context.get_value_type(types.intp)
        first = context.cast(builder, args[1], signature.args[1], types.intp)
        count = context.cast(builder, args[2], signature.args[2], types.intp)
        x2v = context.cast(builder, args[3], signature.args[3], types.float64)
        blocks = _chunks(n)
        slots, splats = [], []
        for _, width in blocks:
            vec = ir.VectorType(_DOUBLE, width)
            slot = cgutils.alloca_once(builder, vec)
            builder.store(ir.Constant(vec, [0.0] * width), slot)
            slots.append(slot)
            splat = ir.Constant(vec, ir.Undefined)
            for i in range(width):
                splat = builder.insert_element(splat, x2v, ir.Constant(ir.IntType(32), i))
            splats.append(splat)
        with cgutils.for_range(builder, count) as loop:  # k = n_terms − 1 − i
            k = builder.sub(builder.sub(count, ir.Constant(intp, 1)), loop.index)
            row = builder.add(first, builder.mul(k, ir.Constant(intp, n)))
            for (at, width), slot, splat in zip(blocks, slots, splats):
                ptr = builder.gep(data, [builder.add(row, ir.Constant(intp, at))])
                c = builder.load(builder.bitcast(ptr, ir.VectorType(_DOUBLE, width).as_pointer()), align=8)
                builder.store(builder.fadd(builder.fmul(builder.load(slot), splat), c), slot)
        values = []
        for (_, width), slot in zip(blocks, slots):
            acc = builder.load(slot)
            values += [builder.extract_element(acc, ir.Constant(ir.IntType(32), i)) for i in range(width)]
        return context.make_tuple(builder, signature.return_type, values)

    return sig, codegen
