"""LLVM-level helpers for the compiled kernels and the loop that calls them.

* :func:`fma` — ``llvm.fma.f64``, a·b + c rounded once. The controllers' 2×2 products are
  written with it so that they round exactly as the BLAS kernel numba used to call for
  ``A @ b`` (OpenBLAS's Haswell/SkylakeX dgemv: y_i = fma(a_i0, b_0, a_i1 b_1)), and now
  round the same on every machine, whatever BLAS it has.
* :func:`stack_buffer` — scratch space on the calling kernel's stack frame, so a kernel can
  keep per-sample intermediates (the fuzzy basis ξ) without a heap allocation per call.
* :func:`borrowed` — an array argument as a view without a reference count.
* :func:`function_addresses` and :func:`function_maker` — a compiled function passed to a
  compiled loop as three integers (its addresses, looked up once per process) instead of as
  the function: numba looks the addresses up again at every call that receives a function
  (about 0.1 ms each, twice per simulation), and the loop rebuilds the same first-class
  function from them.
* :func:`compiled_for` — what ``@njit(signature)`` does at decoration (compile for that one
  signature, allow no other), deferred to the first use: a large function compiles when it
  is needed, not when its module is imported (so that it can be compiled alongside others,
  :func:`study.run.backends.compile_in_parallel`).

The AFSMC's vector passes over its rule base are in :mod:`afsmc.lanes`.
"""

from __future__ import annotations

import functools
import os
import tempfile
from collections.abc import Callable
from typing import Any

import numba
from llvmlite import ir
from numba.core import cgutils, types
from numba.core.errors import TypingError
from numba.experimental.function_type import _get_jit_address, _get_wrapper_address
from numba.extending import intrinsic
from numba.np.arrayobj import populate_array

__all__ = [
    "borrowed",
    "cache_writable",
    "compiled_for",
    "fma",
    "function_addresses",
    "function_maker",
    "stack_buffer",
]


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


@functools.cache
def function_addresses(function: Any, signature: Any) -> tuple[int, int, int]:
    """The addresses numba unboxes a first-class function of ``signature`` to, once.

    Parameters
    ----------
    function : Dispatcher or object with ``__wrapper_address__``
        A compiled function (a kernel, a plant's derivative); compiled for ``signature`` here
        if it is not yet. Kept alive by the cache, so its address stays valid.
    signature : numba Signature
        The first-class function type's signature.

    Returns
    -------
    tuple of int
        (C wrapper, the Python object, the numba-convention entry or 0): exactly the fields
        numba fills when it unboxes ``function`` as ``FunctionType(signature)``, so a call
        through :func:`function_maker`'s rebuilt function takes the same path (the numba
        entry, with exceptions propagated; the C wrapper only for an object without one).
    """
    return (
        int(_get_wrapper_address(function, signature)),
        id(function),
        int(_get_jit_address(function, signature)),
    )


def function_maker(signature: Any) -> Callable[..., Any]:
    """A compiled-only ``make(c_addr, py_addr, jit_addr)`` → ``FunctionType(signature)``.

    The inverse of :func:`function_addresses`: the struct numba's unboxing would build from
    the function object, built from the three integers. Only callable from compiled code.

    Parameters
    ----------
    signature : numba Signature
        The first-class function type's signature (as given to :func:`function_addresses`).

    Returns
    -------
    callable
        A numba intrinsic ``make(c_addr, py_addr, jit_addr)``: given the three addresses as
        integers, it returns the ``FunctionType(signature)`` value they describe (a typing
        error when an argument is not an integer).
    """
    ftype = types.FunctionType(signature)

    @intrinsic
    def make(typingctx: Any, c_addr: Any, py_addr: Any, jit_addr: Any) -> Any:
        if not all(isinstance(a, types.Integer) for a in (c_addr, py_addr, jit_addr)):
            raise TypingError(
                f"function_maker: got ({c_addr}, {py_addr}, {jit_addr}), expected ints"
            )

        def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
            function = cgutils.create_struct_proxy(ftype)(context, builder)
            pointer = context.get_value_type(types.voidptr)
            function.c_addr = builder.inttoptr(args[0], pointer)
            function.py_addr = builder.inttoptr(args[1], pointer)
            function.jit_addr = builder.inttoptr(args[2], pointer)
            return function._getvalue()

        return ftype(c_addr, py_addr, jit_addr), codegen

    return make


def compiled_for(dispatcher: Any, signature: Any) -> Any:
    """``dispatcher`` compiled for ``signature`` alone, as ``@njit(signature)`` would make it.

    The first call compiles it for ``signature`` (or loads it from numba's disk cache, with
    ``cache=True``) and disables any further compilation, exactly what numba does at
    decoration when given a signature; later calls only return it. The compiled code, its
    cache entry and the calls it accepts are those of the decorated-with-signature function:
    only the moment of compilation moves, from the import of its module to its first use.

    Parameters
    ----------
    dispatcher : numba Dispatcher
        A function decorated with ``@numba.njit`` *without* a signature.
    signature : numba Signature
        The one signature it is to have (with its return type).

    Returns
    -------
    Dispatcher
        ``dispatcher`` itself, compiled: a call with arguments of other types raises
        ``TypeError``, as it would for ``@njit(signature)``.
    """
    # numba's private flag; without it (another numba) compile() of a compiled signature
    # only returns it, so calling both again is harmless
    if getattr(dispatcher, "_can_compile", True):
        dispatcher.compile(signature)
        dispatcher.disable_compile()
    return dispatcher


def cache_writable(dispatcher: Any) -> bool:
    """Whether numba can write ``dispatcher``'s compiled code to its disk cache.

    Parameters
    ----------
    dispatcher : numba Dispatcher
        A function decorated with ``cache=True`` (any other has no disk cache).

    Returns
    -------
    bool
        True if the folder numba chose for its cache (``NUMBA_CACHE_DIR``, or the fallback
        numba took when that one could not be used) accepts a new file now.
    """
    path = getattr(getattr(dispatcher, "_cache", None), "_cache_path", None)
    if path is None:
        return False
    try:
        os.makedirs(path, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError:
        return False
    return True
