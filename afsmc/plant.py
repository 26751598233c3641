"""The 2-D inverted pendulum on an XY carriage (paper §6; derivation in docs/model/plant.md).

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

from afsmc.layout import ParameterLayout
from afsmc.linalg2 import matmul_2x2, matvec_2x2

__all__ = [
    "NOMINAL",
    "PLANT_LAYOUT",
    "PendulumParameters",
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
        """Pack as ``(m0, m1, l, g)`` (:data:`PLANT_LAYOUT`) for the compiled kernels."""
        return PLANT_LAYOUT.pack({"m0": self.m0, "m1": self.m1, "l": self.l, "g": self.g})


PLANT_LAYOUT = ParameterLayout("plant", (("m0", 1), ("m1", 1), ("l", 1), ("g", 1)))
"""The packed plant vector p of every plant kernel (paper model and rigid rod)."""
_M0, _M1, _L, _G = (PLANT_LAYOUT.offset(name) for name in ("m0", "m1", "l", "g"))

NOMINAL = PendulumParameters()
"""The paper's §6 parameters: m0 = 1 kg, m1 = 0.5 kg, l = 0.5 m, g = 9.81 m/s²."""

_jit = numba.njit(cache=True)
_jit_inline = numba.njit(cache=True, inline="always")
"""For the scalar cores of the simulator's RK4 stages and the model-based kernels: compiled
into their callers, where the compiler shares the parameter-only terms (m1 l², m1² l²/(m0 + m1),
…) between the four stages of a step instead of recomputing them in each call; the same
operations on the same values, so every result is unchanged."""


# Scalar cores (no allocation: the simulator's RK4 calls them four times per step); the
# array-valued functions below wrap them, so there is one formula for each term.


@_jit_inline
def _mass_entries(c1: float, s1: float, c2: float, s2: float, p: np.ndarray) -> tuple:
    m0, m1, l = p[_M0], p[_M1], p[_L]
    ml2 = m1 * l * l
    k = m1 * m1 * l * l / (m0 + m1)
    h11 = ml2 * (1.0 / 3.0 + c2 * c2 + s1 * s1 * s2 * s2) - k * (
        c1 * c1 * c2 * c2 + s1 * s1 * s2 * s2
    )
    h12 = (2.0 * k - ml2) * c1 * s1 * c2 * s2
    h22 = ml2 * (1.0 / 3.0 + s2 * s2 + c1 * c1 * c2 * c2) - k * (
        s1 * s1 * s2 * s2 + c1 * c1 * c2 * c2
    )
    return h11, h12, h22


@_jit_inline
def _coriolis_entries(
    c1: float, s1: float, c2: float, s2: float, qd1: float, qd2: float, p: np.ndarray
) -> tuple:
    m0, m1, l = p[_M0], p[_M1], p[_L]
    ml2 = m1 * l * l
    k = m1 * m1 * l * l / (m0 + m1)
    sq = qd1 * qd1 + qd2 * qd2
    cross = qd1 * qd2
    C1 = (
        ml2 * s1 * c1 * s2 * s2 * sq
        - 2.0 * ml2 * c1 * c1 * s2 * c2 * cross
        + k * (s1 * c1 * (c2 * c2 - s2 * s2) * sq + 2.0 * s2 * c2 * (c1 * c1 - s1 * s1) * cross)
    )
    C2 = (
        ml2 * s2 * c2 * s1 * s1 * sq
        - 2.0 * ml2 * c2 * c2 * s1 * c1 * cross
        + k * (s2 * c2 * (c1 * c1 - s1 * s1) * sq + 2.0 * s1 * c1 * (c2 * c2 - s2 * s2) * cross)
    )
    return C1, C2


@_jit_inline
def _gravity_entries(c1: float, s1: float, c2: float, s2: float, p: np.ndarray) -> tuple:
    mgl = p[_M1] * p[_G] * p[_L]
    return -mgl * s1 * c2, -mgl * c1 * s2


@_jit_inline
def _input_entries(c1: float, s1: float, c2: float, s2: float, p: np.ndarray) -> tuple:
    a = -p[_M1] * p[_L] / (p[_M0] + p[_M1])
    return a * c1 * c2, -a * s1 * s2  # N11 = N22, N12 = N21


@_jit
def _trig(q: np.ndarray) -> tuple:
    return math.cos(q[0]), math.sin(q[0]), math.cos(q[1]), math.sin(q[1])


@_jit
def mass_matrix(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Inertia matrix H(q) of paper §6 (equal to the printed H11, H12, H22)."""
    c1, s1, c2, s2 = _trig(q)
    h11, h12, h22 = _mass_entries(c1, s1, c2, s2, p)
    H = np.empty((2, 2))
    H[0, 0], H[0, 1], H[1, 0], H[1, 1] = h11, h12, h12, h22
    return H


@_jit
def coriolis(q: np.ndarray, qd: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Centripetal and Coriolis terms C(q, q̇), derived from the Lagrangian (docs/model/plant.md)."""
    c1, s1, c2, s2 = _trig(q)
    C = np.empty(2)
    C[0], C[1] = _coriolis_entries(c1, s1, c2, s2, qd[0], qd[1], p)
    return C


@_jit
def gravity(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Gravity term Z(q) = −m1 g l (s1 c2, c1 s2) of paper §6."""
    Z = np.empty(2)
    c1, s1, c2, s2 = _trig(q)
    Z[0], Z[1] = _gravity_entries(c1, s1, c2, s2, p)
    return Z


@_jit
def input_matrix(q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Force-to-torque matrix N(q) = −(m1 l / (m0 + m1)) [[c1 c2, −s1 s2], [−s1 s2, c1 c2]]."""
    c1, s1, c2, s2 = _trig(q)
    n_diag, n_off = _input_entries(c1, s1, c2, s2, p)
    N = np.empty((2, 2))
    N[0, 0], N[0, 1], N[1, 0], N[1, 1] = n_diag, n_off, n_off, n_diag
    return N


@_jit_inline
def drift_and_gain_scalar(
    q1: float, q2: float, qd1: float, qd2: float, p: np.ndarray
) -> tuple[float, float, float, float, float, float]:
    """(f1, f2, G11, G12, G21, G22) of :func:`drift_and_gain` from scalars, allocation-free.

    f = −H⁻¹ (C + Z) and G = H⁻¹ N with H⁻¹ by Cramer's rule; the products round as
    :mod:`afsmc.linalg2` documents (the same numbers as the former BLAS-backed version).
    """
    c1, s1, c2, s2 = math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2)
    h11, h12, h22 = _mass_entries(c1, s1, c2, s2, p)
    C1, C2 = _coriolis_entries(c1, s1, c2, s2, qd1, qd2, p)
    Z1, Z2 = _gravity_entries(c1, s1, c2, s2, p)
    n_diag, n_off = _input_entries(c1, s1, c2, s2, p)
    det = h11 * h22 - h12 * h12  # H is positive definite: det > 0
    i00, i01, i10, i11 = h22 / det, -h12 / det, -h12 / det, h11 / det
    y0, y1 = matvec_2x2(i00, i01, i10, i11, C1 + Z1, C2 + Z2)
    g00, g01, g10, g11 = matmul_2x2(i00, i01, i10, i11, n_diag, n_off, n_off, n_diag)
    return -y0, -y1, g00, g01, g10, g11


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
    f = np.empty(2)
    G = np.empty((2, 2))
    f[0], f[1], G[0, 0], G[0, 1], G[1, 0], G[1, 1] = drift_and_gain_scalar(
        x[0], x[1], x[2], x[3], p
    )
    return f, G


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
    """q̈ = H⁻¹ (N u + d − C − Z) from scalars, allocation-free (the simulator's hot path)."""
    c1, s1, c2, s2 = math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2)
    h11, h12, h22 = _mass_entries(c1, s1, c2, s2, p)
    C1, C2 = _coriolis_entries(c1, s1, c2, s2, qd1, qd2, p)
    Z1, Z2 = _gravity_entries(c1, s1, c2, s2, p)
    n_diag, n_off = _input_entries(c1, s1, c2, s2, p)
    b1 = n_diag * u1 + n_off * u2 + d1 - C1 - Z1
    b2 = n_off * u1 + n_diag * u2 + d2 - C2 - Z2
    det = h11 * h22 - h12 * h12
    return (h22 * b1 - h12 * b2) / det, (h11 * b2 - h12 * b1) / det


@_jit_inline
def _carriage_from_trig(
    c1: float,
    s1: float,
    c2: float,
    s2: float,
    qd1: float,
    qd2: float,
    qdd1: float,
    qdd2: float,
    u1: float,
    u2: float,
    p: np.ndarray,
) -> tuple:
    sq = qd1 * qd1 + qd2 * qd2
    cross = 2.0 * qd1 * qd2
    Xdd = c1 * c2 * qdd1 - s1 * s2 * qdd2 - s1 * c2 * sq - c1 * s2 * cross
    Ydd = -s1 * s2 * qdd1 + c1 * c2 * qdd2 - c1 * s2 * sq - s1 * c2 * cross
    ml = p[_M1] * p[_L]
    total = p[_M0] + p[_M1]
    return (u1 - ml * Xdd) / total, (u2 - ml * Ydd) / total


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
    """(q̈1, q̈2, ẍc, ÿc) in one pass (one set of sines and cosines; the simulator's RK4).

    q̈ is computed exactly as :func:`acceleration_scalar` computes it (same operations, same
    order), the carriage as :func:`carriage_acceleration_scalar`.
    """
    c1, s1, c2, s2 = math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2)
    h11, h12, h22 = _mass_entries(c1, s1, c2, s2, p)
    C1, C2 = _coriolis_entries(c1, s1, c2, s2, qd1, qd2, p)
    Z1, Z2 = _gravity_entries(c1, s1, c2, s2, p)
    n_diag, n_off = _input_entries(c1, s1, c2, s2, p)
    b1 = n_diag * u1 + n_off * u2 + d1 - C1 - Z1
    b2 = n_off * u1 + n_diag * u2 + d2 - C2 - Z2
    det = h11 * h22 - h12 * h12
    a1, a2 = (h22 * b1 - h12 * b2) / det, (h11 * b2 - h12 * b1) / det
    ax, ay = _carriage_from_trig(c1, s1, c2, s2, qd1, qd2, a1, a2, u1, u2, p)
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
    """(ẍc, ÿc) from (m0 + m1) ẍc = u1 − m1 Ẍ, (m0 + m1) ÿc = u2 − m1 Ÿ (the dropped carriage).

    X = l s1 c2, Y = l c1 s2 (the kinematics that reproduce the printed H, Z, N), so
    Ẍ = l (c1 c2 q̈1 − s1 s2 q̈2 − s1 c2 (q̇1² + q̇2²) − 2 c1 s2 q̇1 q̇2) and Ÿ = l (−s1 s2 q̈1 + c1 c2 q̈2
    − c1 s2 (q̇1² + q̇2²) − 2 s1 c2 q̇1 q̇2).
    """
    c1, s1, c2, s2 = math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2)
    return _carriage_from_trig(c1, s1, c2, s2, qd1, qd2, qdd1, qdd2, u1, u2, p)


@_jit
def centre_of_mass_scalar(q1: float, q2: float, p: np.ndarray) -> tuple:
    """Centre of mass relative to the pivot, (X, Y, Z) = l (s1 c2, c1 s2, c1 c2)."""
    c1, s1, c2, s2 = math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2)
    return p[_L] * s1 * c2, p[_L] * c1 * s2, p[_L] * c1 * c2


@_jit
def acceleration(x: np.ndarray, u: np.ndarray, d: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Angular acceleration q̈ = H⁻¹ (N u + d − C − Z) of the true plant."""
    out = np.empty(2)
    out[0], out[1] = acceleration_scalar(x[0], x[1], x[2], x[3], u[0], u[1], d[0], d[1], p)
    return out


@_jit
def energy(x: np.ndarray, p: np.ndarray) -> float:
    """Energy E = ½ q̇ᵀ H q̇ + m1 g l c1 c2 of the reduced system (conserved at u = d = 0)."""
    q = x[:2]
    qd = x[2:4]
    H = mass_matrix(q, p)
    kinetic = 0.5 * (qd @ (H @ qd))
    return kinetic + p[_M1] * p[_G] * p[_L] * math.cos(q[0]) * math.cos(q[1])
