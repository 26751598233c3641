"""2×2 and 2×4 linear algebra in scalars for the compiled kernels (no arrays, no BLAS call).

Each product rounds exactly as numba's BLAS-backed ``A @ b`` rounded it on the machines the
stored results come from (OpenBLAS's Haswell/SkylakeX kernels, measured on random inputs:
every entry equal), so replacing ``@`` by these functions changes no number there, and the
results no longer depend on which BLAS kernel a machine picks:

* 2×2 matrix × vector (dgemv):  y_i = fma(a_i0, b_0, a_i1 b_1);
* 2×2 matrix × matrix (dgemm):  c_ij = fma(a_i1, b_1j, a_i0 b_0j);
* 2×4 matrix × vector (dgemv):  y_i = (a_i0 b_0 + a_i2 b_2) + (a_i1 b_1 + a_i3 b_3).

Matrices are passed as their row-major entries.
"""

from __future__ import annotations

import numba
import numpy as np

from afsmc.lowlevel import fma

__all__ = ["dot4", "inverse_2x2", "matmul_2x2", "matvec_2x2"]

_jit = numba.njit(cache=True)


@_jit
def inverse_2x2(
    a00: float, a01: float, a10: float, a11: float
) -> tuple[float, float, float, float, float]:
    """Entries of A⁻¹ and det A (Cramer's rule); all zero but det if det A = 0."""
    det = a00 * a11 - a01 * a10
    if det == 0.0:
        return 0.0, 0.0, 0.0, 0.0, det
    return a11 / det, -a01 / det, -a10 / det, a00 / det, det


@_jit
def matvec_2x2(
    a00: float, a01: float, a10: float, a11: float, b0: float, b1: float
) -> tuple[float, float]:
    """A b for a 2×2 A."""
    return fma(a00, b0, a01 * b1), fma(a10, b0, a11 * b1)  # type: ignore[call-arg]


@_jit
def matmul_2x2(
    a00: float,
    a01: float,
    a10: float,
    a11: float,
    b00: float,
    b01: float,
    b10: float,
    b11: float,
) -> tuple[float, float, float, float]:
    """Entries of A B for 2×2 A and B."""
    return (
        fma(a01, b10, a00 * b00),  # type: ignore[call-arg]
        fma(a01, b11, a00 * b01),  # type: ignore[call-arg]
        fma(a11, b10, a10 * b00),  # type: ignore[call-arg]
        fma(a11, b11, a10 * b01),  # type: ignore[call-arg]
    )


@_jit
def dot4(a: np.ndarray, at: int, b0: float, b1: float, b2: float, b3: float) -> float:
    """Row (a[at], …, a[at + 3]) of a 2×4 matrix times the vector b."""
    return (a[at] * b0 + a[at + 2] * b2) + (a[at + 1] * b1 + a[at + 3] * b3)
