"""Computed torque with PD on the nominal model: an example afsmc-study plugin.

With the nominal model's controller form q̈ = f(x) + G(x) u (paper eq. 1), the law

    u = G⁻¹ (ÿ_d − f + Kd ė + Kp e),   e = y_d − q,  ė = ẏ_d − q̇,

makes the nominal closed loop ë + Kd ė + Kp e = 0 (poles at −Kd/2 ± √(Kd²/4 − Kp)). On a
plant whose masses differ from the model the cancellation is only approximate.

The law is written twice, the two ways afsmc-study accepts a controller:

* :class:`ComputedTorque` — a plain Python class with a ``step`` method (slow path);
* :class:`ComputedTorqueJit` — the same law as a numba kernel (fast path).

Both are registered in this package's ``pyproject.toml`` under the entry-point group
``afsmc_study.controllers``, as ``computed-torque`` and ``computed-torque-jit``.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from afsmc.controller import STATUS_OK, STATUS_SINGULAR_GAIN, Controller, ControllerStep
from afsmc.plant import NOMINAL, PendulumParameters, drift_and_gain
from afsmc.python_controller import PythonController
from afsmc.registry import split_overrides

__all__ = [
    "ComputedTorque",
    "ComputedTorqueJit",
    "make_computed_torque",
    "make_computed_torque_jit",
]

DEFAULT_KP = 100.0
"""Proportional gain Kp, 1/s² (with Kd = 20: a double pole at −10 rad/s)."""
DEFAULT_KD = 20.0
"""Derivative gain Kd, 1/s."""


def _gains(owner: str, Kp: Any, Kd: Any) -> tuple[float, float]:
    for label, value in (("Kp", Kp), ("Kd", Kd)):
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not (math.isfinite(value) and value > 0)
        ):
            raise ValueError(f"{owner}.{label}: got {value!r}, expected a finite number > 0")
    return float(Kp), float(Kd)


class ComputedTorque(PythonController):
    """Computed torque with PD, in plain numpy (the slow, numba-free path).

    Parameters
    ----------
    Kp, Kd : float
        PD gains on the error e = y_d − q (defaults 100 and 20).
    nominal : PendulumParameters
        The model whose f and G are cancelled.
    name : str
        Registry name carried into results.
    """

    def __init__(
        self,
        Kp: float = DEFAULT_KP,
        Kd: float = DEFAULT_KD,
        nominal: PendulumParameters = NOMINAL,
        name: str = "computed-torque",
    ) -> None:
        self.Kp, self.Kd = _gains(name, Kp, Kd)
        self.nominal = nominal
        self.name = name
        self._model = nominal.as_array()

    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        f, G = drift_and_gain(np.ascontiguousarray(x), self._model)
        e, e_dot = r[0:2] - x[0:2], r[2:4] - x[2:4]
        v = r[4:6] - f + self.Kd * e_dot + self.Kp * e
        det = G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]
        if abs(det) < 1e-12:
            return ControllerStep(u=np.zeros(2), state=z.copy(), status=STATUS_SINGULAR_GAIN)
        u = np.array([G[1, 1] * v[0] - G[0, 1] * v[1], G[0, 0] * v[1] - G[1, 0] * v[0]]) / det
        return ControllerStep(u=u, state=z.copy())

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "Kp": self.Kp, "Kd": self.Kd}


@numba.njit(cache=True)
def computed_torque_kernel(
    t: float,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    u: np.ndarray,
    diag: np.ndarray,
) -> int:
    """The same law as :class:`ComputedTorque`; p = (Kp, Kd, m0, m1, l, g), z empty."""
    f, G = drift_and_gain(x, p[2:6])
    v0 = r[4] - f[0] + p[1] * (r[2] - x[2]) + p[0] * (r[0] - x[0])
    v1 = r[5] - f[1] + p[1] * (r[3] - x[3]) + p[0] * (r[1] - x[1])
    det = G[0, 0] * G[1, 1] - G[0, 1] * G[1, 0]
    diag[0] = np.nan
    diag[1] = np.nan
    diag[2] = 0.0
    diag[3] = 0.0
    if abs(det) < 1e-12:
        u[0] = 0.0
        u[1] = 0.0
        return STATUS_SINGULAR_GAIN
    u[0] = (G[1, 1] * v0 - G[0, 1] * v1) / det
    u[1] = (G[0, 0] * v1 - G[1, 0] * v0) / det
    return STATUS_OK


class ComputedTorqueJit(Controller):
    """Computed torque with PD as a compiled kernel (the fast path); same parameters."""

    kernel = staticmethod(computed_torque_kernel)

    def __init__(
        self,
        Kp: float = DEFAULT_KP,
        Kd: float = DEFAULT_KD,
        nominal: PendulumParameters = NOMINAL,
        name: str = "computed-torque-jit",
    ) -> None:
        self.Kp, self.Kd = _gains(name, Kp, Kd)
        self.nominal = nominal
        self.name = name
        self._packed = np.concatenate([[self.Kp, self.Kd], nominal.as_array()])

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return np.zeros(0)

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "Kp": self.Kp, "Kd": self.Kd}


def make_computed_torque(**overrides: Any) -> ComputedTorque:
    """Factory ``computed-torque``: ``Kp``, ``Kd``, ``nominal`` and ``name`` by keyword."""
    nominal, name, params = split_overrides("computed-torque", overrides, ("Kp", "Kd"))
    return ComputedTorque(**params, nominal=nominal, name=name)


def make_computed_torque_jit(**overrides: Any) -> ComputedTorqueJit:
    """Factory ``computed-torque-jit``: as :func:`make_computed_torque`, compiled."""
    nominal, name, params = split_overrides("computed-torque-jit", overrides, ("Kp", "Kd"))
    return ComputedTorqueJit(**params, nominal=nominal, name=name)
