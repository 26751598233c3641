"""A uniform thin rigid rod on the same XY carriage, in the paper's generalised coordinates.

The paper's model (:mod:`afsmc.plant`) is not a rigid body: its centre of mass lies at
l √(1 − s1² s2²) from the pivot, and its rotational energy ½ (m1 l²/3)(q̇1² + q̇2²) is a flat
metric. This module is the rigid rod that a real pendulum is, with the *same* angles: q1, q2
are the angles of the rod's projections on the XZ and YZ planes,

    tan q1 = n_x / n_z,   tan q2 = n_y / n_z,   n = (t1, t2, 1) / ρ,   ρ = √(1 + t1² + t2²),

t_i = tan q_i, n the unit rod direction. The centre of mass is at l n from the pivot, the
inertia is m1 l²/3 about every transverse axis through it (none about the rod's axis), so

    T = ½ m0 |v_c|² + ½ m1 |v_c + l ṅ|² + ½ (m1 l²/3) |ṅ|²,   V = m1 g l n_z,

with v_c = (ẋc, ẏc). With J = ∂n/∂q (3 × 2), P its first two rows and n̈ = J q̈ + w
(w = J̇ q̇, the part of n̈ at q̈ = 0), Lagrange's equations are

    (m0 + m1) a_c + m1 l (P q̈ + w_xy) = u                          (carriage)
    μ Jᵀ n̈ + m1 l Pᵀ a_c + m1 g l ∇n_z = d,   μ = (4/3) m1 l²      (rod)

and eliminating the carriage acceleration a_c gives the same form as the paper's §6,

    H q̈ + C + Z = N u + d,
    H = μ JᵀJ − k PᵀP,   C = μ Jᵀ w − k Pᵀ w_xy,   Z = m1 g l (J_z)ᵀ,
    N = −(m1 l / (m0 + m1)) Pᵀ,   k = m1² l² / (m0 + m1),

with, column by column, J_i = σ_i (e_i − n n_i) / ρ, σ_i = 1 + t_i², so
(JᵀJ)_ij = σ_i σ_j (δ_ij − n_i n_j) / ρ². At q = 0, J = [I; 0]: H equals the paper's H(0), and
so does the linearisation. ``tests/test_rigid_plant.py`` derives H, C, Z, N again from the full
Lagrangian (symbolically) and checks these kernels; ``tests/test_rigid_mujoco.py`` checks them
against MuJoCo.

The kernels take the packed parameters ``p = (m0, m1, l, g)`` of
:class:`afsmc.plant.PendulumParameters`; the scalar cores allocate nothing.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from afsmc.plant import PLANT_LAYOUT

__all__ = [
    "acceleration",
    "acceleration_scalar",
    "carriage_acceleration_scalar",
    "centre_of_mass_scalar",
    "coriolis",
    "drift_and_gain",
    "drift_and_gain_scalar",
    "energy",
    "gravity",
    "input_matrix",
    "mass_matrix",
    "state_acceleration_scalar",
]

# the rod reads the same packed vector as the paper's model (afsmc.plant.PLANT_LAYOUT)
_M0, _M1, _L, _G = (PLANT_LAYOUT.offset(name) for name in ("m0", "m1", "l", "g"))

_jit = numba.njit(cache=True)
_jit_inline = numba.njit(cache=True, inline="always")
"""For the scalar cores of the simulator's RK4 stages and the model-based kernels: compiled
into their callers, where the compiler shares the parameter-only terms (m1 l², m1² l²/(m0 + m1),
…) between the four stages of a step instead of recomputing them in each call; the same
operations on the same values, so every result is unchanged."""


@_jit_inline
def _kinematics(q1: float, q2: float, qd1: float, qd2: float) -> tuple:
    """n, J = ∂n/∂q (by columns) and w = J̇ q̇, from scalars (no allocation).

    Returns (n_x, n_y, n_z, J_x1, J_y1, J_z1, J_x2, J_y2, J_z2, w_x, w_y, w_z).
    """
    t1, t2 = math.tan(q1), math.tan(q2)
    rho2 = 1.0 + t1 * t1 + t2 * t2
    rho = math.sqrt(rho2)
    nx, ny, nz = t1 / rho, t2 / rho, 1.0 / rho
    sig1, sig2 = 1.0 + t1 * t1, 1.0 + t2 * t2
    a1, a2 = sig1 / rho, sig2 / rho
    # J_i = σ_i (e_i − n n_i) / ρ
    jx1, jy1, jz1 = a1 * (1.0 - nx * nx), -a1 * ny * nx, -a1 * nz * nx
    jx2, jy2, jz2 = -a2 * nx * ny, a2 * (1.0 - ny * ny), -a2 * nz * ny
    # v = (t1, t2, 1): v̇ = (σ1 q̇1, σ2 q̇2, 0), v̈ (at q̈ = 0) = (2 t1 σ1 q̇1², 2 t2 σ2 q̇2², 0)
    vd1, vd2 = sig1 * qd1, sig2 * qd2
    vdd1, vdd2 = 2.0 * t1 * sig1 * qd1 * qd1, 2.0 * t2 * sig2 * qd2 * qd2
    # n = v / ρ: n̈ = (v̈ − 2 v̇ ρ̇/ρ − n ρ̈ + 2 n ρ̇²/ρ) / ρ, ρ̇ = n·v̇, ρ̈ = (|v̇|² + v·v̈ − ρ̇²)/ρ
    rhod = nx * vd1 + ny * vd2
    rhodd = (vd1 * vd1 + vd2 * vd2 + t1 * vdd1 + t2 * vdd2 - rhod * rhod) / rho
    radial = (2.0 * rhod * rhod / rho - rhodd) / rho
    wx = (vdd1 - 2.0 * vd1 * rhod / rho) / rho + nx * radial
    wy = (vdd2 - 2.0 * vd2 * rhod / rho) / rho + ny * radial
    wz = nz * radial
    return nx, ny, nz, jx1, jy1, jz1, jx2, jy2, jz2, wx, wy, wz


@_jit_inline
def _model_entries(q1: float, q2: float, qd1: float, qd2: float, p: np.ndarray) -> tuple:
    """(h11, h12, h22, C1, C2, Z1, Z2, N11, N12, N21, N22, P11, P12, P21, P22, w_x, w_y)."""
    m0, m1, l, g = p[_M0], p[_M1], p[_L], p[_G]
    _, _, _, jx1, jy1, jz1, jx2, jy2, jz2, wx, wy, wz = _kinematics(q1, q2, qd1, qd2)
    mu = 4.0 / 3.0 * m1 * l * l
    k = m1 * m1 * l * l / (m0 + m1)
    h11 = mu * (jx1 * jx1 + jy1 * jy1 + jz1 * jz1) - k * (jx1 * jx1 + jy1 * jy1)
    h12 = mu * (jx1 * jx2 + jy1 * jy2 + jz1 * jz2) - k * (jx1 * jx2 + jy1 * jy2)
    h22 = mu * (jx2 * jx2 + jy2 * jy2 + jz2 * jz2) - k * (jx2 * jx2 + jy2 * jy2)
    C1 = mu * (jx1 * wx + jy1 * wy + jz1 * wz) - k * (jx1 * wx + jy1 * wy)
    C2 = mu * (jx2 * wx + jy2 * wy + jz2 * wz) - k * (jx2 * wx + jy2 * wy)
    mgl = m1 * g * l
    a = -m1 * l / (m0 + m1)
    # P = [[jx1, jx2], [jy1, jy2]]; N = a Pᵀ
    return (
        h11,
        h12,
        h22,
        C1,
        C2,
        mgl * jz1,
        mgl * jz2,
        a * jx1,
        a * jy1,
        a * jx2,
        a * jy2,
        jx1,
        jx2,
        jy1,
        jy2,
        wx,
        wy,
    )


@_jit_inline
def acceleration_scalar(
    q1: float,
    q2: float,
    qd1: float,
    qd2: float,
    u1: float,
    u2: float,
    d1: float,
    d2: float,
    p: np.ndarray,
) -> tuple:
    """q̈ = H⁻¹ (N u + d − C − Z) of the rigid rod, from scalars, allocation-free.

    The q̈ of :func:`state_acceleration_scalar` (one formula; the carriage part is dropped).
    """
    a1, a2, _, _ = state_acceleration_scalar(q1, q2, qd1, qd2, u1, u2, d1, d2, p)
    return a1, a2


@_jit_inline
def state_acceleration_scalar(
    q1: float,
    q2: float,
    qd1: float,
    qd2: float,
    u1: float,
    u2: float,
    d1: float,
    d2: float,
    p: np.ndarray,
) -> tuple:
    """(q̈1, q̈2, ẍc, ÿc) of the rigid rod in one pass (the simulator's RK4)."""
    e = _model_entries(q1, q2, qd1, qd2, p)
    h11, h12, h22, C1, C2, Z1, Z2 = e[0], e[1], e[2], e[3], e[4], e[5], e[6]
    n11, n12, n21, n22 = e[7], e[8], e[9], e[10]
    b1 = n11 * u1 + n12 * u2 + d1 - C1 - Z1
    b2 = n21 * u1 + n22 * u2 + d2 - C2 - Z2
    det = h11 * h22 - h12 * h12
    a1, a2 = (h22 * b1 - h12 * b2) / det, (h11 * b2 - h12 * b1) / det
    ml = p[_M1] * p[_L]
    total = p[_M0] + p[_M1]
    # P = [[e11, e12], [e13, e14]], w_xy = (e15, e16)
    ax = (u1 - ml * (e[11] * a1 + e[12] * a2 + e[15])) / total
    ay = (u2 - ml * (e[13] * a1 + e[14] * a2 + e[16])) / total
    return a1, a2, ax, ay


@_jit
def carriage_acceleration_scalar(
    q1: float,
    q2: float,
    qd1: float,
    qd2: float,
    qdd1: float,
    qdd2: float,
    u1: float,
    u2: float,
    p: np.ndarray,
) -> tuple:
    """(ẍc, ÿc) = (u − m1 l (P q̈ + w_xy)) / (m0 + m1): (m0 + m1) ẍc = u1 − m1 Ẍ, X = l n_x."""
    m0, m1, l = p[_M0], p[_M1], p[_L]
    k = _kinematics(q1, q2, qd1, qd2)
    jx1, jy1, jx2, jy2, wx, wy = k[3], k[4], k[6], k[7], k[9], k[10]
    ml = m1 * l
    total = m0 + m1
    return (
        (u1 - ml * (jx1 * qdd1 + jx2 * qdd2 + wx)) / total,
        (u2 - ml * (jy1 * qdd1 + jy2 * qdd2 + wy)) / total,
    )


@_jit
def centre_of_mass_scalar(q1: float, q2: float, p: np.ndarray) -> tuple:
    """Centre of mass relative to the pivot, (X, Y, Z) = l n."""
    t1, t2 = math.tan(q1), math.tan(q2)
    scale = p[_L] / math.sqrt(1.0 + t1 * t1 + t2 * t2)
    return scale * t1, scale * t2, scale


@_jit
def mass_matrix(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """H(q) = μ JᵀJ − k PᵀP of the rigid rod."""
    e = _model_entries(q[0], q[1], 0.0, 0.0, p)
    h11, h12, h22 = e[0], e[1], e[2]
    H = np.empty((2, 2))
    H[0, 0], H[0, 1], H[1, 0], H[1, 1] = h11, h12, h12, h22
    return H


@_jit
def coriolis(q: np.ndarray, qd: np.ndarray, p: np.ndarray) -> np.ndarray:
    """C(q, q̇) = μ Jᵀ w − k Pᵀ w_xy of the rigid rod."""
    entries = _model_entries(q[0], q[1], qd[0], qd[1], p)
    C = np.empty(2)
    C[0], C[1] = entries[3], entries[4]
    return C


@_jit
def gravity(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Z(q) = ∂V/∂q = m1 g l ∂n_z/∂q of the rigid rod."""
    entries = _model_entries(q[0], q[1], 0.0, 0.0, p)
    Z = np.empty(2)
    Z[0], Z[1] = entries[5], entries[6]
    return Z


@_jit
def input_matrix(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """N(q) = −(m1 l / (m0 + m1)) Pᵀ of the rigid rod (not symmetric away from q = 0)."""
    entries = _model_entries(q[0], q[1], 0.0, 0.0, p)
    N = np.empty((2, 2))
    N[0, 0], N[0, 1], N[1, 0], N[1, 1] = entries[7], entries[8], entries[9], entries[10]
    return N


@_jit_inline
def drift_and_gain_scalar(
    q1: float, q2: float, qd1: float, qd2: float, p: np.ndarray
) -> tuple[float, float, float, float, float, float]:
    """(f1, f2, G11, G12, G21, G22) of :func:`drift_and_gain` from scalars, allocation-free."""
    e = _model_entries(q1, q2, qd1, qd2, p)
    h11, h12, h22, C1, C2, Z1, Z2 = e[0], e[1], e[2], e[3], e[4], e[5], e[6]
    n11, n12, n21, n22 = e[7], e[8], e[9], e[10]
    det = h11 * h22 - h12 * h12
    i11, i12, i22 = h22 / det, -h12 / det, h11 / det
    return (
        -(i11 * (C1 + Z1) + i12 * (C2 + Z2)),
        -(i12 * (C1 + Z1) + i22 * (C2 + Z2)),
        i11 * n11 + i12 * n21,
        i11 * n12 + i12 * n22,
        i12 * n11 + i22 * n21,
        i12 * n12 + i22 * n22,
    )


@_jit
def drift_and_gain(x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """f = −H⁻¹ (C + Z) and G = H⁻¹ N of the rigid rod (the controller form, paper eq. 1).

    Parameters
    ----------
    x : ndarray, shape (≥ 4,)
        State; (q1, q2, q̇1, q̇2) are read from x[0:4].
    p : ndarray, shape (4,)
        Packed parameters (m0, m1, l, g).

    Returns
    -------
    f : ndarray, shape (2,)
    G : ndarray, shape (2, 2)
    """
    e = _model_entries(x[0], x[1], x[2], x[3], p)
    h11, h12, h22, C1, C2, Z1, Z2 = e[0], e[1], e[2], e[3], e[4], e[5], e[6]
    n11, n12, n21, n22 = e[7], e[8], e[9], e[10]
    det = h11 * h22 - h12 * h12
    i11, i12, i22 = h22 / det, -h12 / det, h11 / det
    f = np.empty(2)
    f[0] = -(i11 * (C1 + Z1) + i12 * (C2 + Z2))
    f[1] = -(i12 * (C1 + Z1) + i22 * (C2 + Z2))
    G = np.empty((2, 2))
    G[0, 0] = i11 * n11 + i12 * n21
    G[0, 1] = i11 * n12 + i12 * n22
    G[1, 0] = i12 * n11 + i22 * n21
    G[1, 1] = i12 * n12 + i22 * n22
    return f, G


@_jit
def acceleration(x: np.ndarray, u: np.ndarray, d: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Angular acceleration q̈ = H⁻¹ (N u + d − C − Z) of the rigid rod."""
    out = np.empty(2)
    out[0], out[1] = acceleration_scalar(x[0], x[1], x[2], x[3], u[0], u[1], d[0], d[1], p)
    return out


@_jit
def energy(x: np.ndarray, p: np.ndarray) -> float:
    """E = ½ q̇ᵀ H q̇ + m1 g l n_z of the reduced system (conserved at u = d = 0)."""
    e = _model_entries(x[0], x[1], 0.0, 0.0, p)
    h11, h12, h22 = e[0], e[1], e[2]
    qd1, qd2 = x[2], x[3]
    kinetic = 0.5 * (h11 * qd1 * qd1 + 2.0 * h12 * qd1 * qd2 + h22 * qd2 * qd2)
    _, _, Z = centre_of_mass_scalar(x[0], x[1], p)
    return kinetic + p[_M1] * p[_G] * Z
