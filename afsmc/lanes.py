"""The AFSMC's two passes over its rule base as explicit 8-wide vector operations.

* :func:`lane_dot_rows` — several dot products with one vector (f̂ = θᵀξ, Ĝ = wᵀξ) in one pass;
* :func:`project_rows` — several projected steps in place (eqs. 24–25 with the projection of
  eqs. 20–21) and each row's squared distance to its initial value, one pass per row (six
  rows in one pass would need more vector registers than x86-64 has: their sums and
  constants spilled to the stack and back every block), with the tests of a zero step and of
  a zero reference taken once per row instead of once per block.

Every sum runs in eight interleaved lanes (lane j holds the terms 8q + j; the last, partial
block is zero-padded and read and written through masked loads and stores, so nothing past a
row's end is touched), reduced as ((S0 + S1) + (S2 + S3)) + ((S4 + S5) + (S6 + S7)). The
order is written here in LLVM IR, without fast-math flags, so it is the same on every machine
whatever its vector width (LLVM does not vectorise such sums by itself, and letting it
reassociate would make the order depend on the CPU). Only callable from compiled code.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numba
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.core.errors import TypingError
from numba.extending import intrinsic

__all__ = ["lane_dot_rows", "project_rows"]

_LANES = 8
"""Width of every lane sum below: lane j holds the terms 8q + j, added in the order of q."""


def _lane_vector() -> ir.VectorType:
    return ir.VectorType(ir.DoubleType(), _LANES)


def _literal_rows(name: str, rows: Any) -> int:
    if not isinstance(rows, types.IntegerLiteral) or rows.literal_value < 1:
        raise TypingError(f"{name}: got rows {rows}, expected a literal integer ≥ 1")
    return int(rows.literal_value)


def _check_arrays(name: str, *arrays: Any) -> None:
    array = types.Array(types.float64, 1, "C")
    if not all(a == array for a in arrays):
        raise TypingError(f"{name}: got {arrays}, expected contiguous float64 arrays")


def _base(context: Any, builder: Any, signature: Any, args: Any, i: int, at: int) -> Any:
    """Pointer to element args[at] of the array args[i]."""
    data = context.make_array(signature.args[i])(context, builder, args[i]).data
    offset = context.cast(builder, args[at], signature.args[at], types.intp)
    return builder.gep(data, [offset])


def _vector_at(builder: Any, base: Any, offset: Any) -> Any:
    return builder.bitcast(builder.gep(base, [offset]), _lane_vector().as_pointer())


def _reduce_lanes(builder: Any, vector: Any) -> Any:
    """((S0 + S1) + (S2 + S3)) + ((S4 + S5) + (S6 + S7)) of an 8-lane vector."""
    lane = [builder.extract_element(vector, ir.Constant(ir.IntType(32), j)) for j in range(8)]
    low = builder.fadd(builder.fadd(lane[0], lane[1]), builder.fadd(lane[2], lane[3]))
    high = builder.fadd(builder.fadd(lane[4], lane[5]), builder.fadd(lane[6], lane[7]))
    return builder.fadd(low, high)


def _splat(builder: Any, value: Any) -> Any:
    vector = _lane_vector()
    undef = ir.Constant(vector, ir.Undefined)
    inserted = builder.insert_element(undef, value, ir.Constant(ir.IntType(32), 0))
    return builder.shuffle_vector(
        inserted, undef, ir.Constant(ir.VectorType(ir.IntType(32), 8), [0] * 8)
    )


def _masked(builder: Any, name: str, signature: tuple[Any, list[Any]]) -> Any:
    returns, arguments = signature
    function_type = ir.FunctionType(returns, arguments)
    return cgutils.get_or_insert_function(builder.module, function_type, name)


class _Blocks:
    """The loop over the full 8-element blocks, then one masked block for the remainder."""

    def __init__(self, context: Any, builder: Any, count: Any) -> None:
        self.context, self.builder = context, builder
        index = context.get_value_type(types.intp)
        self.index = index
        self.full = builder.lshr(count, ir.Constant(index, 3))
        self.rest = builder.and_(count, ir.Constant(index, _LANES - 1))
        self.tail_at = builder.shl(self.full, ir.Constant(index, 3))
        lanes = ir.Constant(ir.VectorType(index, _LANES), list(range(_LANES)))
        bound = builder.insert_element(
            ir.Constant(ir.VectorType(index, _LANES), ir.Undefined),
            self.rest,
            ir.Constant(ir.IntType(32), 0),
        )
        bound = builder.shuffle_vector(
            bound,
            ir.Constant(ir.VectorType(index, _LANES), ir.Undefined),
            ir.Constant(ir.VectorType(ir.IntType(32), _LANES), [0] * _LANES),
        )
        self.mask = builder.icmp_signed("<", lanes, bound)
        vector = _lane_vector()
        pointer = ir.PointerType()
        mask_type = ir.VectorType(ir.IntType(1), _LANES)
        self._load = _masked(
            builder,
            "llvm.masked.load.v8f64.p0",
            (vector, [pointer, ir.IntType(32), mask_type, vector]),
        )
        self._store = _masked(
            builder,
            "llvm.masked.store.v8f64.p0",
            (ir.VoidType(), [vector, pointer, ir.IntType(32), mask_type]),
        )

    def load(self, base: Any, offset: Any, masked: bool) -> Any:
        pointer = _vector_at(self.builder, base, offset)
        if not masked:
            return self.builder.load(pointer, align=8)
        zero = ir.Constant(_lane_vector(), [0.0] * _LANES)
        return self.builder.call(
            self._load, [pointer, ir.Constant(ir.IntType(32), 8), self.mask, zero]
        )

    def store(self, value: Any, base: Any, offset: Any, masked: bool) -> None:
        pointer = _vector_at(self.builder, base, offset)
        if not masked:
            self.builder.store(value, pointer, align=8)
        else:
            self.builder.call(
                self._store, [value, pointer, ir.Constant(ir.IntType(32), 8), self.mask]
            )

    def run(self, body: Any, backward: bool = False) -> None:
        """body(offset, masked) for every full block, then for the remainder if any.

        ``backward``: the remainder first, then the full blocks from the last to the first.
        """
        builder = self.builder
        has_rest = builder.icmp_signed(">", self.rest, ir.Constant(self.index, 0))
        if backward:
            with builder.if_then(has_rest, likely=True):
                body(self.tail_at, True)
        with cgutils.for_range(builder, self.full) as loop:
            block = loop.index
            if backward:
                block = builder.sub(builder.sub(self.full, ir.Constant(self.index, 1)), block)
            body(builder.mul(block, ir.Constant(self.index, _LANES)), False)
        if not backward:
            with builder.if_then(has_rest, likely=True):
                body(self.tail_at, True)


@intrinsic(prefer_literal=True)
def _row_dots(typingctx: Any, v: Any, a: Any, a_at: Any, stride: Any, rows: Any, count: Any) -> Any:
    _check_arrays("lane_dot_rows", v, a)
    count_rows = _literal_rows("lane_dot_rows", rows)
    result = types.UniTuple(types.float64, count_rows)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        index = context.get_value_type(types.intp)
        v_data = context.make_array(signature.args[0])(context, builder, args[0]).data
        a_base = _base(context, builder, signature, args, 1, 2)
        step = context.cast(builder, args[3], signature.args[3], types.intp)
        row_base = [
            builder.gep(a_base, [builder.mul(step, ir.Constant(index, r))])
            for r in range(count_rows)
        ]
        zero = ir.Constant(_lane_vector(), [0.0] * _LANES)
        totals = [cgutils.alloca_once_value(builder, zero) for _ in range(count_rows)]
        blocks = _Blocks(
            context, builder, context.cast(builder, args[5], signature.args[5], types.intp)
        )

        def body(offset: Any, masked: bool) -> None:
            x = blocks.load(v_data, offset, masked)
            for base, total in zip(row_base, totals, strict=True):
                y = blocks.load(base, offset, masked)
                builder.store(builder.fadd(builder.load(total), builder.fmul(y, x)), total)

        blocks.run(body)
        sums = [_reduce_lanes(builder, builder.load(total)) for total in totals]
        return context.make_tuple(builder, result, sums)

    return result(v, a, a_at, stride, rows, count), codegen


@numba.njit(inline="always")
def lane_dot_rows(
    v: np.ndarray, a: np.ndarray, a_at: int, stride: int, rows: int, count: int
) -> tuple[float, ...]:
    """Row r's dot product Σ_i a[a_at + r·stride + i] v[i] over i < count, for every r < rows.

    Each row's terms go to eight lanes, lane j holding i = 8q + j in the order of q (each
    product and sum rounded as in scalar code; the last, partial block zero-padded), reduced as
    ((S0 + S1) + (S2 + S3)) + ((S4 + S5) + (S6 + S7)): an order fixed here, the same on every
    machine, computed as one 8-wide vector multiply and add per row and block, every row in
    the same pass over ``v`` (no fast-math flag: LLVM keeps every rounding). ``rows`` must be
    a literal integer; only callable from compiled code; nothing past element ``count`` of a
    row is read.
    """
    return _row_dots(v, a, a_at, stride, rows, count)  # type: ignore[call-arg]


class _Row(NamedTuple):
    """One row of :func:`project_rows` in the IR: where it is, its splatted values, its sum."""

    base: Any
    reference: Any  # a splatted constant, or a pointer to the reference row
    step: Any
    high: Any
    low: Any
    total: Any  # the 8 lane sums, on the stack


_FROM_MEMORY, _CONSTANT, _ZERO = range(3)
"""How :func:`_row_pass` gets a row's reference: a row in memory, one constant, or ±0."""


def _row_pass(
    builder: Any,
    blocks: _Blocks,
    v_data: Any,
    row: _Row,
    moves: bool,
    reference_kind: int,
    zero: Any,
) -> None:
    """One row's pass from its last block to its first: the projected step if ``moves``, then
    the lane sums of (A − R)² with R the reference (``reference_kind``; for ±0, A − R = A
    exactly and is not computed)."""

    def body(offset: Any, masked: bool) -> None:
        new = blocks.load(row.base, offset, masked)
        if moves:
            x = blocks.load(v_data, offset, masked)
            moved = builder.fadd(new, builder.fmul(row.step, x))
            moved = builder.select(builder.fcmp_ordered(">", moved, row.low), moved, row.low)
            new = builder.select(builder.fcmp_ordered("<", moved, row.high), moved, row.high)
            blocks.store(new, row.base, offset, masked)
        d = new
        if reference_kind == _FROM_MEMORY:
            d = builder.fsub(new, blocks.load(row.reference, offset, masked))
        elif reference_kind == _CONSTANT:  # the padding lanes subtract 0, as a masked load
            reference = row.reference
            if masked:
                reference = builder.select(blocks.mask, reference, zero)
            d = builder.fsub(new, reference)
        builder.store(builder.fadd(builder.load(row.total), builder.fmul(d, d)), row.total)

    blocks.run(body, backward=True)


@intrinsic(prefer_literal=True)
def _project_rows(
    typingctx: Any,
    v: Any,
    a: Any,
    a_at: Any,
    stride: Any,
    rows: Any,
    steps: Any,
    bounds: Any,
    ref: Any,
    ref_at: Any,
    count: Any,
) -> Any:
    count_rows = _literal_rows("project_rows", rows)
    per_row = types.UniTuple(types.float64, count_rows)
    constant_ref = ref == per_row  # one value per row instead of an array
    _check_arrays("project_rows", v, a, *(() if constant_ref else (ref,)))
    if steps != per_row or bounds != per_row:
        raise TypingError(
            f"project_rows: got steps {steps} and bounds {bounds}, expected {per_row}"
        )

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        index = context.get_value_type(types.intp)
        v_data = context.make_array(signature.args[0])(context, builder, args[0]).data
        a_base = _base(context, builder, signature, args, 1, 2)
        step = context.cast(builder, args[3], signature.args[3], types.intp)
        step_values = cgutils.unpack_tuple(builder, args[5], count_rows)
        bound_values = cgutils.unpack_tuple(builder, args[6], count_rows)
        if constant_ref:
            ref_values = cgutils.unpack_tuple(builder, args[7], count_rows)
            references = [_splat(builder, value) for value in ref_values]
        else:
            ref_base = _base(context, builder, signature, args, 7, 8)
            references = [
                builder.gep(ref_base, [builder.mul(step, ir.Constant(index, r))])
                for r in range(count_rows)
            ]
        zero_scalar = ir.Constant(ir.DoubleType(), 0.0)
        zero = ir.Constant(_lane_vector(), [0.0] * _LANES)
        blocks = _Blocks(
            context, builder, context.cast(builder, args[9], signature.args[9], types.intp)
        )
        sums = []
        for r in range(count_rows):
            high = _splat(builder, bound_values[r])
            row = _Row(
                base=builder.gep(a_base, [builder.mul(step, ir.Constant(index, r))]),
                reference=references[r],
                step=_splat(builder, step_values[r]),
                high=high,
                low=builder.fneg(high),
                total=cgutils.alloca_once_value(builder, zero),
            )
            frozen = builder.fcmp_ordered("==", step_values[r], zero_scalar)
            with builder.if_else(frozen) as (still, moving):
                for branch, moves in ((still, False), (moving, True)):
                    with branch:
                        if not constant_ref:
                            _row_pass(builder, blocks, v_data, row, moves, _FROM_MEMORY, zero)
                            continue
                        # a reference of ±0 subtracts nothing: (A − 0)² = A² for every float
                        at_zero = builder.fcmp_ordered("==", ref_values[r], zero_scalar)
                        with builder.if_else(at_zero) as (bare, shifted):
                            with bare:
                                _row_pass(builder, blocks, v_data, row, moves, _ZERO, zero)
                            with shifted:
                                _row_pass(builder, blocks, v_data, row, moves, _CONSTANT, zero)
            sums.append(_reduce_lanes(builder, builder.load(row.total)))
        return context.make_tuple(builder, per_row, sums)

    return per_row(v, a, a_at, stride, rows, steps, bounds, ref, ref_at, count), codegen


@numba.njit(inline="always")
def project_rows(
    v: np.ndarray,
    a: np.ndarray,
    a_at: int,
    stride: int,
    rows: int,
    steps: tuple[float, ...],
    bounds: tuple[float, ...],
    ref: np.ndarray | tuple[float, ...],
    ref_at: int,
    count: int,
) -> tuple[float, ...]:
    """Projected steps of ``rows`` rows in place, and each row's squared distance to ``ref``.

    For r < rows and i < count, with A_ri = a[a_at + r·stride + i]:
    A_ri ← min(bound_r, max(−bound_r, A_ri + step_r v_i)) (rounded as in scalar code; NaN →
    −bound_r), the row left untouched when step_r == 0; then returns, per row,
    Σ_i (A_ri − R_ri)² with R_ri = ref[ref_at + r·stride + i], or, when ``ref`` is a tuple of
    one float per row (a row whose reference is one constant), R_ri = ref[r] and ``ref_at``
    unused: the same arithmetic without reading a reference row from memory (and, for a
    reference of ±0, without the subtraction, which changes no square). The sums run
    in the lanes of :func:`lane_dot_rows`, but with the blocks taken from the last (the
    zero-padded partial one) to the first: the pass then ends where the next sample's
    estimates start, so those find the rows' first blocks still in the L1 cache. Each row
    has its own pass (the order of every sum is a row's own, so the results are those of
    one pass over all rows, bit for bit); a row of step 0 is only read. ``rows``
    must be a literal integer; only callable from compiled code; nothing past element
    ``count`` of a row is read or written.
    """
    return _project_rows(v, a, a_at, stride, rows, steps, bounds, ref, ref_at, count)  # type: ignore[call-arg]
