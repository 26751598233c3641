"""Sliding surface and the sliding-mode control terms shared by every SMC-type controller.

Signs as docs/model/controller.md derives them (the paper prints "− K sgn(s)" in eqs. 9 and
15, a slip):

* tracking errors (eq. 2): e = y_d − y, ė = ẏ_d − ẏ;
* sliding variable (eq. 5, r_i = 2): s = ė + α1 e, optionally + α2 ∫e, so that on s = 0 the
  error obeys eq. 3's h(p) = p² + α1 p + α2 (the paper's α = (2, 1) gives (p + 1)²);
* its rate (eq. 6): ṡ = ÿ_d − f − G u + ρ with ρ = α1 ė + α2 e;
* the model-based law (eq. 15): u = G⁻¹ (ÿ_d − f + ρ + K sgn s) gives ṡ = −K sgn s;
* the hitting term (eq. 26) and the ZO/NZ blend (eqs. 31–33).

Each term exists twice: a scalar form for the compiled kernels (no arrays, so no allocation
per sample) and an array form for tests and interactive use that calls the scalar one, so the
two cannot drift apart. 2×2 products go through :mod:`afsmc.linalg2`.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numba
import numpy as np

from afsmc.linalg2 import inverse_2x2, matvec_2x2

__all__ = [
    "BLEND_INPUT",
    "BLEND_SURFACE",
    "Blend",
    "blend_nonzero",
    "hitting_control",
    "hitting_term",
    "inverse2",
    "nonzero_membership",
    "saturation",
    "sign",
    "sliding_law",
    "sliding_variable",
    "surface",
    "switching",
]


class Blend(IntEnum):
    """How the hitting control is blended in (the AFSMC's ``blend``: the lower-case name).

    Parameters
    ----------
    value : int
        A blend code: ``Blend(1)`` is ``Blend.SURFACE`` (a :class:`ValueError` for an int that
        is no member's).
    names, module, qualname, type, start, boundary : optional
        Those of the :class:`enum.Enum` functional API (which creates an enum): ignored while
        ``names`` is None (its default); a :class:`TypeError` otherwise, since an enum with
        members cannot be extended.
    """

    INPUT = 0
    """As printed (eqs. 31–33): u_i = û_eq,i + μ_NZ(s_i) û_h,i with û_h = Ĝ⁻¹ u_h."""
    SURFACE = 1
    """In surface coordinates: u = û_eq + Ĝ⁻¹ (μ_NZ(s) ⊙ u_h), so ṡ_i sees μ_NZ(s_i) u_h,i."""


BLEND_INPUT = int(Blend.INPUT)
"""Code of :attr:`Blend.INPUT` (a plain int: the kernel compares against it)."""
BLEND_SURFACE = int(Blend.SURFACE)
"""Code of :attr:`Blend.SURFACE`."""

_jit = numba.njit(cache=True)


@_jit
def sign(v: float) -> float:
    """sgn v of eq. 11 exactly as numpy's: ±1, and v itself for ±0 and NaN."""
    if v > 0.0:
        return 1.0
    if v < 0.0:
        return -1.0
    return v


@_jit
def surface(
    e: float, edot: float, eint: float, alpha1: float, alpha2: float
) -> tuple[float, float]:
    """One output's s = ė + α1 e + α2 ∫e (eq. 5) and ρ = α1 ė + α2 e (eq. 6)."""
    return edot + alpha1 * e + alpha2 * eint, alpha1 * edot + alpha2 * e


@_jit
def saturation(s: float, boundary: float) -> float:
    """sgn s (eq. 11) if boundary ≤ 0, else sat(s / boundary)."""
    if boundary > 0.0:
        return min(1.0, max(-1.0, s / boundary))
    return sign(s)


@_jit
def hitting_term(
    s: float, f_max: float, g0: float, g1: float, u0: float, u1: float, ydd: float, rho: float
) -> float:
    """One output's hitting control (eq. 26).

    u_h = sgn(s) (|f|max + Σ_j |g_j|max |û_eq,j| + |ÿ_d| + |ρ|).
    """
    bound = f_max + abs(ydd) + abs(rho)
    bound += g0 * abs(u0)
    bound += g1 * abs(u1)
    return sign(s) * bound


@_jit
def nonzero_membership(s: float, width: float) -> float:
    """μ_NZ(s) = 1 − exp(−(s/φ)²) (eqs. 31–33); crisp (0 at s = 0, else 1) if φ ≤ 0."""
    if width > 0.0:
        z = s / width
        return 1.0 - math.exp(-z * z)
    return 0.0 if s == 0.0 else 1.0


@_jit
def sliding_variable(
    e: np.ndarray, edot: np.ndarray, eint: np.ndarray, alpha1: np.ndarray, alpha2: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Sliding variable s (eq. 5) and the error feedback ρ of its rate (eq. 6).

    Parameters
    ----------
    e, edot, eint : ndarray, shape (m,)
        Tracking error e = y_d − y (eq. 2), its derivative and its integral.
    alpha1, alpha2 : ndarray, shape (m,)
        Surface coefficients; α2 = 0 gives the paper's eq. 5 for r_i = 2.

    Returns
    -------
    s : ndarray, shape (m,)
        s = ė + α1 e + α2 ∫e.
    rho : ndarray, shape (m,)
        ρ = α1 ė + α2 e, so that ṡ = ë + ρ = ÿ_d − ÿ + ρ.
    """
    return edot + alpha1 * e + alpha2 * eint, alpha1 * edot + alpha2 * e


@_jit
def switching(s: np.ndarray, boundary: np.ndarray) -> np.ndarray:
    """sgn(s) of eq. 11 (sgn 0 = 0) where boundary ≤ 0, else the saturation sat(s / boundary)."""
    out = np.empty_like(s)
    for i in range(s.shape[0]):
        out[i] = saturation(s[i], boundary[i])
    return out


@_jit
def inverse2(A: np.ndarray) -> tuple[np.ndarray, float]:
    """Inverse and determinant of a 2x2 matrix (the inverse is NaN-free only if det ≠ 0)."""
    inv = np.empty((2, 2))
    inv[0, 0], inv[0, 1], inv[1, 0], inv[1, 1], det = inverse_2x2(
        A[0, 0], A[0, 1], A[1, 0], A[1, 1]
    )
    return inv, det


@_jit
def sliding_law(
    f: np.ndarray, G_inv: np.ndarray, yd_ddot: np.ndarray, rho: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """The equivalent-control form u = G⁻¹ (ÿ_d − f + ρ + v) of eqs. 9, 15 and û_eq.

    With the exact f, G and v = K sgn s this is eq. 15 (sign fixed) and gives ṡ = −K sgn s;
    with the fuzzy estimates and v = K η_Δ sgn s it is the paper's û_eq (§5).
    """
    b = yd_ddot - f + rho + v
    out = np.empty(2)
    out[0], out[1] = matvec_2x2(G_inv[0, 0], G_inv[0, 1], G_inv[1, 0], G_inv[1, 1], b[0], b[1])
    return out


@_jit
def hitting_control(
    s: np.ndarray,
    f_max: np.ndarray,
    g_max: np.ndarray,
    u_eq: np.ndarray,
    yd_ddot: np.ndarray,
    rho: np.ndarray,
) -> np.ndarray:
    """Hitting control of eq. 26 in surface coordinates.

    u_h,i = sgn(s_i) [ |f_i|max + Σ_j |g_ij|max |û_eq,j| + |ÿ_d,i| + |ρ_i| ].
    """
    u_h = np.empty(2)
    for i in range(2):
        u_h[i] = hitting_term(
            s[i], f_max[i], g_max[i, 0], g_max[i, 1], u_eq[0], u_eq[1], yd_ddot[i], rho[i]
        )
    return u_h


@_jit
def blend_nonzero(s: np.ndarray, width: float) -> np.ndarray:
    """Membership μ_NZ(s_i) = 1 − μ_ZO(s_i) with μ_ZO(s) = exp(−(s/φ)²) (eqs. 31–33).

    The paper gives neither shape nor width; μ_ZO + μ_NZ = 1 as it requires, so eq. 33's
    denominator is one. ``width`` φ ≤ 0 makes the blend crisp (μ_NZ = 1 for s ≠ 0).
    """
    out = np.empty_like(s)
    for i in range(s.shape[0]):
        out[i] = nonzero_membership(s[i], width)
    return out
