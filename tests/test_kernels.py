"""The compiled kernels' building blocks: fma, the stack buffer, 2×2 algebra, fused basis, guard."""

from __future__ import annotations

from fractions import Fraction

import numba
import numpy as np
import pytest

import afsmc.adaptive_kernel as kernel
from afsmc.adaptive import AdaptiveFuzzySlidingMode
from afsmc.controller import KERNEL_SIGNATURE
from afsmc.fuzzy import PAPER_GRID, GaussianGrid, fuzzy_basis
from afsmc.lanes import lane_dot_rows, project_rows
from afsmc.linalg2 import dot4, inverse_2x2, matmul_2x2, matvec_2x2
from afsmc.lowlevel import borrowed, fma, function_addresses, function_maker, stack_buffer


def _rounded(value: Fraction) -> float:
    return float(value)  # Fraction → float rounds to nearest


@numba.njit
def _fma(a: float, b: float, c: float) -> float:
    return fma(a, b, c)


@numba.njit
def _stack_sum(n: int) -> float:
    buffer = stack_buffer(64)
    for i in range(n):
        buffer[i] = i
    total = 0.0
    for i in range(n):
        total += buffer[i]
    return total


def test_fma_rounds_once():
    # 0.1 · 10 − 1 is 5.55e-17 exactly rounded; two roundings give 0
    assert _fma(0.1, 10.0, -1.0) == _rounded(Fraction(0.1) * 10 - 1) != 0.0
    rng = np.random.default_rng(0)
    for a, b, c in rng.normal(size=(200, 3)):
        assert _fma(a, b, c) == _rounded(Fraction(a) * Fraction(b) + Fraction(c))


def test_stack_buffer_holds_what_is_written():
    assert _stack_sum(64) == sum(range(64))


@numba.njit
def _borrowed_write(a, i, value):
    view = borrowed(a)
    view[i] = value
    return view[i] + view.shape[0]


@numba.njit
def _borrowed_of(value):
    return borrowed(value)


def test_a_borrowed_view_is_the_same_memory_and_only_takes_arrays():
    a = np.zeros(5)
    assert _borrowed_write(a, 2, 1.5) == 6.5
    assert a[2] == 1.5  # written through the view: no copy
    with pytest.raises(numba.core.errors.TypingError, match="expected an array"):
        _borrowed_of(1.0)


def test_2x2_algebra_against_numpy():
    rng = np.random.default_rng(1)
    for _ in range(100):
        A, B = rng.normal(size=(2, 2)), rng.normal(size=(2, 2))
        b = rng.normal(size=2)
        np.testing.assert_allclose(matvec_2x2(*A.ravel(), *b), A @ b, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(
            np.reshape(matmul_2x2(*A.ravel(), *B.ravel()), (2, 2)), A @ B, rtol=1e-14, atol=1e-15
        )
        *inverse, det = inverse_2x2(*A.ravel())
        np.testing.assert_allclose(np.reshape(inverse, (2, 2)) @ A, np.eye(2), atol=1e-12)
        assert det == pytest.approx(np.linalg.det(A), rel=1e-12)
        M, x = rng.normal(size=(2, 4)), rng.normal(size=4)
        assert dot4(M.ravel(), 4, *x) == pytest.approx(M[1] @ x, rel=1e-13, abs=1e-15)
    assert inverse_2x2(1.0, 2.0, 2.0, 4.0) == (0.0, 0.0, 0.0, 0.0, 0.0)


def _scratch(grid: GaussianGrid) -> tuple[np.ndarray, np.ndarray]:
    n_sets = len(grid.centres)
    return np.empty(grid.n_rules), np.empty(4 * n_sets + 2 * n_sets**2)


@pytest.mark.parametrize("grid", [PAPER_GRID, GaussianGrid(centres=(-1.0, 0.0, 0.5), width=0.3)])
def test_kernel_basis_is_fuzzy_basis_to_rounding_and_estimates_are_dot_products(grid):
    ctrl = AdaptiveFuzzySlidingMode(grid=grid)
    p = ctrl.parameters()
    rng = np.random.default_rng(2)
    z = ctrl.initial_state(np.zeros(4)) + rng.normal(scale=0.1, size=2 + 6 * grid.n_rules)
    _, theta, w = ctrl.split_state(z)
    xi, mu = _scratch(grid)
    far = np.array([40.0, -40.0, 0.0, 1.0])  # every Gaussian of q1, q2 underflows
    for x in [*rng.normal(scale=0.5, size=(20, 4)), far]:
        estimates = kernel.basis_and_estimates(x, p, z, xi, mu)
        expected = np.empty(grid.n_rules)
        fuzzy_basis(x, grid.centre_array, grid.width_array, expected)  # the eq. 19 reference
        np.testing.assert_allclose(xi, expected, rtol=4e-15, atol=0.0)
        assert np.sum(xi) == pytest.approx(1.0, rel=1e-14)
        exact = [
            float(sum(Fraction(a) * Fraction(b) for a, b in zip(row, xi, strict=True)))
            for row in (*theta, *w.reshape(4, -1))
        ]
        np.testing.assert_allclose(estimates, exact, rtol=1e-13, atol=1e-16)


def test_basis_refuses_scratch_too_short_for_the_grid():
    ctrl = AdaptiveFuzzySlidingMode()
    xi, _ = _scratch(ctrl.grid)
    with pytest.raises(ValueError, match="shorter"):
        kernel.basis_and_estimates(
            np.zeros(4), ctrl.parameters(), ctrl.initial_state(np.zeros(4)), xi, np.empty(20)
        )


def _lanes_reference(terms: np.ndarray, backward: bool = False) -> float:
    """The documented lane order, in numpy: zero-padded blocks of 8, lane j summed over q
    (from the last block to the first if ``backward``)."""
    padded = np.zeros(-(-terms.size // 8) * 8)
    padded[: terms.size] = terms
    lanes = np.zeros(8)
    blocks = padded.reshape(-1, 8)
    for block in blocks[::-1] if backward else blocks:
        lanes = lanes + block  # one IEEE addition per lane, in the order of q
    return ((lanes[0] + lanes[1]) + (lanes[2] + lanes[3])) + (
        (lanes[4] + lanes[5]) + (lanes[6] + lanes[7])
    )


@numba.njit
def _row_dots(v, a, at, stride, count):
    return lane_dot_rows(v, a, at, stride, 3, count)


@numba.njit
def _project(v, a, at, stride, steps, bounds, ref, ref_at, count):
    return project_rows(v, a, at, stride, 3, steps, bounds, ref, ref_at, count)


@pytest.mark.parametrize("count", [1, 7, 8, 9, 625])
def test_lane_dot_rows_is_the_documented_lane_order_bit_for_bit(count):
    rng = np.random.default_rng(5)
    stride = count + 3
    v, a = rng.normal(size=count), rng.normal(size=5 + 3 * stride)
    sums = _row_dots(v, a, 5, stride, count)
    for r in range(3):
        row = a[5 + r * stride : 5 + r * stride + count]
        assert sums[r] == _lanes_reference(row * v)  # same numbers, not merely close
        assert sums[r] == pytest.approx(float(sum(map(Fraction, row * v))), rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("count", [5, 16, 625])
def test_project_rows_steps_clips_and_measures_drift_as_documented(count):
    rng = np.random.default_rng(6)
    stride = count + 2
    v = rng.uniform(0.0, 1.0, count)
    a = rng.uniform(-1.0, 1.0, 1 + 3 * stride + 8)
    a[1 + stride + 1] = np.nan  # NaN projects to −bound (as min(b, max(−b, ·)) in numba)
    ref = rng.normal(size=4 + 3 * stride)
    steps, bounds = (0.5, -3.0, 0.0), (1.0, 0.9, 1.0)
    expected = a.copy()
    for r, (step, bound) in enumerate(zip(steps, bounds, strict=True)):
        row = expected[1 + r * stride : 1 + r * stride + count]
        if step != 0.0:
            moved = row + step * v
            row[:] = np.where(moved > -bound, moved, -bound)
            row[:] = np.where(row < bound, row, bound)
    sums = _project(v, a, 1, stride, steps, bounds, ref, 4, count)
    np.testing.assert_array_equal(a, expected)  # nothing written past `count` of a row
    assert a[1 + stride + 1] == -0.9
    for r in range(3):
        row = a[1 + r * stride : 1 + r * stride + count]
        d = row - ref[4 + r * stride : 4 + r * stride + count]
        assert sums[r] == _lanes_reference(d * d, backward=True)
        assert sums[r] == pytest.approx(float(np.sum(d * d)), rel=1e-13)


@numba.njit
def _project_constant(v, a, at, stride, steps, bounds, ref, count):
    return project_rows(v, a, at, stride, 3, steps, bounds, ref, 0, count)


@pytest.mark.parametrize("count", [5, 8, 13, 625])
def test_project_rows_with_one_reference_per_row_is_the_array_form_bit_for_bit(count):
    """Row-constant references (θ0 = 0, w0 ≡ Ĝ(0)) as three numbers: the same updates and the
    same drift sums as reading them from an array, padding lanes included (count mod 8 ≠ 0)."""
    rng = np.random.default_rng(7)
    stride = count + 2
    v = rng.uniform(0.0, 1.0, count)
    a = rng.uniform(-1.0, 1.0, 1 + 3 * stride)
    constants = (0.0, -0.4375, 1.3)
    ref = np.concatenate([np.full(stride, c) for c in constants])
    steps, bounds = (0.5, -3.0, 0.2), (1.0, 0.9, 1.5)
    from_array, from_constants = a.copy(), a.copy()
    expected = _project(v, from_array, 1, stride, steps, bounds, ref, 0, count)
    sums = _project_constant(v, from_constants, 1, stride, steps, bounds, constants, count)
    np.testing.assert_array_equal(from_constants, from_array)
    assert sums == expected
    assert all(total > 0.0 for total in sums)


@pytest.mark.parametrize("count", [3, 8, 17, 625])
def test_project_rows_frozen_rows_and_signed_zero_references_are_the_array_form(count):
    """Each row's own pass (frozen, zero reference, NaN step, bound reached) gives the updates
    and drift sums of the array form, and those of the documented order, bit for bit."""
    rng = np.random.default_rng(8)
    stride = count + 1
    v = rng.uniform(0.0, 1.0, count)
    a = rng.uniform(-1.0, 1.0, 1 + 3 * stride)
    a[1] = -0.0  # a signed zero in a frozen row is kept as it is
    constants = (-0.0, 0.0, 0.25)
    ref = np.concatenate([np.full(stride, c) for c in constants])
    for steps in ((0.0, np.nan, 40.0), (0.0, 0.0, 0.0), (1e-3, -2.0, 0.0)):
        bounds = (1.0, 0.9, 1.2)
        from_array, from_constants = a.copy(), a.copy()
        expected = _project(v, from_array, 1, stride, steps, bounds, ref, 0, count)
        sums = _project_constant(v, from_constants, 1, stride, steps, bounds, constants, count)
        assert from_constants.tobytes() == from_array.tobytes()  # −0.0 included
        assert sums == expected
        for r in range(3):
            row = from_array[1 + r * stride : 1 + r * stride + count]
            if steps[r] == 0.0:
                assert row.tobytes() == a[1 + r * stride : 1 + r * stride + count].tobytes()
            d = row - constants[r]
            if np.isfinite(steps[r]):  # (a NaN step also projects the padding lanes to −bound)
                assert sums[r] == _lanes_reference(d * d, backward=True)


_make_kernel = function_maker(KERNEL_SIGNATURE)


@numba.njit
def _call_rebuilt(at, x, r, z, p, u, diag):
    kernel_ = _make_kernel(at[0], at[1], at[2])
    return kernel_(0.0, 1e-3, x, r, z, p, u, diag)


def test_a_kernel_rebuilt_from_its_addresses_is_the_kernel():
    """function_addresses: numba's own unboxing fields, looked up once; the function rebuilt
    from them by function_maker computes what the kernel computes, bit for bit."""
    ctrl = AdaptiveFuzzySlidingMode()
    at = function_addresses(ctrl.kernel, KERNEL_SIGNATURE)
    assert function_addresses(ctrl.kernel, KERNEL_SIGNATURE) is at  # cached
    assert at[1] == id(ctrl.kernel)
    assert at[0] > 0
    assert at[2] > 0
    x, r = np.array([0.2, -0.1, 0.3, 0.0, 0, 0, 0, 0]), np.array([0.1, 0.0, 0.2, 0.1, 0.0, 0.3])
    outputs = []
    for call in ("direct", "rebuilt"):
        z, u, diag = ctrl.initial_state(np.zeros(8)), np.zeros(2), np.zeros(4)
        p = ctrl.parameters()
        if call == "direct":
            status = ctrl.kernel(0.0, 1e-3, x, r, z, p, u, diag)
        else:
            status = _call_rebuilt(at, x, r, z, p, u, diag)
        outputs.append((status, z.tobytes(), u.tobytes(), diag.tobytes()))
    assert outputs[0] == outputs[1]


def test_guard_shortcut_never_passes_an_update_the_exact_test_rejects():
    """Random Ĝ, steps and det_min near the boundary: 'surely passes' implies the exact pass."""
    n = PAPER_GRID.n_rules
    rng = np.random.default_rng(3)
    bound = 1.9
    sure = exact_pass = 0
    for _ in range(300):
        w = rng.uniform(-bound, bound, 4 * n)
        z = np.concatenate([np.zeros(2 + 2 * n), w])
        xi = PAPER_GRID.basis(rng.normal(scale=0.3, size=4))
        g = [float(w[k * n : (k + 1) * n] @ xi) for k in range(4)]
        det = g[0] * g[3] - g[1] * g[2]
        steps = rng.normal(scale=10.0 ** rng.uniform(-6, 0), size=4)
        det_min = abs(det) * rng.uniform(0.9, 1.1)
        surely = kernel._guard_passes_surely(*g, det, *steps, bound, det_min, n)
        passes = not kernel._guard_exact(z, 2 + 2 * n, n, xi, *steps, bound) < det_min
        sure += surely
        exact_pass += passes
        assert passes or not surely
    assert 0 < sure < exact_pass  # the shortcut decides often, and defers when unsure


def test_the_kernel_reads_six_row_constants_or_the_rows_and_gets_the_same_run():
    """The defaults (θ0 = 0, w0 ≡ Ĝ(nominal, 0)) are row-constant: the header says so and holds
    the six values; θ0 with one −0.0 is not (bits differ), so its kernel reads θ0 and w0 from
    p: both runs are the same bit for bit, drift diagnostics included."""
    from afsmc.adaptive_layout import AFSMC_LAYOUT
    from study.sim.simulator import SimulationSettings, simulate

    constant = AdaptiveFuzzySlidingMode()
    head = AFSMC_LAYOUT.unpack(constant.parameters())
    _, theta0, w0 = constant.split_state(constant.initial_state(np.zeros(8)))
    assert head["initial_rows_constant"] == 1.0
    assert head["initial_row_values"] == [0.0, 0.0, *w0.reshape(4, -1)[:, 0]]
    signed = theta0.copy()
    signed[1, 100] = -0.0
    rows = AdaptiveFuzzySlidingMode(theta0=signed)
    assert AFSMC_LAYOUT.unpack(rows.parameters())["initial_rows_constant"] == 0.0
    settings = SimulationSettings(T=1.0)
    a, b = simulate(constant, settings=settings), simulate(rows, settings=settings)
    for field in ("states", "inputs", "sliding", "adaptation"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert a.adaptation[-1, 0] > 0.0
    assert a.adaptation[-1, 1] > 0.0
