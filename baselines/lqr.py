"""LQR tracking on the plant linearised about the upright equilibrium (docs/model/plant.md).

The nominal plant is built as a python-control nlsys (:func:`afsmc.plant_iosys.plant_nlsys`) and
linearised about x = 0, u = 0 by :func:`control.linearize` (:func:`afsmc.plant_iosys.linearise`):

    ẋ = A x + B u,   A = [[0, I], [A_q, A_v]],   B = [[0], [B_q]],

where B_q = G(0) = −(4/3) I is invertible and A_v = 0 (C is quadratic in q̇). The gain
K = :func:`control.lqr` (A, B, Q, R) is computed once, in Python, at construction. Tracking
adds a feedforward from the linear model to state feedback on the tracking error:

    u = u_ff + K (x_d − x),   B_q u_ff = ÿ_d − A_q y_d − A_v ẏ_d,   x_d = (y_d, ẏ_d),

so that x_d is an exact trajectory of the linear model and the error obeys
ė_x = (A − B K) e_x there. The compiled kernel only applies the packed K, B_q⁻¹ and
(A_q, A_v). No sliding surface and no adaptation: diag = (NaN, NaN, 0, 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import control
import numba
import numpy as np

from afsmc.controller import STATUS_OK
from afsmc.information import ControllerInformation
from afsmc.layout import ParameterLayout
from afsmc.linalg2 import dot4, matvec_2x2
from afsmc.model_based import ModelBasedController, ModelRule
from afsmc.plant import NOMINAL, PendulumParameters
from afsmc.plant_iosys import linearise
from afsmc.plants.iosys import linearise_plant
from afsmc.registry import split_overrides
from afsmc.validation import checked_array

__all__ = [
    "MODELS",
    "LQRParameters",
    "LinearQuadraticRegulator",
    "feedforward_terms",
    "linearise",
    "lqr_kernel",
    "weight_matrix",
]

LAYOUT = ParameterLayout("lqr", [("K", 8), ("B_inv", 4), ("A_acc", 8)])
"""The packed parameter vector p: K (2×4), B_q⁻¹ (2×2), (A_q, A_v) (2×4), each row by row."""
_K, _BINV, _AQ = (LAYOUT.offset(f) for f in ("K", "B_inv", "A_acc"))
_SIZE = LAYOUT.size

MODELS = ModelRule("lqr")
"""The models the LQR linearises: any built-in compiled one."""


@dataclass(frozen=True)
class LQRParameters:
    """Weights of the LQR cost J = ∫ (e_xᵀ Q e_x + δuᵀ R δu) dt.

    Parameters
    ----------
    Q : float, (4,) or (4, 4)
        State weight (a scalar or vector is the diagonal), symmetric positive semi-definite. Default
        diag(100, 100, 1, 1): a 0.1 rad angle error costs as much as a 1 rad/s rate error.
    R : float, (2,) or (2, 2)
        Input weight (a scalar or vector is the diagonal), symmetric positive definite. Default
        diag(0.01, 0.01) (forces in N). Measured on the paper's case (x0 = (0.2, 0.2, 0, 0),
        20 s, Ts = 1 ms): tail RMS errors over t ∈ [10, 20] s of (9.3e-4, 1.3e-3) rad and a
        peak force of 19.7 N at t = 0; closed-loop poles −11.0 ± 3.6j (twice). Ten times
        smaller R gives 3e-4 rad for a 58 N peak; ten times smaller Q gives 3e-3 rad.
    nominal_model : {"paper", "rigid"}
        Which model is linearised (default the paper's; both have the same H(0), so the same
        linearisation up to round-off).
    """

    Q: tuple[Any, ...] = (100.0, 100.0, 1.0, 1.0)
    R: tuple[Any, ...] = (0.01, 0.01)
    nominal_model: str = "paper"

    def __post_init__(self) -> None:
        MODELS.plant(self.nominal_model)
        for name, n, definite in (("Q", 4, False), ("R", 2, True)):
            matrix = weight_matrix("lqr", name, getattr(self, name), n, definite)
            object.__setattr__(self, name, tuple(tuple(float(v) for v in row) for row in matrix))

    @property
    def Q_matrix(self) -> np.ndarray:
        """Q as a (4, 4) array."""
        return np.array(self.Q)

    @property
    def R_matrix(self) -> np.ndarray:
        """R as a (2, 2) array."""
        return np.array(self.R)


def weight_matrix(owner: str, name: str, value: Any, n: int, definite: bool) -> np.ndarray:
    """An LQR weight as an (n, n) matrix, checked (a scalar or vector is the diagonal).

    Parameters
    ----------
    owner, name : str
        Controller and field named in errors, e.g. ``"lqr"``, ``"Q"``.
    value : float, (n,) or (n, n)
        The weight as given.
    n : int
        Its size.
    definite : bool
        Require positive definite (R) rather than positive semi-definite (Q).

    Returns
    -------
    ndarray, shape (n, n)

    Raises
    ------
    ValueError
        If the shape is wrong, or the matrix is not symmetric or not (semi-)definite.
    """
    if np.ndim(value) <= 1:
        matrix = np.diag(checked_array(owner, name, value, (n,)))
    else:
        matrix = checked_array(owner, name, value, (n, n))
    if not np.allclose(matrix, matrix.T, rtol=0.0, atol=1e-12 * np.abs(matrix).max()):
        raise ValueError(f"{owner}.{name}: got {value!r}, expected a symmetric matrix")
    lowest = np.linalg.eigvalsh(matrix).min()
    if (definite and not lowest > 0) or lowest < -1e-12 * np.abs(matrix).max():
        rule = "positive definite" if definite else "positive semi-definite"
        raise ValueError(f"{owner}.{name}: got {value!r}, expected a {rule} matrix")
    return matrix


def feedforward_terms(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """B_q⁻¹ and (A_q, A_v) of the angle rows: u_ff = B_q⁻¹ (ÿ_d − A_q y_d − A_v ẏ_d).

    Parameters
    ----------
    A, B : ndarray
        A linearisation whose rows 2:4 are the angular accelerations and columns 0:4 the
        angles and rates (the 4-state or the 8-state plant).

    Returns
    -------
    B_inv : ndarray, shape (2, 2)
    A_acc : ndarray, shape (2, 4)
    """
    return np.linalg.inv(B[2:4, :]), A[2:4, 0:4].copy()


@numba.njit(cache=True)
def lqr_kernel(
    t: float,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    u: np.ndarray,
    diag: np.ndarray,
) -> int:
    """u = B_q⁻¹ (ÿ_d − A_q y_d − A_v ẏ_d) + K (x_d − x); stateless (z is empty).

    Scalars only (:mod:`afsmc.linalg2` rounds the products as the former ``@`` did).
    """
    b0 = r[4] - dot4(p, _AQ, r[0], r[1], r[2], r[3])
    b1 = r[5] - dot4(p, _AQ + 4, r[0], r[1], r[2], r[3])
    ff0, ff1 = matvec_2x2(p[_BINV], p[_BINV + 1], p[_BINV + 2], p[_BINV + 3], b0, b1)
    e0, e1, e2, e3 = r[0] - x[0], r[1] - x[1], r[2] - x[2], r[3] - x[3]
    u[0] = ff0 + dot4(p, _K, e0, e1, e2, e3)
    u[1] = ff1 + dot4(p, _K + 4, e0, e1, e2, e3)
    diag[0] = np.nan
    diag[1] = np.nan
    diag[2] = 0.0
    diag[3] = 0.0
    return STATUS_OK


class LinearQuadraticRegulator(ModelBasedController):
    """LQR tracking controller on the nominal plant linearised at the upright equilibrium.

    Parameters
    ----------
    params : LQRParameters, optional
        Weights Q and R (documented defaults).
    nominal : PendulumParameters
        Plant model that is linearised.
    name : str
        Registry name carried into results.

    Attributes
    ----------
    A, B : ndarray
        Linearised model, shapes (4, 4) and (4, 2).
    K : ndarray, shape (2, 4)
        LQR gain, u = −K x minimises the cost on the linear model.
    poles : ndarray, shape (4,)
        Closed-loop eigenvalues of A − B K.
    """

    reusable = True

    model_rule = MODELS
    kernel = staticmethod(lqr_kernel)
    layout = LAYOUT

    def __init__(
        self,
        params: LQRParameters | None = None,
        nominal: PendulumParameters = NOMINAL,
        name: str = "lqr",
    ) -> None:
        self.params = params if params is not None else LQRParameters()
        super().__init__(self.params.nominal_model, nominal, name)
        if self.plant_family == "pendulum":
            self.A, self.B = linearise(self.nominal, self.nominal_model)
        else:
            self.A, self.B = linearise_plant(self.model, self.nominal_packed())
        K, _, poles = control.lqr(self.A, self.B, self.params.Q_matrix, self.params.R_matrix)
        self.K = np.asarray(K)
        self.poles = np.asarray(poles)
        B_inv, A_acc = feedforward_terms(self.A, self.B)
        self._packed = LAYOUT.pack({"K": self.K, "B_inv": B_inv, "A_acc": A_acc})

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return np.zeros(0)

    def information(self) -> ControllerInformation:
        return ControllerInformation(
            drift="the linearisation at x = 0 (A_q, A_v), constant",
            gain="B_q = G(0), constant",
            bounds="none",
            disturbance="none",
            reference="y_d, ẏ_d, ÿ_d (feedforward on the linear model)",
        )

    def described_parameters(self) -> dict[str, Any]:
        return {"Q": self.params.Q, "R": self.params.R}


def make_lqr(**overrides: Any) -> LinearQuadraticRegulator:
    """Registry factory: LQR with ``Q`` and ``R`` overridden by name, plus ``nominal``, ``name``."""
    nominal, name, params = split_overrides("lqr", overrides, LQRParameters.__dataclass_fields__)
    return LinearQuadraticRegulator(LQRParameters(**params), nominal=nominal, name=name)
