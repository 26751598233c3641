"""Controllers written in plain Python: a ``step`` method, no numba.

Subclass :class:`PythonController`, give it a ``name``, an :meth:`~PythonController.step`
and, if it has a state, an :meth:`~PythonController.initial_state`::

    class PD(PythonController):
        name = "pd"

        def step(self, t, dt, x, r, z):
            e, e_dot = r[0:2] - x[0:2], r[2:4] - x[2:4]
            return ControllerStep(u=-(40.0 * e + 8.0 * e_dot), state=z)

The simulator runs it through the same compiled loop as every kernel, with the same storage,
results and metrics: the class's kernel is :func:`python_kernel`, a compiled function of
:data:`~afsmc.controller.KERNEL_SIGNATURE` whose body calls back into Python with
``numba.objmode``. It finds the controller to call in a thread-local slot that
:func:`running` sets around the loop (``simulate`` does this). Each sample then costs one
Python call (about 20 µs of overhead, measured, plus the law's own numpy work: a 20 s run
takes about 0.5 s instead of 0.05 s) instead of a compiled call, and allocates: this is the
slow path, meant for trying an idea; write a kernel when the idea is kept.

Contract of ``step``: it must not modify ``x``, ``r`` or ``z`` (they are passed read-only),
and returns a :class:`~afsmc.controller.ControllerStep` whose ``state`` has the shape of
``z``. An exception raised by ``step`` propagates out of ``simulate`` (the study runner turns
it into a failed row with cause ``exception``).
"""

from __future__ import annotations

import dataclasses
import threading
from abc import abstractmethod
from collections.abc import Iterator
from contextlib import contextmanager

import numba
import numpy as np

from afsmc.controller import (
    KERNEL_SIGNATURE,
    N_DIAGNOSTICS,
    Controller,
    ControllerStep,
    ControllerTags,
)

__all__ = ["PythonController", "python_kernel", "running"]

_active = threading.local()


def _read_only(array: np.ndarray) -> np.ndarray:
    # a copy: the loop's vectors live on its stack (and z, p are borrowed views), so a view
    # that ``step`` kept would outlive the memory it shows
    copy = array.copy()
    copy.flags.writeable = False
    return copy


def _dispatch(
    t: float,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    u: np.ndarray,
    diag: np.ndarray,
) -> int:
    """Call the active Python controller's ``step`` and copy its outputs into z, u, diag."""
    controller = getattr(_active, "controller", None)
    if controller is None:
        raise RuntimeError(
            "python_kernel: no Python controller is active; call the kernel "
            "inside `with running(controller):` (simulate does this)"
        )
    out = controller.step(t, dt, _read_only(x), _read_only(r), _read_only(z))
    if not isinstance(out, ControllerStep):
        raise TypeError(
            f"{controller.name}.step: returned {type(out).__name__}, expected a ControllerStep"
        )
    for label, value, shape in (
        ("u", out.u, (2,)),
        ("state", out.state, z.shape),
        ("diagnostics", out.diagnostics, (N_DIAGNOSTICS,)),
    ):
        if np.shape(value) != shape:
            raise ValueError(
                f"{controller.name}.step: {label} has shape {np.shape(value)}, expected {shape}"
            )
    u[:] = out.u
    z[:] = out.state
    diag[:] = out.diagnostics
    return int(out.status)


@numba.njit(KERNEL_SIGNATURE, cache=True)
def python_kernel(
    t: float,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    u: np.ndarray,
    diag: np.ndarray,
) -> int:
    """The kernel of every :class:`PythonController`: one ``step`` of the active controller."""
    with numba.objmode(status="int64"):
        status = _dispatch(t, dt, x, r, z, u, diag)
    return status


@contextmanager
def running(controller: Controller) -> Iterator[None]:
    """Make ``controller`` the one :func:`python_kernel` calls in this thread (no-op for others).

    Parameters
    ----------
    controller : Controller
        The controller about to be run; only a :class:`PythonController` is recorded.
    """
    if not isinstance(controller, PythonController):
        yield
        return
    previous = getattr(_active, "controller", None)
    _active.controller = controller
    try:
        yield
    finally:
        _active.controller = previous


class PythonController(Controller):
    """Base class of a controller written in plain Python (numpy), run on the slow path.

    Subclasses set :attr:`name`, implement :meth:`step` and, if they keep a state,
    :meth:`initial_state` (default: no state). Parameters live on the instance as ordinary
    attributes; :meth:`describe` should return them for manifests and reports.
    """

    kernel = staticmethod(python_kernel)
    _packed = np.zeros(0)  # the generic kernel reads no packed parameters

    def is_reusable(self) -> bool:
        """Never: its step is arbitrary Python, which may keep state between runs."""
        return False

    def tags(self) -> ControllerTags:
        """The tags of :class:`~afsmc.controller.Controller`, with ``python`` true and never
        ``reusable``."""
        return dataclasses.replace(super().tags(), python=True)

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        """Controller state z(0) (default: empty, a static law)."""
        return np.zeros(0)

    @abstractmethod
    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        """One sample of the law: control, next state, diagnostics and status.

        Parameters
        ----------
        t, dt : float
            Sample time and sample period, s.
        x : ndarray, shape (4,)
            Measured state (q1, q2, q̇1, q̇2), read only.
        r : ndarray, shape (6,)
            Reference (y_d, ẏ_d, ÿ_d), read only.
        z : ndarray, shape (n_z,)
            Controller state before the step, read only.

        Returns
        -------
        ControllerStep
            ``u`` of shape (2,), ``state`` of the shape of ``z`` (new arrays), and optionally
            ``diagnostics`` (default NaN, NaN, 0, 0) and ``status`` (default 0).
        """
