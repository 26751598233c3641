"""python-control interoperability: the plant, any controller and their closed loop as nlsys.

* :func:`plant_nlsys` — the pendulum (docs/model/plant.md, or the rigid rod of
  :mod:`afsmc.rigid_plant`) as a continuous-time :class:`control.NonlinearIOSystem` with
  states and outputs (q1, q2, q̇1, q̇2), and with ``carriage=True`` the full 8-state plant
  (q1, q2, q̇1, q̇2, xc, yc, ẋc, ẏc), the simulator's state, under one of the study's
  disturbances: :func:`afsmc.plant_iosys.plant_nlsys` itself, beside the plant, re-exported.
* :func:`controller_nlsys` — any registered controller as a continuous-time nlsys whose states
  are the controller's own state z (for the AFSMC: ∫e and the 3,750 adaptive consequents,
  like python-control's MRAC example), inputs the measured 8-state and the reference, output u.
* :func:`closed_loop_nlsys` and :func:`closed_loop_response` — reference, controller and
  plant joined by :func:`control.interconnect` and simulated by
  :func:`control.input_output_response`.

The controller is evaluated continuously here (no sampling, no zero-order hold), while
:func:`study.sim.simulator.simulate` samples it at Ts with a hold: the two agree to O(Ts) for
smooth laws (LQR) and more loosely for switching ones (tests/test_interop.py measures both).
"""

from __future__ import annotations

from typing import Any

import control
import numpy as np

from afsmc.controller import N_DIAGNOSTICS, REFERENCE_SIZE, STATUS_OK, Controller
from afsmc.plant import NOMINAL, PendulumParameters
from afsmc.plant_iosys import (
    CARRIAGE_NAMES,
    CONTROL_NAMES,
    DISTURBANCE_NAMES,
    FULL_STATE_NAMES,
    STATE_NAMES,
    plant_nlsys,
)
from afsmc.python_controller import running
from afsmc.signals.disturbances import Disturbance
from afsmc.signals.reference import PAPER_REFERENCE, Reference

__all__ = [
    "CARRIAGE_NAMES",
    "CONTROL_NAMES",
    "DISTURBANCE_NAMES",
    "FULL_STATE_NAMES",
    "REFERENCE_NAMES",
    "SOLVER_TOLERANCES",
    "STATE_NAMES",
    "closed_loop_nlsys",
    "closed_loop_response",
    "controller_nlsys",
    "plant_nlsys",
    "reference_nlsys",
]

REFERENCE_NAMES = ("qd1", "qd2", "qd1_dot", "qd2_dot", "qd1_ddot", "qd2_ddot")
SOLVER_TOLERANCES = {"rtol": 1e-6, "atol": 1e-8}
"""Default solve_ivp tolerances of :func:`closed_loop_response`."""


class _KernelRates:
    """A controller's kernel read as a continuous-time law: (t, z, x, r) -> (u, ż).

    ``interconnect`` asks for a subsystem's output several times per right-hand-side
    evaluation, mostly with the same arguments; a one-entry cache avoids re-running the kernel.
    """

    def __init__(self, controller: Controller, dt: float) -> None:
        self.controller = controller
        self.kernel = controller.kernel
        self.p = controller.parameters()
        self.dt = dt
        self._key: tuple[float, bytes, bytes] | None = None
        self._value: tuple[np.ndarray, np.ndarray] = (np.zeros(2), np.zeros(0))

    def __call__(
        self, t: float, z: np.ndarray, inputs: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        z = np.ascontiguousarray(z, dtype=np.float64)
        inputs = np.ascontiguousarray(inputs, dtype=np.float64)
        key = (float(t), z.tobytes(), inputs.tobytes())
        if key != self._key:
            z_next = z.copy()
            u = np.zeros(2)
            diag = np.zeros(N_DIAGNOSTICS)
            n = len(FULL_STATE_NAMES)
            x, r = inputs[0:n].copy(), inputs[n : n + REFERENCE_SIZE].copy()
            with running(self.controller):  # a PythonController calls back its step
                status = self.kernel(float(t), self.dt, x, r, z_next, self.p, u, diag)
            if status != STATUS_OK:
                raise RuntimeError(
                    f"{self.controller.name}: kernel returned status {status} at t = {t:.6g} s "
                    "(its gain estimate is singular)"
                )
            self._key = key
            self._value = (u, (z_next - z) / self.dt)
        return self._value


def controller_nlsys(
    controller: Controller, dt_adapt: float = 1e-3, name: str = "controller"
) -> control.NonlinearIOSystem:
    """Any registered controller as a continuous-time nlsys with states z.

    Parameters
    ----------
    controller : Controller
        Any controller honouring the kernel contract of :mod:`afsmc.controller`.
    dt_adapt : float
        Step handed to the kernel when its state rate is read off (default 1 ms, the
        simulator's Ts).
    name : str
        System name used by :func:`control.interconnect`.

    Returns
    -------
    control.NonlinearIOSystem
        States ``z[0] … z[n_z−1]``; inputs the measured state :data:`FULL_STATE_NAMES`
        (``q1, q2, q1_dot, q2_dot, xc, yc, xc_dot, yc_dot``) and the reference
        ``qd1, qd2, qd1_dot, qd2_dot, qd1_ddot, qd2_ddot``; outputs ``u1, u2``.

    Raises
    ------
    ValueError
        If ``dt_adapt`` is not > 0.

    Notes
    -----
    Every kernel advances its state by forward Euler, z⁺ = z + dt ż(t, z, x, r), so one call
    with ``dt = dt_adapt`` on a copy of z gives the rate exactly, ż = (z⁺ − z)/dt, without
    knowing anything about the controller (for the AFSMC, ż is eqs. 24–25). The output is the
    kernel's u, computed from z before the update. Two things make ż approximate: where the
    kernel clips (the AFSMC's projection onto Ω, its Ĝ guard) the rate is that of a clipped
    step of length ``dt_adapt``; and (z⁺ − z)/dt loses about eps·|z|/(dt |ż|) relative
    precision to round-off. A kernel status other than 0 raises ``RuntimeError`` inside the
    integrator.
    """
    if not (isinstance(dt_adapt, (int, float)) and dt_adapt > 0):
        raise ValueError(f"controller_nlsys: dt_adapt={dt_adapt!r}, expected a step > 0 s")
    rates = _KernelRates(controller, float(dt_adapt))
    n_z = np.asarray(controller.initial_state(np.zeros(len(FULL_STATE_NAMES)))).size

    def updfcn(t: float, z: np.ndarray, v: np.ndarray, _params: Any) -> np.ndarray:
        return rates(t, z, v)[1]

    def outfcn(t: float, z: np.ndarray, v: np.ndarray, _params: Any) -> np.ndarray:
        return rates(t, z, v)[0]

    return control.nlsys(
        updfcn,
        outfcn,
        states=[f"z[{i}]" for i in range(n_z)],
        inputs=list(FULL_STATE_NAMES + REFERENCE_NAMES),
        outputs=list(CONTROL_NAMES),
        name=name,
    )


def reference_nlsys(
    reference: Reference = PAPER_REFERENCE, name: str = "reference"
) -> control.NonlinearIOSystem:
    """A static nlsys without inputs whose outputs are (y_d, ẏ_d, ÿ_d)(t).

    Parameters
    ----------
    reference : SinusoidalReference or MultisineReference, optional
        The reference evaluated at each time t (default: the paper's §6 reference,
        :data:`afsmc.signals.reference.PAPER_REFERENCE`).
    name : str, optional
        The system's name (default: ``"reference"``).

    Returns
    -------
    control.NonlinearIOSystem
        No states and no inputs; the six outputs of :data:`REFERENCE_NAMES`
        (``qd1, qd2, qd1_dot, qd2_dot, qd1_ddot, qd2_ddot``: rad, rad/s, rad/s²).
    """

    def outfcn(t: float, _x: Any, _u: Any, _params: Any) -> np.ndarray:
        return reference(t)

    return control.nlsys(None, outfcn, inputs=0, outputs=list(REFERENCE_NAMES), name=name)


def closed_loop_nlsys(
    controller: Controller,
    plant: PendulumParameters = NOMINAL,
    reference: Reference = PAPER_REFERENCE,
    *,
    disturbance: Disturbance | None = None,
    dt_adapt: float = 1e-3,
    model: str = "paper",
) -> control.InterconnectedSystem:
    """Reference, controller and plant joined by signal name with :func:`control.interconnect`.

    Parameters
    ----------
    controller : Controller
        Any registered controller.
    plant : PendulumParameters
        The true plant.
    reference : SinusoidalReference or MultisineReference
        Generated inside the loop by :func:`reference_nlsys` (no exogenous inputs).
    disturbance : Disturbance, optional
        Torque disturbance d(t) on the plant.
    dt_adapt : float
        See :func:`controller_nlsys`.
    model : {"paper", "rigid"}
        Model of the true plant.

    Returns
    -------
    control.InterconnectedSystem
        No inputs; states (z, x) in that order, x the 8 states of :data:`FULL_STATE_NAMES`;
        outputs ``q1, q2, q1_dot, q2_dot, u1, u2``.
    """
    return control.interconnect(
        [
            reference_nlsys(reference),
            controller_nlsys(controller, dt_adapt),
            plant_nlsys(plant, disturbance, model=model, carriage=True),
        ],
        inplist=[],
        outlist=list(STATE_NAMES + CONTROL_NAMES),
        outputs=list(STATE_NAMES + CONTROL_NAMES),
        name="closed_loop",
    )


def closed_loop_response(
    controller: Controller,
    plant: PendulumParameters = NOMINAL,
    x0: Any = (0.2, 0.2, 0.0, 0.0),
    T: float = 20.0,
    reference: Reference = PAPER_REFERENCE,
    n_points: int | None = None,
    solve_ivp_method: str = "RK45",
    *,
    disturbance: Disturbance | None = None,
    dt_adapt: float = 1e-3,
    model: str = "paper",
    solve_ivp_kwargs: dict[str, Any] | None = None,
) -> control.TimeResponseData:
    """Simulate the continuous closed loop with :func:`control.input_output_response`.

    Parameters
    ----------
    controller, plant, reference, disturbance, dt_adapt, model
        As for :func:`closed_loop_nlsys`.
    x0 : array_like, shape (4,) or (8,)
        Initial plant state (the carriage at rest at the origin when 4 values are given); the
        controller starts at ``controller.initial_state(x0)``.
    T : float
        Duration, s.
    n_points : int, optional
        Number of evenly spaced output times on [0, T] (default 100 per second, plus one).
    solve_ivp_method : str
        Integrator for :func:`scipy.integrate.solve_ivp` (default "RK45").
    solve_ivp_kwargs : dict, optional
        Further solve_ivp options; they override the defaults :data:`SOLVER_TOLERANCES`
        (rtol = 1e-6, atol = 1e-8). solve_ivp's own defaults (1e-3, 1e-6) put the AFSMC loop
        ~2e-2 rad away from the 1 ms sampled loop over 2 s, and were not faster.

    Returns
    -------
    control.TimeResponseData
        Outputs (q1, q2, q̇1, q̇2, u1, u2) and states (z, x) at the output times.

    Raises
    ------
    ValueError
        If ``x0`` is not 4 or 8 finite numbers or ``T`` is not > 0.
    """
    x0_arr = np.asarray(x0, dtype=np.float64)
    if x0_arr.shape == (4,):
        x0_arr = np.concatenate([x0_arr, np.zeros(4)])
    if x0_arr.shape != (8,) or not np.all(np.isfinite(x0_arr)):
        raise ValueError(
            f"x0: got {x0!r}, expected 4 or 8 finite numbers (q1, q2, q1_dot, "
            "q2_dot[, xc, yc, xc_dot, yc_dot])"
        )
    if not (isinstance(T, (int, float)) and T > 0):
        raise ValueError(f"T: got {T!r}, expected a duration > 0 s")
    n_points = n_points if n_points is not None else round(100 * T) + 1
    timepts = np.linspace(0.0, float(T), int(n_points))
    system = closed_loop_nlsys(
        controller, plant, reference, disturbance=disturbance, dt_adapt=dt_adapt, model=model
    )
    z0 = np.asarray(controller.initial_state(x0_arr), dtype=np.float64)
    return control.input_output_response(
        system,
        timepts,
        0.0,
        np.concatenate([z0, x0_arr]),
        solve_ivp_method=solve_ivp_method,
        solve_ivp_kwargs={**SOLVER_TOLERANCES, **(solve_ivp_kwargs or {})},
    )
