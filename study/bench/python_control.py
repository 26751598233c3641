"""The sampled closed loop written the way a python-control user would, for ``afsmc-study bench``.

:func:`study.sim.simulator.simulate` runs a sampled-data loop: the controller's kernel at
t_k = k Ts with its u held over [t_k, t_k+1) (zero-order hold), the plant advanced by one
classical RK4 step of Ts. The same loop in python-control is three discrete-time
:class:`control.NonlinearIOSystem` objects with ``dt = Ts`` joined by
:func:`control.interconnect` and stepped by :func:`control.input_output_response`:

* the reference, a static system whose output is (y_d, ẏ_d, ÿ_d)(t_k);
* the controller, state z (for the AFSMC: ∫e, θ, w, 3,752 numbers), output u_k = the law's
  u from (z_k, x_k, r_k), update z_k+1 = the law's new z (direct feedthrough from x and r);
* the plant discretised by one RK4 step, x_k+1 = RK4(x_k, u_k), output x_k (no feedthrough,
  so the loop has no algebraic cycle).

Two versions of the law and the plant step, the same loop otherwise:

* ``numpy=True`` — both written in numpy (:mod:`study.bench.numpy_loop`), as a python-control
  user writes them: the comparison the speed issue quotes;
* ``numpy=False`` — the controller's compiled kernel and the simulator's own compiled RK4
  step (:func:`study.sim.simulator._rk4`), so the comparison measures python-control's own
  orchestration (per-step Python calls, signal routing, array handling) alone: the most
  favourable case for it. This loop computes the same numbers as ``simulate`` bit for bit,
  which :func:`sampled_closed_loop_response` lets the bench check; the numpy one agrees to
  rounding.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import control
import numpy as np

from afsmc.controller import N_DIAGNOSTICS, REFERENCE_SIZE, Controller
from afsmc.plant import NOMINAL, PendulumParameters
from afsmc.signals.reference import (
    PAPER_REFERENCE,
    Reference,
    SinusoidalReference,
    evaluate_multisine,
    evaluate_reference,
)
from study.bench.numpy_loop import Law, numpy_law, rk4_plant_step
from study.sim.simulator import _rk4

__all__ = [
    "compiled_law",
    "compiled_plant_step",
    "sampled_closed_loop",
    "sampled_closed_loop_response",
]

_STATES = ("q1", "q2", "q1_dot", "q2_dot", "xc", "yc", "xc_dot", "yc_dot")
_REFERENCE = ("qd1", "qd2", "qd1_dot", "qd2_dot", "qd1_ddot", "qd2_ddot")
_CONTROLS = ("u1", "u2")


def compiled_law(controller: Controller, dt: float) -> Law:
    """The controller's compiled kernel as a law (t, z, x, r) → (u, z_next).

    Parameters
    ----------
    controller : Controller
        Any controller honouring the kernel contract (a compiled kernel).
    dt : float
        Sample period, s, passed to the kernel.

    Returns
    -------
    Law
        ``law(t, z, x, r)`` → ``(u, z_next)``; ``z`` and ``x`` are not modified.

    Raises
    ------
    RuntimeError
        When the kernel returns a failure status (a singular gain estimate); raised by the
        law when it is called.
    """
    kernel, p, name = controller.kernel, controller.parameters(), controller.name

    def law(t: float, z: np.ndarray, x: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        z_next, u, diag = z.copy(), np.zeros(2), np.zeros(N_DIAGNOSTICS)
        status = kernel(float(t), dt, x.copy(), r.copy(), z_next, p, u, diag)
        if status != 0:
            raise RuntimeError(f"{name}: kernel status {status} at t = {t:.6g} s")
        return u, z_next

    return law


def compiled_plant_step(
    plant: PendulumParameters, Ts: float
) -> Callable[[float, np.ndarray, np.ndarray], np.ndarray]:
    """x_k+1 = the simulator's own compiled RK4 step (:func:`study.sim.simulator._rk4`).

    Parameters
    ----------
    plant : PendulumParameters
        The true plant (no disturbance).
    Ts : float
        Sample period, s: the step.

    Returns
    -------
    callable
        ``step(t, x, u)`` → the next 8-state x (a new array), u held.
    """
    plant_p = plant.as_array()

    def step(t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        x_next = np.array(x, dtype=np.float64)
        _rk4(x_next, np.ascontiguousarray(u, dtype=np.float64), float(t), Ts, plant_p, 0, 0, _NONE)
        return x_next

    return step


class _OncePerSample:
    """A law evaluated once per sample: ``interconnect`` asks for the controller's output and
    its update separately, with the same arguments; a one-entry cache serves both."""

    def __init__(self, law: Law) -> None:
        self.law = law
        self._key: tuple[float, bytes, bytes] | None = None
        self._value: tuple[np.ndarray, np.ndarray] = (np.zeros(2), np.zeros(0))

    def __call__(self, t: float, z: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        z = np.ascontiguousarray(z, dtype=np.float64)
        v = np.ascontiguousarray(v, dtype=np.float64)
        key = (float(t), z.tobytes(), v.tobytes())
        if key != self._key:
            n = len(_STATES)
            self._value = self.law(t, z, v[0:n], v[n : n + REFERENCE_SIZE])
            self._key = key
        return self._value


def sampled_closed_loop(
    controller: Controller,
    plant: PendulumParameters = NOMINAL,
    reference: Reference = PAPER_REFERENCE,
    Ts: float = 1e-3,
    *,
    numpy: bool = False,
) -> control.InterconnectedSystem:
    """Reference, controller and RK4-discretised plant as discrete-time nlsys (dt = Ts), joined.

    Parameters
    ----------
    controller : Controller
        Any controller honouring the kernel contract (a compiled kernel).
    plant : PendulumParameters
        The true plant (the paper's model, no disturbance).
    reference : SinusoidalReference or MultisineReference
        The reference.
    Ts : float
        Sample period, s.
    numpy : bool
        False (default): the controller's compiled kernel and the simulator's compiled RK4
        step; True: the law and the RK4 step written in numpy
        (:mod:`study.bench.numpy_loop`; the AFSMC and the LQR only).

    Returns
    -------
    control.InterconnectedSystem
        No inputs; states (z, x); outputs q1, q2, q̇1, q̇2, u1, u2.
    """
    if numpy:
        rates = _OncePerSample(numpy_law(controller, float(Ts)))
        plant_step = rk4_plant_step(plant, float(Ts))
    else:
        rates = _OncePerSample(compiled_law(controller, float(Ts)))
        plant_step = compiled_plant_step(plant, float(Ts))
    ref_p = reference.as_array()
    evaluate = (
        evaluate_reference if isinstance(reference, SinusoidalReference) else evaluate_multisine
    )
    n_z = np.asarray(controller.initial_state(np.zeros(len(_STATES)))).size

    def reference_out(t: float, _x: Any, _u: Any, _params: Any) -> np.ndarray:
        r = np.empty(REFERENCE_SIZE)
        evaluate(float(t), ref_p, r)
        return r

    systems = [
        control.nlsys(
            None, reference_out, inputs=0, outputs=list(_REFERENCE), dt=Ts, name="reference"
        ),
        control.nlsys(
            lambda t, z, v, _p: rates(t, z, v)[1],
            lambda t, z, v, _p: rates(t, z, v)[0],
            states=[f"z[{i}]" for i in range(n_z)],
            inputs=list(_STATES + _REFERENCE),
            outputs=list(_CONTROLS),
            dt=Ts,
            name="controller",
        ),
        control.nlsys(
            lambda t, x, u, _p: plant_step(t, x, u),
            lambda t, x, u, _p: x,
            states=list(_STATES),
            inputs=list(_CONTROLS),
            outputs=list(_STATES),
            dt=Ts,
            name="plant",
        ),
    ]
    outputs = list(_STATES[:4] + _CONTROLS)
    return control.interconnect(
        systems, inplist=[], outlist=outputs, outputs=outputs, name="sampled_loop"
    )


_NONE = np.zeros(8)  # packed parameters of "no disturbance" (kind 0 reads nothing)


def sampled_closed_loop_response(
    controller: Controller,
    x0: Any = (0.2, 0.2, 0.0, 0.0),
    T: float = 1.0,
    Ts: float = 1e-3,
    plant: PendulumParameters = NOMINAL,
    *,
    numpy: bool = False,
) -> control.TimeResponseData:
    """Run :func:`sampled_closed_loop` for ``T`` seconds with python-control.

    Parameters
    ----------
    controller : Controller
        Any compiled controller (with ``numpy``: the AFSMC or the LQR).
    x0 : array_like, shape (4,)
        Initial angles and rates; the carriage starts at rest at the origin.
    T, Ts : float
        Duration and sample period, s (round(T / Ts) steps).
    plant : PendulumParameters
        The true plant.
    numpy : bool
        The law and plant step in numpy instead of this project's compiled ones
        (:func:`sampled_closed_loop`).

    Returns
    -------
    control.TimeResponseData
        Outputs (q1, q2, q̇1, q̇2, u1, u2) at t_k = k Ts, k = 0 … round(T / Ts).

    Raises
    ------
    ValueError
        If T or Ts is not > 0 or x0 is not 4 finite numbers.
    """
    if not (T > 0 and Ts > 0):
        raise ValueError(f"T, Ts: got {T!r}, {Ts!r}, expected durations > 0 s")
    x = np.asarray(x0, dtype=np.float64)
    if x.shape != (4,) or not np.all(np.isfinite(x)):
        raise ValueError(f"x0: got {x0!r}, expected 4 finite numbers (q1, q2, q1_dot, q2_dot)")
    x8 = np.concatenate([x, np.zeros(4)])
    system = sampled_closed_loop(controller, plant, Ts=Ts, numpy=numpy)
    timepts = np.arange(round(T / Ts) + 1) * Ts  # the simulator's t_k = k Ts
    z0 = np.asarray(controller.initial_state(x8), dtype=np.float64)
    return control.input_output_response(system, timepts, 0.0, np.concatenate([z0, x8]))
