"""The 2-D inverted pendulum on an XY carriage (paper §6, DESIGN.md §1).

The reduced equations of motion are

    H(q) q̈ + C(q, q̇) + Z(q) = N(q) u + d                       (paper §6)

and, in the controller's form (paper eq. 1),

    q̈ = f(x) + G(x) u + H⁻¹ d,   f = −H⁻¹ (C + Z),   G = H⁻¹ N,

with x = (q1, q2, q̇1, q̇2). The numeric kernels below are compiled with numba and take
the plant parameters packed as ``p = (m0, m1, l, g)`` so that the sampled-data loop can call
them without Python overhead. :class:`PendulumParameters` is the validated, user-facing form.

Deviations from the printed paper (proved in ``tests/test_plant.py``):

* C1, C2 are OCR-garbled in the paper; the C here is derived from the Lagrangian.
* N is printed with m1 l² / (m0 + m1) and a plus sign; force to torque needs one l, and with
  u_i > 0 pushing the carriage along +X / +Y the sign is minus.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

__all__ = [
    "NOMINAL",
    "PendulumParameters",
    "acceleration",
    "coriolis",
    "drift_and_gain",
    "energy",
    "gravity",
    "input_matrix",
    "mass_matrix",
]


@dataclass(frozen=True)
class PendulumParameters:
    """Physical parameters of the carriage and pendulum.

    Parameters
    ----------
    m0 : float
        Carriage mass, kg (paper: 1).
    m1 : float
        Pendulum mass, kg (paper: 0.5).
    l : float
        Distance from the pivot to the pendulum's centre of mass, m (paper: 0.5).
    g : float
        Gravitational acceleration, m/s² (9.81).

    Raises
    ------
    ValueError
        If any parameter is not a finite positive number.
    """

    m0: float = 1.0
    m1: float = 0.5
    l: float = 0.5
    g: float = 9.81

    def __post_init__(self) -> None:
        for name in ("m0", "m1", "l", "g"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise TypeError(f"PendulumParameters.{name}: got {value!r}, expected a number")
            if not math.isfinite(value) or value <= 0:
                raise ValueError(
                    f"PendulumParameters.{name}: got {value!r}, expected a finite number > 0"
                )

    def scaled(self, m0: float = 1.0, m1: float = 1.0, l: float = 1.0) -> PendulumParameters:
        """Return a copy with m0, m1 and l multiplied by the given factors (mass mismatch)."""
        return PendulumParameters(self.m0 * m0, self.m1 * m1, self.l * l, self.g)

    def as_array(self) -> np.ndarray:
        """Pack as ``(m0, m1, l, g)`` for the compiled kernels."""
        return np.array([self.m0, self.m1, self.l, self.g], dtype=np.float64)


NOMINAL = PendulumParameters()
"""The paper's §6 parameters: m0 = 1 kg, m1 = 0.5 kg, l = 0.5 m, g = 9.81 m/s²."""

_jit = numba.njit(cache=True, fastmath=False)


@_jit
def mass_matrix(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Inertia matrix H(q) of paper §6 (equal to the printed H11, H12, H22)."""
    m0, m1, l = p[0], p[1], p[2]
    c1, s1, c2, s2 = math.cos(q[0]), math.sin(q[0]), math.cos(q[1]), math.sin(q[1])
    ml2 = m1 * l * l
    k = m1 * m1 * l * l / (m0 + m1)
    H = np.empty((2, 2))
    H[0, 0] = ml2 * (1.0 / 3.0 + c2 * c2 + s1 * s1 * s2 * s2) - k * (
        c1 * c1 * c2 * c2 + s1 * s1 * s2 * s2
    )
    H[0, 1] = (2.0 * k - ml2) * c1 * s1 * c2 * s2
    H[1, 0] = H[0, 1]
    H[1, 1] = ml2 * (1.0 / 3.0 + s2 * s2 + c1 * c1 * c2 * c2) - k * (
        s1 * s1 * s2 * s2 + c1 * c1 * c2 * c2
    )
    return H


@_jit
def coriolis(q: np.ndarray, qd: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Centripetal and Coriolis terms C(q, q̇), derived from the Lagrangian (DESIGN.md §1)."""
    m0, m1, l = p[0], p[1], p[2]
    c1, s1, c2, s2 = math.cos(q[0]), math.sin(q[0]), math.cos(q[1]), math.sin(q[1])
    ml2 = m1 * l * l
    k = m1 * m1 * l * l / (m0 + m1)
    sq = qd[0] * qd[0] + qd[1] * qd[1]
    cross = qd[0] * qd[1]
    C = np.empty(2)
    C[0] = (
        ml2 * s1 * c1 * s2 * s2 * sq
        - 2.0 * ml2 * c1 * c1 * s2 * c2 * cross
        + k * (s1 * c1 * (c2 * c2 - s2 * s2) * sq + 2.0 * s2 * c2 * (c1 * c1 - s1 * s1) * cross)
    )
    C[1] = (
        ml2 * s2 * c2 * s1 * s1 * sq
        - 2.0 * ml2 * c2 * c2 * s1 * c1 * cross
        + k * (s2 * c2 * (c1 * c1 - s1 * s1) * sq + 2.0 * s1 * c1 * (c2 * c2 - s2 * s2) * cross)
    )
    return C


@_jit
def gravity(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Gravity term Z(q) = −m1 g l (s1 c2, c1 s2) of paper §6."""
    m1, l, g = p[1], p[2], p[3]
    c1, s1, c2, s2 = math.cos(q[0]), math.sin(q[0]), math.cos(q[1]), math.sin(q[1])
    Z = np.empty(2)
    Z[0] = -m1 * g * l * s1 * c2
    Z[1] = -m1 * g * l * c1 * s2
    return Z


@_jit
def input_matrix(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Force-to-torque matrix N(q) = −(m1 l / (m0 + m1)) [[c1 c2, −s1 s2], [−s1 s2, c1 c2]]."""
    m0, m1, l = p[0], p[1], p[2]
    c1, s1, c2, s2 = math.cos(q[0]), math.sin(q[0]), math.cos(q[1]), math.sin(q[1])
    a = -m1 * l / (m0 + m1)
    N = np.empty((2, 2))
    N[0, 0] = a * c1 * c2
    N[0, 1] = -a * s1 * s2
    N[1, 0] = -a * s1 * s2
    N[1, 1] = a * c1 * c2
    return N


@_jit
def _solve2(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve the 2x2 system A y = b by Cramer's rule (b may be a vector or a 2xk matrix)."""
    det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    inv = np.empty((2, 2))
    inv[0, 0] = A[1, 1] / det
    inv[0, 1] = -A[0, 1] / det
    inv[1, 0] = -A[1, 0] / det
    inv[1, 1] = A[0, 0] / det
    return inv @ b


@_jit
def drift_and_gain(x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The controller-form functions of paper eq. 1: f = −H⁻¹(C + Z) and G = H⁻¹ N.

    Parameters
    ----------
    x : ndarray, shape (4,)
        State (q1, q2, q̇1, q̇2).
    p : ndarray, shape (4,)
        Packed parameters (m0, m1, l, g).

    Returns
    -------
    f : ndarray, shape (2,)
    G : ndarray, shape (2, 2)
    """
    q = x[:2]
    qd = x[2:4]
    H = mass_matrix(q, p)
    f = -_solve2(H, coriolis(q, qd, p) + gravity(q, p))
    G = _solve2(H, input_matrix(q, p))
    return f, G


@_jit
def acceleration(x: np.ndarray, u: np.ndarray, d: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Angular acceleration q̈ = H⁻¹ (N u + d − C − Z) of the true plant."""
    q = x[:2]
    qd = x[2:4]
    H = mass_matrix(q, p)
    rhs = input_matrix(q, p) @ u + d - coriolis(q, qd, p) - gravity(q, p)
    return _solve2(H, rhs)


@_jit
def energy(x: np.ndarray, p: np.ndarray) -> float:
    """Mechanical energy E = ½ q̇ᵀ H q̇ + m1 g l c1 c2 of the reduced system (conserved at u = d = 0)."""
    q = x[:2]
    qd = x[2:4]
    H = mass_matrix(q, p)
    kinetic = 0.5 * (qd @ (H @ qd))
    return kinetic + p[1] * p[3] * p[2] * math.cos(q[0]) * math.cos(q[1])
