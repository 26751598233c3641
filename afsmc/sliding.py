"""Sliding surface and the sliding-mode control terms shared by every SMC-type controller.

Signs follow DESIGN.md §2 (the paper prints "− K sgn(s)" in eqs. 9 and 15, a slip):

* tracking errors (eq. 2): e = y_d − y, ė = ẏ_d − ẏ;
* sliding variable (eq. 5, r_i = 2): s = ė + α1 e, optionally + α2 ∫e, so that on s = 0 the
  error obeys eq. 3's h(p) = p² + α1 p + α2 (the paper's α = (2, 1) gives (p + 1)²);
* its rate (eq. 6): ṡ = ÿ_d − f − G u + ρ with ρ = α1 ė + α2 e;
* the model-based law (eq. 15): u = G⁻¹ (ÿ_d − f + ρ + K sgn s) gives ṡ = −K sgn s;
* the hitting term (eq. 26) and the ZO/NZ blend (eqs. 31–33).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = [
    "BLEND_INPUT",
    "BLEND_SURFACE",
    "blend_nonzero",
    "hitting_control",
    "inverse2",
    "sliding_law",
    "sliding_variable",
    "switching",
]

BLEND_INPUT = 0
"""Blend as printed (eqs. 31–33): u_i = û_eq,i + μ_NZ(s_i) û_h,i with û_h = Ĝ⁻¹ u_h."""
BLEND_SURFACE = 1
"""Blend in surface coordinates: u = û_eq + Ĝ⁻¹ (μ_NZ(s) ⊙ u_h), so ṡ_i sees μ_NZ(s_i) u_h,i."""

_jit = numba.njit(cache=True)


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
        if boundary[i] > 0.0:
            out[i] = min(1.0, max(-1.0, s[i] / boundary[i]))
        else:
            out[i] = np.sign(s[i])
    return out


@_jit
def inverse2(A: np.ndarray) -> tuple[np.ndarray, float]:
    """Inverse and determinant of a 2x2 matrix (the inverse is NaN-free only if det ≠ 0)."""
    det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    inv = np.empty((2, 2))
    if det == 0.0:
        inv[:] = 0.0
        return inv, det
    inv[0, 0] = A[1, 1] / det
    inv[0, 1] = -A[0, 1] / det
    inv[1, 0] = -A[1, 0] / det
    inv[1, 1] = A[0, 0] / det
    return inv, det


@_jit
def sliding_law(
    f: np.ndarray, G_inv: np.ndarray, yd_ddot: np.ndarray, rho: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """The equivalent-control form u = G⁻¹ (ÿ_d − f + ρ + v) of eqs. 9, 15 and û_eq.

    With the exact f, G and v = K sgn s this is eq. 15 (sign fixed) and gives ṡ = −K sgn s;
    with the fuzzy estimates and v = K η_Δ sgn s it is the paper's û_eq (§5).
    """
    return G_inv @ (yd_ddot - f + rho + v)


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
    m = s.shape[0]
    u_h = np.empty(m)
    for i in range(m):
        bound = f_max[i] + abs(yd_ddot[i]) + abs(rho[i])
        for j in range(m):
            bound += g_max[i, j] * abs(u_eq[j])
        u_h[i] = np.sign(s[i]) * bound
    return u_h


@_jit
def blend_nonzero(s: np.ndarray, width: float) -> np.ndarray:
    """Membership μ_NZ(s_i) = 1 − μ_ZO(s_i) with μ_ZO(s) = exp(−(s/φ)²) (eqs. 31–33).

    The paper gives neither shape nor width; μ_ZO + μ_NZ = 1 as it requires, so eq. 33's
    denominator is one. ``width`` φ ≤ 0 makes the blend crisp (μ_NZ = 1 for s ≠ 0).
    """
    out = np.empty_like(s)
    for i in range(s.shape[0]):
        if width > 0.0:
            z = s[i] / width
            out[i] = 1.0 - math.exp(-z * z)
        else:
            out[i] = 0.0 if s[i] == 0.0 else 1.0
    return out
