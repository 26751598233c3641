"""Two LLVM-level helpers for the compiled kernels: a fused multiply-add and a stack buffer.

* :func:`fma` — ``llvm.fma.f64``, a·b + c rounded once. The controllers' 2×2 products are
  written with it so that they round exactly as the BLAS kernel numba used to call for
  ``A @ b`` (OpenBLAS's Haswell/SkylakeX dgemv: y_i = fma(a_i0, b_0, a_i1 b_1)), and now
  round the same on every machine, whatever BLAS it has.
* :func:`stack_buffer` — scratch space on the calling kernel's stack frame, so a kernel can
  keep per-sample intermediates (the fuzzy basis ξ) without a heap allocation per call.
* :func:`lane_sums_of_squared_differences` — eight interleaved partial sums of (a − b)² as
  explicit 8-wide vector operations, in the order the scalar eight-accumulator loop uses.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.core.errors import TypingError
from numba.extending import intrinsic

__all__ = ["fma", "lane_sums_of_squared_differences", "stack_buffer"]


@intrinsic
def fma(typingctx: Any, a: Any, b: Any, c: Any) -> Any:
    """a·b + c with a single rounding (IEEE 754 fusedMultiplyAdd), float64 only."""
    if not all(t == types.float64 for t in (a, b, c)):
        raise TypingError(f"fma: got ({a}, {b}, {c}), expected three float64")

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        double = ir.DoubleType()
        signature_ir = ir.FunctionType(double, [double, double, double])
        function = cgutils.get_or_insert_function(builder.module, signature_ir, "llvm.fma.f64")
        return builder.call(function, args)

    return types.float64(types.float64, types.float64, types.float64), codegen


@intrinsic(prefer_literal=True)
def _stack_pointer(typingctx: Any, size: Any) -> Any:
    if not isinstance(size, types.IntegerLiteral) or size.literal_value < 1:
        raise TypingError(f"stack_buffer: got size {size}, expected a literal integer ≥ 1")
    count = size.literal_value

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        # alloca_once puts the allocation in the function's entry block: one per call
        return cgutils.alloca_once(builder, ir.DoubleType(), size=count)

    return types.CPointer(types.float64)(size), codegen


@numba.njit(inline="always")
def stack_buffer(size: int) -> Any:
    """A float64 array of ``size`` (a compile-time constant) on the caller's stack frame.

    The contents start undefined and the array dies when the calling kernel returns: never
    return it or store it. Only callable from compiled code.
    """
    return numba.carray(_stack_pointer(size), (size,))  # type: ignore[call-arg]


_LANES = 8


@intrinsic
def _lane_sums(typingctx: Any, a: Any, a_at: Any, b: Any, b_at: Any, blocks: Any) -> Any:
    array = types.Array(types.float64, 1, "C")
    if not (a == array and b == array):
        raise TypingError(f"lane sums: got {a} and {b}, expected contiguous float64 arrays")
    result = types.UniTuple(types.float64, _LANES)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        vector = ir.VectorType(ir.DoubleType(), _LANES)
        index = context.get_value_type(types.intp)
        a_data = context.make_array(signature.args[0])(context, builder, args[0]).data
        b_data = context.make_array(signature.args[2])(context, builder, args[2]).data
        a_at_ = context.cast(builder, args[1], signature.args[1], types.intp)
        b_at_ = context.cast(builder, args[3], signature.args[3], types.intp)
        a_base = builder.gep(a_data, [a_at_])
        b_base = builder.gep(b_data, [b_at_])
        total = cgutils.alloca_once_value(builder, ir.Constant(vector, [0.0] * _LANES))
        count = context.cast(builder, args[4], signature.args[4], types.intp)
        with cgutils.for_range(builder, count) as loop:
            offset = builder.mul(loop.index, ir.Constant(index, _LANES))
            pa = builder.bitcast(builder.gep(a_base, [offset]), vector.as_pointer())
            pb = builder.bitcast(builder.gep(b_base, [offset]), vector.as_pointer())
            d = builder.fsub(builder.load(pa, align=8), builder.load(pb, align=8))
            builder.store(builder.fadd(builder.load(total), builder.fmul(d, d)), total)
        sums = builder.load(total)
        lanes = [
            builder.extract_element(sums, ir.Constant(ir.IntType(32), j)) for j in range(_LANES)
        ]
        return context.make_tuple(builder, result, lanes)

    return result(a, a_at, b, b_at, blocks), codegen


Lanes = tuple[float, float, float, float, float, float, float, float]


@numba.njit(inline="always")
def lane_sums_of_squared_differences(
    a: np.ndarray, a_at: int, b: np.ndarray, b_at: int, blocks: int
) -> Lanes:
    """Eight partial sums S_j = Σ_q (a[a_at + 8q + j] − b[b_at + 8q + j])², q < blocks.

    Lane j adds its terms in the order of q, each difference, square and sum rounded as in
    scalar code: the same numbers as an eight-accumulator scalar loop, computed as one 8-wide
    vector operation per block (LLVM does not vectorise such a loop by itself). Only callable
    from compiled code; a and b must be contiguous float64 arrays.
    """
    return _lane_sums(a, a_at, b, b_at, blocks)  # type: ignore[call-arg]
