"""LQR on the full 8-state linearisation with the carriage (``lqr-carriage``).

The paper's setting, and every other controller here, regulates the pendulum's angles only and
lets the carriage go wherever the forces push it: tens of metres in the 20 s §6 case. This is
the controller a control engineer would put on a real XY table. The full plant, states
x = (q1, q2, q̇1, q̇2, xc, yc, ẋc, ẏc), is built as a python-control nlsys
(:func:`afsmc.plant_iosys.plant_nlsys` with ``carriage=True``) and linearised about x = 0, u = 0 by
:func:`control.linearize`:

    q̈ = A_q q + B_q u,   ẍc = A_c q + B_c u,
    A_c = −(m1 l / (m0 + m1)) A_q,   B_c = (I − m1 l B_q) / (m0 + m1)

(the carriage row is (m0 + m1) ẍc = u − m1 l q̈ at the upright), and
K = :func:`control.lqr` (A, B, Q, R) on all 8 states. Tracking the angle reference y_d needs a
carriage that moves: on the linear model, the feedforward u_ff = B_q⁻¹ (ÿ_d − A_q y_d) of
:mod:`baselines.lqr` makes y_d exact and accelerates the carriage by
a_d = A_c y_d + B_c u_ff = M y_d + M3 ÿ_d. For a sinusoidal reference
y_d,i = c_i + A_i sin(ω_i t + φ_i) the bounded (periodic) carriage trajectory with that
acceleration is

    x_c,d = Σ_i (M3_{:,i} − M_{:,i} / ω_i²) (y_d,i − c_i),   ẋ_c,d = Σ_i (same) ẏ_d,i,

an oscillation about the carriage's start (about ±2.2 m and ±3.3 m for the paper's reference:
the physics of tilting a pendulum 0.2–0.3 rad back and forth at 1 rad/s, not a design choice).
The controller applies u = u_ff + K (x_d − x) with x_d = (y_d, ẏ_d, start + x_c,d, ẋ_c,d), so
the carriage is held on that oscillation instead of drifting away. The reference's ω_i and c_i
are parameters (default the paper's printed reference, ω = (1, 1), c = (0, 0)); a constant
offset c_i ≠ 0 needs a constantly accelerating carriage, so its share of the carriage motion is
not tracked (the carriage target stays at the oscillation about the start).

The carriage start (xc, yc at t = 0) is the controller state z (constant). No sliding surface
and no adaptation: diag = (NaN, NaN, 0, 0).

Measured in the paper's §6 case (20 s, Ts = 1 ms): the carriage stays within 3.79 m of its
start on both plants (lqr: 47.8 m, AFSMC: 66.4 m), so it holds a ±5 m track that every other
controller leaves after about 2.2 s. The price is tracking: tail RMS (6.1e-3, 1.0e-2) rad on
the paper plant, (1.6e-3, 7.2e-3) rad on the rigid one, against lqr's (9.3e-4, 1.3e-3): the
carriage is held on the *linear* model's trajectory, which the nonlinear pendulum does not
follow exactly. The peak force, 68.6 N at t = 0, comes from the carriage target starting
3.3 m from the carriage (the reference's q2(0) = π/10); with 25 N saturation it still holds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import control
import numba
import numpy as np

from afsmc.controller import N_STATES, STATUS_OK
from afsmc.information import ControllerInformation
from afsmc.layout import ParameterLayout
from afsmc.model_based import ModelBasedController, ModelRule
from afsmc.plant import NOMINAL, PendulumParameters
from afsmc.registry import split_overrides
from afsmc.validation import checked_array, checked_number
from baselines.lqr import feedforward_terms, linearise, weight_matrix

__all__ = ["MODELS", "CarriageLQR", "CarriageLQRParameters", "lqr_carriage_kernel"]

LAYOUT = ParameterLayout(
    "lqr-carriage",
    [("K", 16), ("B_inv", 4), ("A_acc", 8), ("carriage_map", 4), ("reference_offset", 2)],
)
"""The packed p: K (2×8), B_q⁻¹ (2×2), (A_q, A_v) (2×4), carriage map (2×2), offset (2)."""
_K, _BINV, _AQ, _CMAP, _OFFSET = (
    LAYOUT.offset(f) for f in ("K", "B_inv", "A_acc", "carriage_map", "reference_offset")
)
_SIZE = LAYOUT.size

MODELS = ModelRule("lqr-carriage", families=("pendulum",), typed={"pendulum": PendulumParameters})
"""The models the carriage LQR linearises: the built-in pendulum ones (the carriage row is the
pendulum's), with :class:`~afsmc.plant.PendulumParameters`."""


@dataclass(frozen=True)
class CarriageLQRParameters:
    """Weights of J = ∫ (e_xᵀ Q e_x + δuᵀ R δu) dt on the 8 states, and the reference's shape.

    Parameters
    ----------
    Q : float, (8,) or (8, 8)
        State weight on (q1, q2, q̇1, q̇2, xc, yc, ẋc, ẏc) errors. Default
        diag(100, 100, 1, 1, 1, 1, 1, 1): the angle weights of ``lqr`` (a 0.1 rad error costs
        what a 1 rad/s rate error costs), and 1 per m² and (m/s)² on the carriage, so a 1 m
        carriage error costs what a 0.1 rad angle error costs. The carriage poles come out at
        about −0.83 ± 0.47j (time constant 1.2 s: it is reined in within seconds, well below
        the reference's 1 rad/s, so the angle loop, poles −10.4 and −13.6, is left alone).
    R : float, (2,) or (2, 2)
        Input weight, default diag(0.01, 0.01) as ``lqr``.
    reference_omega : (2,)
        ω_i of the angle reference, rad/s (default 1, the paper's); > 0.
    reference_offset : (2,)
        c_i of the angle reference, rad (default 0).
    nominal_model : {"paper", "rigid"}
        Model that is linearised (both have the same linearisation).
    """

    Q: tuple[Any, ...] = (100.0, 100.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    R: tuple[Any, ...] = (0.01, 0.01)
    reference_omega: tuple[float, float] = (1.0, 1.0)
    reference_offset: tuple[float, float] = (0.0, 0.0)
    nominal_model: str = "paper"

    def __post_init__(self) -> None:
        MODELS.plant(self.nominal_model)
        for name, n, definite in (("Q", N_STATES, False), ("R", 2, True)):
            matrix = weight_matrix("lqr-carriage", name, getattr(self, name), n, definite)
            object.__setattr__(self, name, tuple(tuple(float(v) for v in row) for row in matrix))
        omega = checked_array(
            "lqr-carriage", "reference_omega", self.reference_omega, (2,), 0.0, True
        )
        offset = checked_array("lqr-carriage", "reference_offset", self.reference_offset, (2,))
        object.__setattr__(self, "reference_omega", (float(omega[0]), float(omega[1])))
        object.__setattr__(self, "reference_offset", (float(offset[0]), float(offset[1])))


@numba.njit(cache=True)
def lqr_carriage_kernel(
    t: float,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    u: np.ndarray,
    diag: np.ndarray,
) -> int:
    """u = B_q⁻¹ (ÿ_d − A_q y_d − A_v ẏ_d) + K (x_d − x) on all 8 states (module docstring).

    z = carriage start (xc(0), yc(0)), constant. Allocation-free.
    """
    for i in range(2):
        # feedforward: B_q⁻¹ (ÿ_d − (A_q, A_v) (y_d, ẏ_d))
        ff = 0.0
        for j in range(2):
            acc = r[4 + j]
            for m in range(4):
                acc -= p[_AQ + 4 * j + m] * r[m]
            ff += p[_BINV + 2 * i + j] * acc
        u[i] = ff
    for i in range(2):
        fb = 0.0
        for m in range(4):  # angles and rates
            fb += p[_K + 8 * i + m] * (r[m] - x[m])
        for a in range(2):  # carriage position and speed along axis a
            pos = z[a]
            vel = 0.0
            for j in range(2):
                pos += p[_CMAP + 2 * a + j] * (r[j] - p[_OFFSET + j])
                vel += p[_CMAP + 2 * a + j] * r[2 + j]
            fb += p[_K + 8 * i + 4 + a] * (pos - x[4 + a])
            fb += p[_K + 8 * i + 6 + a] * (vel - x[6 + a])
        u[i] += fb
    diag[0] = np.nan
    diag[1] = np.nan
    diag[2] = 0.0
    diag[3] = 0.0
    return STATUS_OK


class CarriageLQR(ModelBasedController):
    """LQR on the 8-state linearisation: angle tracking with the carriage held near its start.

    Parameters
    ----------
    params : CarriageLQRParameters, optional
        Weights and the reference's ω and offset (documented defaults).
    nominal : PendulumParameters
        Plant parameters that are linearised.
    name : str
        Registry name carried into results.

    Attributes
    ----------
    A, B : ndarray
        Linearised full plant, shapes (8, 8) and (8, 2).
    K : ndarray, shape (2, 8)
        LQR gain.
    poles : ndarray, shape (8,)
        Closed-loop eigenvalues of A − B K.
    carriage_map : ndarray, shape (2, 2)
        x_c,d = carriage_map (y_d − c) (module docstring).
    """

    reusable = True

    model_rule = MODELS
    kernel = staticmethod(lqr_carriage_kernel)
    layout = LAYOUT

    def __init__(
        self,
        params: CarriageLQRParameters | None = None,
        nominal: PendulumParameters = NOMINAL,
        name: str = "lqr-carriage",
    ) -> None:
        self.params = params if params is not None else CarriageLQRParameters()
        super().__init__(self.params.nominal_model, nominal, name)
        self.A, self.B = linearise(self.nominal, self.nominal_model, carriage=True)
        K, _, poles = control.lqr(self.A, self.B, np.array(self.params.Q), np.array(self.params.R))
        self.K = np.asarray(K)
        self.poles = np.asarray(poles)
        B_inv, A_acc = feedforward_terms(self.A, self.B)
        # carriage acceleration on the reference: a_d = A_c x_d + B_c u_ff = M y_d + M3 ÿ_d
        A_c, B_c = self.A[6:8, 0:4], self.B[6:8, :]
        M = A_c - B_c @ B_inv @ A_acc
        if np.abs(M[:, 2:4]).max() > 1e-9 * max(1.0, np.abs(M).max()):
            raise ValueError(
                "lqr-carriage: the linearisation has rate terms in the carriage "
                "acceleration, which the periodic carriage reference assumes away"
            )
        M3 = B_c @ B_inv
        omega2 = np.square(self.params.reference_omega)
        self.carriage_map = M3 - M[:, 0:2] / omega2[None, :]
        self._packed = LAYOUT.pack(
            {
                "K": self.K,
                "B_inv": B_inv,
                "A_acc": A_acc,
                "carriage_map": self.carriage_map,
                "reference_offset": self.params.reference_offset,
            }
        )

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        x0 = np.asarray(x0, dtype=np.float64)
        return x0[4:6].copy() if x0.size >= 6 else np.zeros(2)

    def information(self) -> ControllerInformation:
        return ControllerInformation(
            drift="the 8-state linearisation at x = 0 (carriage included), constant",
            gain="B = the linearised input matrix at x = 0, constant",
            bounds="none",
            disturbance="none",
            reference="y_d, ẏ_d, ÿ_d and the reference's shape (ω, offset) for the carriage",
        )

    def described_parameters(self) -> dict[str, Any]:
        return {
            "Q": self.params.Q,
            "R": self.params.R,
            "reference_omega": self.params.reference_omega,
            "reference_offset": self.params.reference_offset,
        }


def make_lqr_carriage(**overrides: Any) -> CarriageLQR:
    """Registry factory: :class:`CarriageLQRParameters` fields by name, ``nominal``, ``name``.

    ``carriage_weight`` (not a field) sets the four carriage entries of the default Q,
    diag(100, 100, 1, 1, w, w, w, w), w > 0 (default 1); it cannot be given with ``Q``.
    """
    weight = overrides.pop("carriage_weight", None)
    if weight is not None:
        if "Q" in overrides:
            raise TypeError(
                "lqr-carriage.carriage_weight: got it with Q, expected one of the two "
                "(carriage_weight sets Q's carriage entries)"
            )
        w = checked_number("lqr-carriage", "carriage_weight", weight, strict=True)
        angles = CarriageLQRParameters.Q[:4]
        overrides["Q"] = (*angles, w, w, w, w)
    nominal, name, params = split_overrides(
        "lqr-carriage", overrides, CarriageLQRParameters.__dataclass_fields__
    )
    return CarriageLQR(CarriageLQRParameters(**params), nominal=nominal, name=name)
