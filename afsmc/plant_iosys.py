"""The plant as a python-control system, and its linearisation, beside the plant's equations.

* :func:`plant_nlsys` — the pendulum (docs/model/plant.md, or the rigid rod of
  :mod:`afsmc.rigid_plant`) as a continuous-time :class:`control.NonlinearIOSystem` with
  states and outputs (q1, q2, q̇1, q̇2), and with ``carriage=True`` the full 8-state plant
  (q1, q2, q̇1, q̇2, xc, yc, ẋc, ẏc), the simulator's state. A torque disturbance d(t) is one
  of the study's disturbance signals (:class:`afsmc.signals.disturbances.Disturbance`, the
  simulator's own) or any function of time handed in; :mod:`study.sim.interop` re-exports it.
* :func:`linearise` — A and B of that system about the upright equilibrium x = 0, u = 0 by
  :func:`control.linearize`, as the LQR baselines (:mod:`baselines.lqr`,
  :mod:`baselines.lqr_carriage`) design on it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import control
import numpy as np

from afsmc.plant import NOMINAL, PendulumParameters
from afsmc.plant_models import model_code, state_acceleration_of
from afsmc.signals.disturbances import Disturbance, evaluate_disturbance

__all__ = [
    "CARRIAGE_NAMES",
    "CONTROL_NAMES",
    "DISTURBANCE_NAMES",
    "FULL_STATE_NAMES",
    "STATE_NAMES",
    "linearise",
    "plant_nlsys",
]

STATE_NAMES = ("q1", "q2", "q1_dot", "q2_dot")
CARRIAGE_NAMES = ("xc", "yc", "xc_dot", "yc_dot")
FULL_STATE_NAMES = STATE_NAMES + CARRIAGE_NAMES
"""The simulator's (and every controller's measured) state, in order."""
CONTROL_NAMES = ("u1", "u2")
DISTURBANCE_NAMES = ("d1", "d2")

Torque = Callable[[float, np.ndarray], None]
"""A disturbance torque: ``torque(t, d)`` writes d(t) = (d1, d2), N·m, into the array ``d``."""


def _torque_of(disturbance: Disturbance | Torque | None) -> Torque | None:
    """``disturbance`` as a function ``torque(t, d)`` (None: no disturbance)."""
    if not isinstance(disturbance, Disturbance):
        return disturbance
    code, p = disturbance.code, disturbance.as_array()

    def torque(t: float, d: np.ndarray) -> None:
        evaluate_disturbance(t, code, p, d)

    return torque


def plant_nlsys(
    params: PendulumParameters = NOMINAL,
    disturbance: Disturbance | Torque | None = None,
    *,
    disturbance_inputs: bool = False,
    model: str = "paper",
    carriage: bool = False,
    name: str = "plant",
) -> control.NonlinearIOSystem:
    """The pendulum on its carriage, ẋ = (q̇, H⁻¹ (N u + d − C − Z)[, carriage]), as an nlsys.

    Parameters
    ----------
    params : PendulumParameters
        Physical parameters of the (true) plant.
    disturbance : Disturbance or callable, optional
        The torque disturbance d(t), evaluated inside the system: a study disturbance
        (:class:`~afsmc.signals.disturbances.Disturbance`, evaluated by
        :func:`~afsmc.signals.disturbances.evaluate_disturbance` as in the simulator) or a
        function ``torque(t, d)`` that writes d(t) into ``d`` (shape (2,)); default none (d = 0).
    disturbance_inputs : bool
        Add inputs ``d1, d2`` (N·m), summed with ``disturbance``; default False.
    model : {"paper", "rigid"}
        Plant model (:mod:`afsmc.plant_models`).
    carriage : bool
        Include the carriage states ``xc, yc, xc_dot, yc_dot`` (m, m/s), with
        (m0 + m1) ẍc = u1 − m1 Ẍ and (m0 + m1) ÿc = u2 − m1 Ÿ; default False.
    name : str
        System name used by :func:`control.interconnect`.

    Returns
    -------
    control.NonlinearIOSystem
        States and outputs ``q1, q2, q1_dot, q2_dot`` [, ``xc, yc, xc_dot, yc_dot``]; inputs
        ``u1, u2`` [, ``d1, d2``].

    Raises
    ------
    ValueError
        If ``model`` is unknown.
    """
    p = params.as_array()
    kind = model_code("plant_nlsys.model", model)
    torque = _torque_of(disturbance)
    names = FULL_STATE_NAMES if carriage else STATE_NAMES

    def updfcn(t: float, x: np.ndarray, u: np.ndarray, _params: Any) -> np.ndarray:
        u = np.asarray(u, dtype=np.float64)
        d = np.zeros(2)
        if torque is not None:
            torque(float(t), d)
        if disturbance_inputs:
            d += u[2:4]
        a1, a2, ax, ay = state_acceleration_of(
            kind,
            float(x[0]),
            float(x[1]),
            float(x[2]),
            float(x[3]),
            float(u[0]),
            float(u[1]),
            float(d[0]),
            float(d[1]),
            p,
        )
        if carriage:
            return np.array([x[2], x[3], a1, a2, x[6], x[7], ax, ay])
        return np.array([x[2], x[3], a1, a2])

    inputs = CONTROL_NAMES + (DISTURBANCE_NAMES if disturbance_inputs else ())
    return control.nlsys(
        updfcn,
        None,
        states=list(names),
        inputs=list(inputs),
        outputs=list(names),
        name=name,
    )


def linearise(
    nominal: PendulumParameters = NOMINAL, model: str = "paper", carriage: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """A and B of the plant linearised about x = 0, u = 0 by :func:`control.linearize`.

    Parameters
    ----------
    nominal : PendulumParameters
        The plant's parameters.
    model : {"paper", "rigid"}
        The plant model.
    carriage : bool
        Linearise the full 8-state plant (q1, q2, q̇1, q̇2, xc, yc, ẋc, ẏc) instead of the
        4-state reduced one.

    Returns
    -------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, 2)
        n = 4, or 8 with the carriage.

    Raises
    ------
    ValueError
        If ``model`` is unknown.
    """
    n = 8 if carriage else 4
    linear = control.linearize(
        plant_nlsys(nominal, model=model, carriage=carriage), np.zeros(n), np.zeros(2)
    )
    return np.asarray(linear.A), np.asarray(linear.B)
