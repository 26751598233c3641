"""Two LLVM-level helpers for the compiled kernels: a fused multiply-add and a stack buffer.

* :func:`fma` — ``llvm.fma.f64``, a·b + c rounded once. The controllers' 2×2 products are
  written with it so that they round exactly as the BLAS kernel numba used to call for
  ``A @ b`` (OpenBLAS's Haswell/SkylakeX dgemv: y_i = fma(a_i0, b_0, a_i1 b_1)), and now
  round the same on every machine, whatever BLAS it has.
* :func:`stack_buffer` — scratch space on the calling kernel's stack frame, so a kernel can
  keep per-sample intermediates (the fuzzy basis ξ) without a heap allocation per call.

The AFSMC's vector passes over its rule base are in :mod:`afsmc.lanes`.
"""

from __future__ import annotations

from typing import Any

import numba
from llvmlite import ir
from numba.core import cgutils, types
from numba.core.errors import TypingError
from numba.extending import intrinsic
from numba.np.arrayobj import populate_array

__all__ = ["borrowed", "fma", "stack_buffer"]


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


@intrinsic
def _borrowed(typingctx: Any, array: Any) -> Any:
    if not isinstance(array, types.Array):
        raise TypingError(f"borrowed: got {array}, expected an array")

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        source = context.make_array(array)(context, builder, value=args[0])
        view = context.make_array(array)(context, builder)
        populate_array(
            view,
            data=source.data,
            shape=source.shape,
            strides=source.strides,
            itemsize=source.itemsize,
            meminfo=None,
        )
        return view._getvalue()

    return array(array), codegen


@numba.njit(inline="always")
def borrowed(array: Any) -> Any:
    """The same array without its reference count: a view that numba does not count.

    numba counts references to every array a function holds; in a kernel with many branches
    it cannot prove the counts balance and keeps an atomic increment and decrement per array
    argument and view, each a full memory barrier (tens of them per call, measured as a
    large share of a sample of the AFSMC). A kernel rebinds its arguments to borrowed views
    on entry: the caller keeps the arrays alive for the whole call. Never return or store a
    borrowed view. Only callable from compiled code.
    """
    return _borrowed(array)  # type: ignore[call-arg]
