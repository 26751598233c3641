"""Computed-torque PD control of Slotine & Li's two-link arm: the arm's standard baseline.

On the arm H(q) q̈ + C(q, q̇) q̇ = τ (:mod:`afsmc.plants.arm_model`), with the nominal model's
H and C (its a-values packed in p) and e = q_d − q per joint,

    τ = H(q) (q̈_d + K_d ė + K_p e) + C(q, q̇) q̇,

which on the exact model gives the decoupled error dynamics ë + K_d ė + K_p e = 0 per joint
(Slotine & Li, Applied Nonlinear Control §9.1; Spong's "inverse dynamics control"). The
defaults K_p = 100, K_d = 20 are ω_n = 10 rad/s, critically damped: (p + 10)².

The controller has no sliding surface; it reports the indicator s = ė + λ e with λ = K_p/K_d
per joint (the project's sign convention, e = y_d − y) so that the study's surface metrics have
a comparable number: s → 0 exactly when the tracking error does. It adapts nothing (diag[2] =
diag[3] = 0) and has no state (z is empty). The kernel works in scalars and allocates nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from afsmc.controller import STATUS_OK
from afsmc.information import ControllerInformation
from afsmc.layout import ParameterLayout
from afsmc.model_based import REFERENCE_READ, ModelBasedController, ModelRule
from afsmc.plants.arm_model import ARM_NOMINAL, ArmParameters, inverse_dynamics_scalar
from afsmc.registry import split_overrides
from afsmc.validation import checked_array

__all__ = [
    "LAYOUT",
    "MODELS",
    "CTCParameters",
    "ComputedTorque",
    "ctc_kernel",
    "make_ctc_arm",
]

LAYOUT = ParameterLayout("ctc-arm", [("Kp", 2), ("Kd", 2), ("lam", 2), ("plant", 4)])
"""The packed p: K_p, K_d, the indicator slope λ = K_p/K_d (precomputed) and the nominal
arm's (a1, a2, a3, a4)."""
_KP, _KD, _LAM, _PLANT = (LAYOUT.offset(f) for f in ("Kp", "Kd", "lam", "plant"))

MODELS = ModelRule("ctc-arm", typed={"arm": ArmParameters})
"""The model of ``ctc-arm``: the two-link arm's (fixed: no ``nominal_model`` parameter), with
:class:`~afsmc.plants.arm_model.ArmParameters`."""


@dataclass(frozen=True)
class CTCParameters:
    """Design values of the computed-torque PD law; scalars are broadcast to both joints.

    Parameters
    ----------
    Kp : (2,)
        Proportional gain K_p per joint, 1/s², > 0 (default 100 = ω_n²).
    Kd : (2,)
        Derivative gain K_d per joint, 1/s, > 0 (default 20 = 2 ω_n: critically damped).

    Raises
    ------
    ValueError
        If a gain is not a finite number (or pair) > 0, naming the field and the value.
    """

    Kp: tuple[float, float] = (100.0, 100.0)
    Kd: tuple[float, float] = (20.0, 20.0)

    def __post_init__(self) -> None:
        for name in ("Kp", "Kd"):
            array = checked_array("ctc-arm", name, getattr(self, name), (2,), 0.0, True)
            object.__setattr__(self, name, (float(array[0]), float(array[1])))


@numba.njit(cache=True)
def ctc_kernel(
    t: float,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    u: np.ndarray,
    diag: np.ndarray,
) -> int:
    """One sample of τ = H (q̈_d + K_d ė + K_p e) + C q̇ (module docstring).

    The kernel contract of :mod:`afsmc.controller`: x[0:4] = (q1, q2, q̇1, q̇2), r = (q_d, q̇_d,
    q̈_d); z is empty (no state); p = (K_p, K_d, λ, nominal a1..a4). diag = (s1, s2, 0, 0)
    with the indicator s = ė + λ e, λ = K_p/K_d (no surface is used, nothing adapts).
    """
    e0, e1 = r[0] - x[0], r[1] - x[1]
    ed0, ed1 = r[2] - x[2], r[3] - x[3]
    v0 = r[4] + p[_KD] * ed0 + p[_KP] * e0
    v1 = r[5] + p[_KD + 1] * ed1 + p[_KP + 1] * e1
    u[0], u[1] = inverse_dynamics_scalar(x[1], x[2], x[3], v0, v1, p[_PLANT : _PLANT + 4])
    diag[0] = ed0 + p[_LAM] * e0
    diag[1] = ed1 + p[_LAM + 1] * e1
    diag[2] = 0.0
    diag[3] = 0.0
    return STATUS_OK


class ComputedTorque(ModelBasedController):
    """Computed-torque PD control of the two-link arm on a nominal arm model.

    Parameters
    ----------
    params : CTCParameters, optional
        Gains (default K_p = 100, K_d = 20: ω_n = 10 rad/s, critically damped).
    nominal : ArmParameters
        The arm model the controller believes in (default Slotine & Li's Ex. 9.2 arm).
    name : str
        Registry name carried into results.

    Raises
    ------
    TypeError
        If ``nominal`` is not an :class:`~afsmc.plants.arm_model.ArmParameters`.
    """

    reusable = True
    derived_parameters = ("nominal_a",)

    model_rule = MODELS
    describes_model = "never"
    kernel = staticmethod(ctc_kernel)
    layout = LAYOUT

    def __init__(
        self,
        params: CTCParameters | None = None,
        nominal: ArmParameters = ARM_NOMINAL,
        name: str = "ctc-arm",
    ) -> None:
        super().__init__("arm", nominal, name)
        self.params = params if params is not None else CTCParameters()
        q = self.params
        self._packed = LAYOUT.pack(
            {
                "Kp": q.Kp,
                "Kd": q.Kd,
                "lam": (q.Kp[0] / q.Kd[0], q.Kp[1] / q.Kd[1]),
                "plant": self.nominal_packed(),
            }
        )

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        """No state: an empty vector."""
        return np.zeros(0)

    def information(self) -> ControllerInformation:
        """The nominal arm's H(q) and C(q, q̇) (state dependent); gains are design values."""
        return ControllerInformation(
            drift="f(x) = −H⁻¹C q̇: the nominal arm's, state dependent",
            gain="G(x) = H⁻¹: the nominal arm's, state dependent",
            bounds="none: K_p, K_d are design values",
            disturbance="none",
            reference=REFERENCE_READ,
        )

    def described_parameters(self) -> dict[str, Any]:
        """Gains and the nominal arm's a-values, as plain values."""
        return {
            "Kp": self.params.Kp,
            "Kd": self.params.Kd,
            "nominal_a": tuple(float(v) for v in self.nominal_packed()),
        }


def make_ctc_arm(**overrides: Any) -> ComputedTorque:
    """Registry factory ``"ctc-arm"``: :class:`CTCParameters` fields overridden by name.

    Parameters
    ----------
    **overrides
        ``Kp``, ``Kd`` (see :class:`CTCParameters`), ``nominal`` (an
        :class:`~afsmc.plants.arm_model.ArmParameters`, default Slotine & Li's Ex. 9.2 arm)
        and ``name`` (default ``"ctc-arm"``).

    Returns
    -------
    ComputedTorque

    Raises
    ------
    TypeError
        For an unknown parameter or a ``nominal`` that is not ArmParameters.
    ValueError
        For a bad gain, naming it.
    """
    rest = dict(overrides)
    nominal = rest.pop("nominal", ARM_NOMINAL)
    _, label, params = split_overrides("ctc-arm", rest, CTCParameters.__dataclass_fields__)
    return ComputedTorque(CTCParameters(**params), nominal, label)
