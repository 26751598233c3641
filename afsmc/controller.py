"""The one small interface that every controller implements: the controller contract.

A controller is a compiled step function (a numba dispatcher) plus two arrays:

* ``parameters()`` — a constant, packed float64 vector the kernel reads;
* ``initial_state(x0)`` — the controller's own state z(0) (integrators, adaptive parameters).

The kernel contract is ``kernel(t, dt, x, r, z, p, u, diag) -> status`` with

=========  ============  =====================================================================
argument   shape         meaning
=========  ============  =====================================================================
t          scalar        sample time, s
dt         scalar        sample period Ts, s (the kernel advances its own state z by dt)
x          (8,)          measured state (q1, q2, q̇1, q̇2, xc, yc, ẋc, ẏc): pendulum angles
                         and rates, then carriage position (m) and speed (m/s); controllers
                         of the angles alone read x[0:4]
r          (6,)          reference (y_d, ẏ_d, ÿ_d), each of length 2
z          (n_z,)        controller state, advanced **in place** to the next sample
p          (n_p,)        packed parameters, read only
u          (2,)          receives the control (carriage forces u1, u2, N)
diag       (4,)          receives (s1, s2, ‖θ − θ0‖, ‖w − w0‖); controllers without a surface
                         or adaptation write NaN / 0 where a value has no meaning
=========  ============  =====================================================================

and status 0 for a good step, :data:`STATUS_SINGULAR_GAIN` when the controller's estimate of
G cannot be inverted. The simulator owns the loop and only ever sees this contract. The arrays
are valid for the call only: the loop passes its own vectors from its stack and z, p as views
without reference counts (:func:`afsmc.lowlevel.borrowed`), so a kernel never keeps them.

Controllers written in plain Python (a ``step`` method, no numba) derive from
:class:`afsmc.python_controller.PythonController`, controllers built on a nominal plant model
from :class:`afsmc.model_based.ModelBasedController`; the registry of controller factories is
:mod:`afsmc.registry`, and :mod:`afsmc.checks` checks any controller against this contract.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any

import numpy as np
from numba import types

from afsmc.information import ControllerInformation
from afsmc.layout import ParameterLayout

__all__ = [
    "KERNEL_SIGNATURE",
    "N_DIAGNOSTICS",
    "N_STATES",
    "REFERENCE_SIZE",
    "STATUS_CODES",
    "STATUS_OK",
    "STATUS_SINGULAR_GAIN",
    "Controller",
    "ControllerStep",
    "ControllerTags",
    "Status",
]

_vec = types.float64[::1]
KERNEL_SIGNATURE = types.int64(types.float64, types.float64, _vec, _vec, _vec, _vec, _vec, _vec)
"""numba signature every kernel is compiled for: (t, dt, x, r, z, p, u, diag) -> status.

The simulator takes the kernel as a first-class function of this type, so its own compiled
loop is cached on disk once for every controller (a dispatcher-typed argument would embed the
kernel's address in the cache key and recompile in every process)."""


class Status(IntEnum):
    """What a kernel step returns (compiled kernels return the plain ints below).

    Parameters
    ----------
    value : int
        A status code: ``Status(1)`` is ``Status.SINGULAR_GAIN`` (a :class:`ValueError` for an
        int that is no member's).
    names, module, qualname, type, start, boundary : optional
        Those of the :class:`enum.Enum` functional API (which creates an enum): ignored while
        ``names`` is None (its default); a :class:`TypeError` otherwise, since an enum with
        members cannot be extended.
    """

    OK = 0
    """A good step."""
    SINGULAR_GAIN = 1
    """The controller's estimate of G could not be inverted (the run fails)."""


STATUS_OK = int(Status.OK)
"""Status of a good step (an int, which numba freezes as a compile-time constant)."""
STATUS_SINGULAR_GAIN = int(Status.SINGULAR_GAIN)
"""Status of a step whose estimate of G could not be inverted (the run fails)."""
STATUS_CODES = tuple(int(status) for status in Status)
"""Every status a kernel may return."""
N_DIAGNOSTICS = 4
N_STATES = 8
"""Length of the measured state x: (q1, q2, q̇1, q̇2, xc, yc, ẋc, ẏc)."""
REFERENCE_SIZE = 6


def _no_diagnostics() -> np.ndarray:
    return np.array([np.nan, np.nan, 0.0, 0.0])


@dataclass(frozen=True)
class ControllerStep:
    """What one call of :meth:`Controller.step` returns (copies, nothing shared).

    Attributes
    ----------
    u : ndarray, shape (2,)
        Control (carriage forces u1, u2), N.
    state : ndarray, shape (n_z,)
        Controller state after the step.
    diagnostics : ndarray, shape (4,)
        (s1, s2, ‖θ − θ0‖, ‖w − w0‖); default (NaN, NaN, 0, 0): no surface, no adaptation.
    status : int
        :data:`STATUS_OK` (default) or :data:`STATUS_SINGULAR_GAIN`.
    """

    u: np.ndarray
    state: np.ndarray
    diagnostics: np.ndarray = field(default_factory=_no_diagnostics)
    status: int = STATUS_OK


@dataclass(frozen=True)
class ControllerTags:
    """What a controller is, for the code that runs and checks it (:meth:`Controller.tags`).

    Attributes
    ----------
    stateful : bool
        It keeps a state z (its :meth:`~Controller.initial_state` has entries).
    needs_rates : bool
        It reads the measured rates q̇ (a sensor without a rate sensor gives it an estimate,
        :mod:`afsmc.hardware.sensor`).
    plant_family : str or None
        The family of plants it serves (None: it uses no model); a study refuses it on a
        plant of another family, and the contract's closed-loop check runs on its family.
    reusable : bool
        Its construction is a pure function of its parameters, its :meth:`initial_state`
        returns a new array and its kernel only reads the packed parameters, so one built
        controller serves every run with those parameters (:func:`study.run.execution.
        build_controller`). Declared by a class for itself, never inherited: a subclass may
        construct itself differently.
    learns : bool
        It names an estimate probe (:attr:`Controller.estimates`).
    python : bool
        It is a :class:`~afsmc.python_controller.PythonController` (the slow path).
    derived : tuple of str
        The keys of :meth:`~Controller.describe` that are derived, not parameters: rebuilding
        it from the other keys gives the same packed vector (the contract's round trip).
    """

    stateful: bool
    needs_rates: bool
    plant_family: str | None
    reusable: bool
    learns: bool
    python: bool
    derived: tuple[str, ...]


class Controller(ABC):
    """Base class of every controller: a compiled kernel, its parameters and initial state.

    Subclasses set :attr:`name`, the class attribute :attr:`kernel` (``kernel =
    staticmethod(compiled_function)``) and ``self._packed`` (the parameter vector), and
    implement :meth:`initial_state`. :meth:`step` is a convenience for tests and for
    python-control adapters; the simulator calls the kernel directly.
    """

    name: str = "controller"
    kernel: Callable[..., int]
    """The compiled step function (see the module docstring for its contract)."""
    layout: ParameterLayout | None = None
    """The declared layout of the header of ``p`` (None: the controller declares none)."""
    plant_family: str | None = None
    """The family of plants the controller serves (:attr:`afsmc.plants.contract.Plant.family`,
    e.g. ``"pendulum"`` for a controller built on the pendulum's model); None: it uses no
    model, or does not say. A study refuses to run it on a plant of another family."""
    estimates: Callable[..., int] | None = None
    """A controller that learns a model may name its compiled estimate probe here
    (:mod:`afsmc.estimates`: f̂, Ĝ and the equivalent control read from its state); None: none."""
    reusable: bool = False
    """Declared True by a class whose built instances may serve many runs (:class:`ControllerTags`;
    read from the class itself, not inherited)."""
    needs_rates: bool = True
    """False for a controller that never reads the measured rates."""
    derived_parameters: tuple[str, ...] = ()
    """The keys of :meth:`describe` that are derived values, not constructor parameters."""
    _packed: np.ndarray

    def is_reusable(self) -> bool:
        """The ``reusable`` tag alone, read from the class's own declaration; unlike
        :meth:`tags` it calls none of the controller's code (the runner asks it at every
        build)."""
        return bool(type(self).__dict__.get("reusable", False))

    def tags(self) -> ControllerTags:
        """The controller's tags (:class:`ControllerTags`), from its declarations (``stateful``
        calls :meth:`initial_state` once)."""
        return ControllerTags(
            stateful=len(self.initial_state(np.zeros(N_STATES))) > 0,
            needs_rates=bool(self.needs_rates),
            plant_family=self.plant_family,
            reusable=self.is_reusable(),
            learns=self.estimates is not None,
            python=False,
            derived=tuple(self.derived_parameters),
        )

    def parameters(self) -> np.ndarray:
        """Packed, read-only parameter vector ``p`` for the kernel."""
        return self._packed

    def packed_header(self) -> dict[str, float | list[float]] | None:
        """The header of :meth:`parameters` by field name (None without a :attr:`layout`).

        These are the values the kernel reads, e.g. an LQR's gain K; the manifest records
        them beside :meth:`describe`.
        """
        return None if self.layout is None else self.layout.unpack(self.parameters())

    @abstractmethod
    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        """Controller state z(0) for a run that starts at plant state ``x0``."""

    def describe(self) -> dict[str, Any]:
        """Parameters as plain values, for manifests and reports."""
        return {"name": self.name}

    def information(self) -> ControllerInformation | None:
        """What the controller is given besides the measured state (None: not declared).

        The study's equal-information table (:mod:`afsmc.information`) prints it; override it
        to declare the nominal model, bounds, disturbance knowledge and reference derivatives
        the controller uses.
        """
        return None

    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        """Run one sample of the controller without touching the caller's arrays.

        Parameters
        ----------
        t, dt : float
            Sample time and sample period, s.
        x : array_like, shape (8,) or (4,)
            Measured state (q1, q2, q̇1, q̇2, xc, yc, ẋc, ẏc); 4 values are the angles and
            rates with the carriage at rest at the origin (the kernel always gets 8).
        r : array_like, shape (6,)
            Reference (y_d, ẏ_d, ÿ_d).
        z : array_like
            Controller state before the step.

        Returns
        -------
        ControllerStep
            Control, state after the step, diagnostics and status.

        Raises
        ------
        ValueError
            If ``x`` (neither 8 nor 4 values) or ``r`` has the wrong shape or ``dt`` ≤ 0.
        """
        if np.shape(x) == (4,):
            x = np.concatenate([np.asarray(x, dtype=np.float64), np.zeros(N_STATES - 4)])
        x = _vector("x", x, N_STATES)
        r = _vector("r", r, REFERENCE_SIZE)
        if not dt > 0:
            raise ValueError(f"{self.name}.step: dt={dt!r}, expected a sample period > 0")
        z_next = np.array(z, dtype=np.float64, copy=True)
        u = np.zeros(2)
        diag = np.zeros(N_DIAGNOSTICS)
        status = int(self.kernel(float(t), float(dt), x, r, z_next, self.parameters(), u, diag))
        return ControllerStep(u=u, state=z_next, diagnostics=diag, status=status)


def _vector(name: str, value: Any, size: int) -> np.ndarray:
    array = np.ascontiguousarray(value, dtype=np.float64)
    if array.shape != (size,):
        raise ValueError(f"{name}: got shape {array.shape}, expected ({size},)")
    return array
