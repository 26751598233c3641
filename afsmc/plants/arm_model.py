"""The two-link planar manipulator of Slotine & Li (Applied Nonlinear Control, Ex. 9.1–9.2).

A horizontal arm (no gravity) with a payload rigidly fixed to its second link:

    H(q) q̈ + C(q, q̇) q̇ = τ + d

    H11 = a1 + 2 a3 cos q2 + 2 a4 sin q2,   H12 = H21 = a2 + a3 cos q2 + a4 sin q2,   H22 = a2,
    h   = a3 sin q2 − a4 cos q2,            C = [[−h q̇2, −h (q̇1 + q̇2)], [h q̇1, 0]],

    a1 = I1 + m1 lc1² + Ie + me lce² + me l1²,   a2 = Ie + me lce²,
    a3 = me l1 lce cos δe,                        a4 = me l1 lce sin δe.

In the controller form of Lin & Chen's eq. 1, q̈ = f(x) + G(x) u + H⁻¹ d with f = −H⁻¹ C q̇ and
G = H⁻¹, symmetric positive definite. The derivation (Lagrangian of the two links and the
payload) is in ``docs/model/arm.md``. The compiled kernels take the packed parameters
``p = (a1, a2, a3, a4)``; :class:`ArmParameters` is the validated, physical form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numba
import numpy as np

from afsmc.layout import ParameterLayout
from afsmc.validation import checked_number

__all__ = [
    "ARM_LAYOUT",
    "ARM_NOMINAL",
    "ArmParameters",
    "acceleration",
    "acceleration_scalar",
    "coriolis_matrix",
    "drift_and_gain",
    "drift_and_gain_scalar",
    "inverse_dynamics_scalar",
    "kinetic_energy",
    "mass_matrix",
]


@dataclass(frozen=True)
class ArmParameters:
    """Physical parameters of the arm and its payload (SI units; Slotine & Li Ex. 9.2).

    Parameters
    ----------
    m1 : float
        Mass of link 1, kg (1).
    l1 : float
        Length of link 1, m (1).
    me : float
        Mass of link 2 with its payload, kg (2); the payload axis of a study scales it.
    delta_e : float
        Angle of the payload's centre of mass from link 2's axis, measured clockwise (the
        centre of mass is at absolute angle q1 + q2 − δe), rad (30° = π/6).
    I1 : float
        Moment of inertia of link 1 about its centre of mass, kg m² (0.12).
    lc1 : float
        Distance from joint 1 to link 1's centre of mass, m (0.5).
    Ie : float
        Moment of inertia of link 2 with its payload about its centre of mass, kg m² (0.25).
    lce : float
        Distance from joint 2 to the payload's centre of mass, m (0.6).

    Raises
    ------
    ValueError
        If a parameter is not a finite number, or a mass, length or inertia is not > 0.
    """

    m1: float = 1.0
    l1: float = 1.0
    me: float = 2.0
    delta_e: float = math.pi / 6.0
    I1: float = 0.12
    lc1: float = 0.5
    Ie: float = 0.25
    lce: float = 0.6

    def __post_init__(self) -> None:
        for item in fields(self):
            # δe is an angle of any sign; every mass, length and inertia must be > 0
            low = -math.inf if item.name == "delta_e" else 0.0
            value = checked_number("arm", item.name, getattr(self, item.name), low, strict=True)
            object.__setattr__(self, item.name, value)

    def scaled(self, **factors: float) -> ArmParameters:
        """These parameters with some multiplied by factors, e.g. ``scaled(me=1.5)``.

        Raises
        ------
        ValueError
            If a factor is not a number (a bool is not).
        """
        for name, factor in factors.items():
            if isinstance(factor, bool) or not isinstance(factor, (int, float, np.number)):
                raise ValueError(f"arm.scaled: factor of {name} got {factor!r}, expected a number")
        return replace(self, **{name: getattr(self, name) * f for name, f in factors.items()})

    def as_array(self) -> np.ndarray:
        """The packed vector (a1, a2, a3, a4) the compiled kernels take."""
        a1 = (
            self.I1 + self.m1 * self.lc1**2 + self.Ie + self.me * self.lce**2 + self.me * self.l1**2
        )
        a2 = self.Ie + self.me * self.lce**2
        a3 = self.me * self.l1 * self.lce * math.cos(self.delta_e)
        a4 = self.me * self.l1 * self.lce * math.sin(self.delta_e)
        return np.array([a1, a2, a3, a4], dtype=np.float64)


ARM_LAYOUT = ParameterLayout("arm", (("a1", 1), ("a2", 1), ("a3", 1), ("a4", 1)))
"""The packed arm vector p of every arm kernel."""

ARM_NOMINAL = ArmParameters()
"""Slotine & Li's Ex. 9.2 arm: a = (3.34, 0.97, 0.6√3 ≈ 1.0392, 0.6)."""

_jit = numba.njit(cache=True)
_jit_inline = numba.njit(cache=True, inline="always")
"""For the scalar cores of the simulator's RK4 stages and the model-based kernels: compiled
into their callers, where the compiler shares the parameter-only terms (m1 l², m1² l²/(m0 + m1),
…) between the four stages of a step instead of recomputing them in each call; the same
operations on the same values, so every result is unchanged."""


@_jit_inline
def _entries(q2: float, p: np.ndarray) -> tuple:
    """H11, H12, H22 and h at q2 (the terms every other function is built from)."""
    c2, s2 = math.cos(q2), math.sin(q2)
    a1, a2, a3, a4 = p[0], p[1], p[2], p[3]
    h12 = a2 + a3 * c2 + a4 * s2
    h11 = a1 + 2.0 * a3 * c2 + 2.0 * a4 * s2
    h = a3 * s2 - a4 * c2
    return h11, h12, a2, h


@_jit_inline
def drift_and_gain_scalar(
    q1: float, q2: float, qd1: float, qd2: float, p: np.ndarray
) -> tuple[float, float, float, float, float, float]:
    """(f1, f2, G11, G12, G21, G22) with f = −H⁻¹ C q̇ and G = H⁻¹, allocation-free."""
    h11, h12, h22, h = _entries(q2, p)
    det = h11 * h22 - h12 * h12  # H is positive definite: det > 0
    g00, g01, g11 = h22 / det, -h12 / det, h11 / det
    c0 = -h * qd2 * qd1 - h * (qd1 + qd2) * qd2  # (C q̇)_1
    c1 = h * qd1 * qd1  # (C q̇)_2
    return -(g00 * c0 + g01 * c1), -(g01 * c0 + g11 * c1), g00, g01, g01, g11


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
) -> tuple[float, float]:
    """q̈ = H⁻¹ (τ + d − C q̇) from scalars, allocation-free (the simulator's hot path)."""
    h11, h12, h22, h = _entries(q2, p)
    det = h11 * h22 - h12 * h12
    b0 = u1 + d1 + h * qd2 * qd1 + h * (qd1 + qd2) * qd2
    b1 = u2 + d2 - h * qd1 * qd1
    return (h22 * b0 - h12 * b1) / det, (h11 * b1 - h12 * b0) / det


@_jit
def inverse_dynamics_scalar(
    q2: float, qd1: float, qd2: float, v1: float, v2: float, p: np.ndarray
) -> tuple[float, float]:
    """τ = H(q) v + C(q, q̇) q̇ in scalars, allocation-free (the computed-torque law's model).

    Parameters
    ----------
    q2 : float
        Elbow angle, rad (H and C do not depend on q1).
    qd1, qd2 : float
        Joint rates, rad/s.
    v1, v2 : float
        The joint acceleration v, rad/s².
    p : ndarray, shape (4,)
        The arm's packed (a1, a2, a3, a4).

    Returns
    -------
    tuple of float
        The joint torques (τ1, τ2), N m.
    """
    h11, h12, h22, h = _entries(q2, p)
    tau1 = h11 * v1 + h12 * v2 - h * qd2 * qd1 - h * (qd1 + qd2) * qd2
    tau2 = h12 * v1 + h22 * v2 + h * qd1 * qd1
    return tau1, tau2


@_jit
def mass_matrix(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Inertia matrix H(q) (Slotine & Li eq. 9.2)."""
    h11, h12, h22, _ = _entries(q[1], p)
    H = np.empty((2, 2))
    H[0, 0], H[0, 1], H[1, 0], H[1, 1] = h11, h12, h12, h22
    return H


@_jit
def coriolis_matrix(q: np.ndarray, qd: np.ndarray, p: np.ndarray) -> np.ndarray:
    """C(q, q̇) with Ḣ − 2C skew-symmetric (Slotine & Li eq. 9.2)."""
    _, _, _, h = _entries(q[1], p)
    C = np.empty((2, 2))
    C[0, 0], C[0, 1] = -h * qd[1], -h * (qd[0] + qd[1])
    C[1, 0], C[1, 1] = h * qd[0], 0.0
    return C


@_jit
def drift_and_gain(x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """f = −H⁻¹ C q̇ and G = H⁻¹ at x = (q1, q2, q̇1, q̇2) (Lin & Chen eq. 1's form)."""
    f = np.empty(2)
    G = np.empty((2, 2))
    f[0], f[1], G[0, 0], G[0, 1], G[1, 0], G[1, 1] = drift_and_gain_scalar(
        x[0], x[1], x[2], x[3], p
    )
    return f, G


@_jit
def acceleration(x: np.ndarray, u: np.ndarray, d: np.ndarray, p: np.ndarray) -> np.ndarray:
    """q̈ at x = (q1, q2, q̇1, q̇2) under joint torques u and disturbance torques d, N m."""
    out = np.empty(2)
    out[0], out[1] = acceleration_scalar(x[0], x[1], x[2], x[3], u[0], u[1], d[0], d[1], p)
    return out


@_jit
def kinetic_energy(x: np.ndarray, p: np.ndarray) -> float:
    """½ q̇ᵀ H(q) q̇, J (the arm's only energy: it moves in a horizontal plane)."""
    H = mass_matrix(x[0:2], p)
    qd = x[2:4]
    return 0.5 * (
        qd[0] * (H[0, 0] * qd[0] + H[0, 1] * qd[1]) + qd[1] * (H[1, 0] * qd[0] + H[1, 1] * qd[1])
    )
