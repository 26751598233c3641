"""The Slotine–Li adaptive controller of the two-link arm (Applied Nonlinear Control §9.2).

The arm H(q) q̈ + C(q, q̇) q̇ = τ (:mod:`afsmc.plants.arm_model`) is linear in its parameters
a = (a1, a2, a3, a4): for any q̇_r, q̈_r, H(q) q̈_r + C(q, q̇) q̇_r = Y(q, q̇, q̇_r, q̈_r) a with
the regressor (c2 = cos q2, s2 = sin q2)

    Y = [[q̈r1, q̈r2, c2 (2q̈r1 + q̈r2) − s2 (q̇2 q̇r1 + (q̇1 + q̇2) q̇r2),
                     s2 (2q̈r1 + q̈r2) + c2 (q̇2 q̇r1 + (q̇1 + q̇2) q̇r2)],
         [0, q̈r1 + q̈r2, c2 q̈r1 + s2 q̇1 q̇r1, s2 q̈r1 − c2 q̇1 q̇r1]].

With q̃ = q − q_d, the reference velocity q̇_r = q̇_d − Λ q̃ and s = q̇ − q̇_r = dq̃/dt + Λ q̃,
the law (Slotine & Li eqs. 9.13–9.14)

    τ = Y(q, q̇, q̇_r, q̈_r) â − K_D s,      dâ/dt = −Γ Yᵀ s

makes V = ½ (sᵀ H s + ãᵀ Γ⁻¹ ã) non-increasing (the skew symmetry of Ḣ − 2C), so s → 0 and
q̃ → 0; â converges to a only if the trajectory is persistently exciting. Λ, K_D and Γ are
diagonal, given per joint (per parameter for Γ); the defaults are Ex. 9.2's Λ = 20 I,
K_D = 100 I, Γ = diag(0.03, 0.05, 0.1, 0.3), â(0) = 0.

The controller is given the structure of the true arm's dynamics (the regressor Y) and none of
its parameter values: more structural information than the fuzzy controllers get, which is
why it is the study's gold standard on the arm. Its state z = â (4,) is advanced by forward
Euler with the sample period, like every adaptive law of the project, so â at any time is z.

Signs: s here is Slotine & Li's, s = q̇ − q̇_r = −(ė + Λ e) with the project's e = q_d − q;
diag = (s1, s2, ‖â − â(0)‖, 0) reports it as printed (the study's surface metrics read |s| and
sign changes, which the sign does not affect). The kernel works in scalars and allocates
nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from afsmc.controller import STATUS_OK
from afsmc.information import ControllerInformation
from afsmc.layout import ParameterLayout
from afsmc.model_based import REFERENCE_READ, ModelBasedController, ModelRule
from afsmc.registry import split_overrides
from afsmc.validation import checked_array

__all__ = [
    "LAYOUT",
    "MODELS",
    "SlotineLi",
    "SlotineLiParameters",
    "arm_regressor",
    "make_slotine_li",
    "slotine_li_kernel",
]

LAYOUT = ParameterLayout("slotine-li", [("Lambda", 2), ("KD", 2), ("Gamma", 4), ("a_hat0", 4)])
"""The packed p: Λ, K_D (diagonals), Γ (diagonal) and â(0), the reference of diag[2]."""
_LAMBDA, _KD, _GAMMA, _A0 = (LAYOUT.offset(f) for f in ("Lambda", "KD", "Gamma", "a_hat0"))

MODELS = ModelRule("slotine-li", parameters=False)
"""The model of ``slotine-li``: the two-link arm's structure (its regressor), fixed, and none of
its parameter values (no ``nominal_model``, no ``nominal``)."""


@dataclass(frozen=True)
class SlotineLiParameters:
    """Design values of the Slotine–Li adaptive law (Ex. 9.2's by default).

    Scalars are broadcast to every entry.

    Parameters
    ----------
    Lambda : (2,)
        Diagonal of Λ, 1/s, > 0 (default 20): s = dq̃/dt + Λ q̃.
    KD : (2,)
        Diagonal of K_D, N m s/rad, > 0 (default 100).
    Gamma : (4,)
        Diagonal of the adaptation gain Γ, ≥ 0 (default (0.03, 0.05, 0.1, 0.3)); a zero
        freezes that parameter at its â(0).
    a_hat0 : (4,)
        Initial estimate â(0) of (a1, a2, a3, a4), finite (default 0).

    Raises
    ------
    ValueError
        If a field is not finite, has the wrong shape or breaks its bound, naming the field
        and the value.
    """

    Lambda: tuple[float, float] = (20.0, 20.0)
    KD: tuple[float, float] = (100.0, 100.0)
    Gamma: tuple[float, float, float, float] = (0.03, 0.05, 0.1, 0.3)
    a_hat0: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        rules: dict[str, tuple[int, float | None, bool]] = {
            "Lambda": (2, 0.0, True),
            "KD": (2, 0.0, True),
            "Gamma": (4, 0.0, False),
            "a_hat0": (4, None, False),
        }
        for name, (size, minimum, strict) in rules.items():
            array = checked_array("slotine-li", name, getattr(self, name), (size,), minimum, strict)
            object.__setattr__(self, name, tuple(float(v) for v in array))


@numba.njit(cache=True)
def arm_regressor(
    q1: float,
    q2: float,
    qd1: float,
    qd2: float,
    qrd1: float,
    qrd2: float,
    qrdd1: float,
    qrdd2: float,
) -> tuple[float, float, float, float, float, float, float, float]:
    """The arm's regressor Y(q, q̇, q̇_r, q̈_r), H q̈_r + C q̇_r = Y a, in scalars.

    Parameters
    ----------
    q1, q2 : float
        Joint angles, rad (Y does not depend on q1).
    qd1, qd2 : float
        Joint rates q̇, rad/s.
    qrd1, qrd2 : float
        Reference velocity q̇_r, rad/s.
    qrdd1, qrdd2 : float
        Reference acceleration q̈_r, rad/s².

    Returns
    -------
    tuple of 8 floats
        Y row by row: (Y11, Y12, Y13, Y14, Y21, Y22, Y23, Y24).
    """
    c2, s2 = math.cos(q2), math.sin(q2)
    both = 2.0 * qrdd1 + qrdd2
    cross = qd2 * qrd1 + (qd1 + qd2) * qrd2
    elbow = qd1 * qrd1
    return (
        qrdd1,
        qrdd2,
        c2 * both - s2 * cross,
        s2 * both + c2 * cross,
        0.0,
        qrdd1 + qrdd2,
        c2 * qrdd1 + s2 * elbow,
        s2 * qrdd1 - c2 * elbow,
    )


@numba.njit(cache=True)
def slotine_li_kernel(
    t: float,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    u: np.ndarray,
    diag: np.ndarray,
) -> int:
    """One sample of τ = Y â − K_D s and â ← â − dt Γ Yᵀ s (module docstring).

    The kernel contract of :mod:`afsmc.controller`: x[0:4] = (q1, q2, q̇1, q̇2), r = (q_d,
    q̇_d, q̈_d); z = â (4,), advanced in place by forward Euler after τ is computed with the
    â of this sample; p = (Λ, K_D, Γ, â(0)). diag = (s1, s2, ‖â − â(0)‖ after the update, 0)
    with s = q̇ − q̇_r.
    """
    l0, l1 = p[_LAMBDA], p[_LAMBDA + 1]
    qt0, qt1 = x[0] - r[0], x[1] - r[1]
    qtd0, qtd1 = x[2] - r[2], x[3] - r[3]
    qrd0, qrd1 = r[2] - l0 * qt0, r[3] - l1 * qt1
    qrdd0, qrdd1 = r[4] - l0 * qtd0, r[5] - l1 * qtd1
    s0, s1 = qtd0 + l0 * qt0, qtd1 + l1 * qt1
    y00, y01, y02, y03, y10, y11, y12, y13 = arm_regressor(
        x[0], x[1], x[2], x[3], qrd0, qrd1, qrdd0, qrdd1
    )
    a0, a1, a2, a3 = z[0], z[1], z[2], z[3]
    u[0] = (y00 * a0 + y01 * a1 + y02 * a2 + y03 * a3) - p[_KD] * s0
    u[1] = (y10 * a0 + y11 * a1 + y12 * a2 + y13 * a3) - p[_KD + 1] * s1
    z[0] = a0 - dt * p[_GAMMA] * (y00 * s0 + y10 * s1)
    z[1] = a1 - dt * p[_GAMMA + 1] * (y01 * s0 + y11 * s1)
    z[2] = a2 - dt * p[_GAMMA + 2] * (y02 * s0 + y12 * s1)
    z[3] = a3 - dt * p[_GAMMA + 3] * (y03 * s0 + y13 * s1)
    d0, d1, d2, d3 = z[0] - p[_A0], z[1] - p[_A0 + 1], z[2] - p[_A0 + 2], z[3] - p[_A0 + 3]
    diag[0] = s0
    diag[1] = s1
    diag[2] = math.sqrt((d0 * d0 + d1 * d1) + (d2 * d2 + d3 * d3))
    diag[3] = 0.0
    return STATUS_OK


class SlotineLi(ModelBasedController):
    """The Slotine–Li adaptive controller of the two-link arm (module docstring).

    Parameters
    ----------
    params : SlotineLiParameters, optional
        Design values (default Ex. 9.2's: Λ = 20 I, K_D = 100 I, Γ = diag(0.03, 0.05, 0.1,
        0.3), â(0) = 0).
    name : str
        Registry name carried into results.
    """

    reusable = True

    model_rule = MODELS
    describes_model = "never"
    kernel = staticmethod(slotine_li_kernel)
    layout = LAYOUT

    def __init__(self, params: SlotineLiParameters | None = None, name: str = "slotine-li") -> None:
        super().__init__("arm", None, name)
        self.params = params if params is not None else SlotineLiParameters()
        q = self.params
        self._packed = LAYOUT.pack(
            {"Lambda": q.Lambda, "KD": q.KD, "Gamma": q.Gamma, "a_hat0": q.a_hat0}
        )

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        """â(0) (4,), whatever the plant's initial state."""
        return np.array(self.params.a_hat0, dtype=np.float64)

    def information(self) -> ControllerInformation:
        """The true arm's regressor structure is known, its parameters are not."""
        structure = (
            "the true arm's regressor structure Y(q, q̇, q̇_r, q̈_r) (H q̈_r + C q̇_r = Y a), "
            "its parameters a unknown: â learned online from â(0)"
        )
        return ControllerInformation(
            drift=f"f(x) = −H⁻¹C q̇: {structure}",
            gain=f"G(x) = H⁻¹: {structure}",
            bounds="none: Λ, K_D, Γ are design values (Slotine & Li Ex. 9.2)",
            disturbance="none",
            reference=REFERENCE_READ,
        )

    def described_parameters(self) -> dict[str, Any]:
        """Λ, K_D, Γ and â(0) as plain values (â at any time is the state z)."""
        return {
            "Lambda": self.params.Lambda,
            "KD": self.params.KD,
            "Gamma": self.params.Gamma,
            "a_hat0": self.params.a_hat0,
        }


def make_slotine_li(**overrides: Any) -> SlotineLi:
    """Registry factory ``"slotine-li"``: :class:`SlotineLiParameters` fields by name.

    Parameters
    ----------
    **overrides
        ``Lambda``, ``KD``, ``Gamma``, ``a_hat0`` (see :class:`SlotineLiParameters`) and
        ``name`` (default ``"slotine-li"``). There is no ``nominal``: the controller knows no
        parameter values (set ``a_hat0`` to start from a guess).

    Returns
    -------
    SlotineLi

    Raises
    ------
    TypeError
        For an unknown parameter, ``nominal`` among them.
    ValueError
        For a bad value, naming its field.
    """
    if "nominal" in overrides:
        raise TypeError(
            "slotine-li: unknown parameter nominal (the controller learns the arm's "
            "parameters; start it from a guess with a_hat0); expected some of "
            + ", ".join(sorted(SlotineLiParameters.__dataclass_fields__))
        )
    _, label, params = split_overrides(
        "slotine-li", dict(overrides), SlotineLiParameters.__dataclass_fields__
    )
    return SlotineLi(SlotineLiParameters(**params), label)
