"""The plant contract: what a plant declares so the simulator, the controllers and the study can
use it without knowing what it is.

A plant is a :class:`Plant`, a frozen declaration. The class of plants the study's controllers
serve is Lin & Chen's eq. 1 for two outputs: two generalised coordinates q = (q1, q2) with

    q̈ = f(x) + G(x) u + H(q)⁻¹ d,        x = (q1, q2, q̇1, q̇2),

two inputs u and two disturbance torques d on the coordinates, plus optional further states
(the pendulum's carriage) that the plant integrates beside them. The state vector is
(q1, q2, q̇1, q̇2, further states…), at most :data:`MAX_STATES` long.

A plant declares

* its state layout (:class:`StateVariable`: name, unit, whether it is measured and which
  measurement-noise channel it gets), its inputs and their unit;
* its physical parameters with their nominal values (a study's mismatch axis multiplies them
  by name) and :attr:`Plant.pack`, which turns them into the float64 vector its compiled
  functions read;
* its compiled dynamics :attr:`Plant.derivative` ``(x, u, d, p, dx) -> 0`` (the simulator's
  RK4 integrates it) and its controller-form :attr:`Plant.drift_and_gain` ``(x, p) -> (f, G)``;
* its failure conditions: a lower and an upper bound per state (leaving them ends the run with
  :attr:`Plant.limit_cause`) and the states that are positions on a finite track (a study's
  ``track_limit`` bounds their excursion from the start);
* its default reference (a sinusoid per output), the ranges of q and q̇ its fuzzy systems
  cover, and the model a model-based controller assumes by default (:attr:`Plant.nominal_model`).

:func:`afsmc.plants.checks.check_plant` tests a declaration against the contract (f, G against
finite differences of the dynamics among others). The built-in plants set :attr:`Plant.model_code`,
the code of their compiled model in :mod:`afsmc.plant_models`, through which the simulator and
the model-based controllers inline them; a plugin's plant leaves it ``None`` and is integrated
through its :attr:`Plant.derivative`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import types

__all__ = [
    "DERIVATIVE_SIGNATURE",
    "MAX_STATES",
    "NOISE_CHANNELS",
    "Plant",
    "StateVariable",
]

MAX_STATES = 8
"""Most states a plant may have (the simulator's stack buffers)."""

NOISE_CHANNELS = ("none", "angle", "rate")
"""Measurement-noise channels: none, the study's ``noise_q`` (angles), ``noise_qdot`` (rates)."""

_vec = types.float64[::1]
DERIVATIVE_SIGNATURE = types.int64(_vec, _vec, _vec, _vec, _vec)
"""numba signature of :attr:`Plant.derivative`: (x, u, d, p, dx) -> 0, dx = ẋ written in place.

x has the plant's states, u its two inputs, d the two disturbance torques on (q1, q2), p its
packed parameters. It must allocate nothing (it is called four times a step)."""


@dataclass(frozen=True)
class StateVariable:
    """One entry of a plant's state vector.

    Parameters
    ----------
    name : str
        Column name in the results (e.g. ``"q1"``).
    unit : str
        Unit, e.g. ``"rad"``, ``"rad/s"``, ``"m"``.
    noise : {"none", "angle", "rate"}
        Which measurement-noise level of a study it gets (``noise_q`` for angles,
        ``noise_qdot`` for rates); ``"none"``: measured exactly.
    measured : bool
        Whether a controller sees it (default True); an unmeasured state reads 0.
    description : str
        Words for the catalogue.
    """

    name: str
    unit: str
    noise: str = "none"
    measured: bool = True
    description: str = ""

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and self.name.isidentifier()):
            raise ValueError(f"state.name: got {self.name!r}, expected an identifier")
        if self.noise not in NOISE_CHANNELS:
            raise ValueError(
                f"state {self.name}.noise: got {self.noise!r}, expected one of "
                f"{', '.join(NOISE_CHANNELS)}"
            )


@dataclass(frozen=True)
class Plant:
    """A plant's declaration (module docstring); every field is checked on construction.

    Parameters
    ----------
    name : str
        Registry name (the ``plant`` axis of a study names it).
    description : str
        One line for reports and the catalogue.
    equation : str
        The equations of motion in one line, for reports (e.g. ``"H(q) q̈ + C(q, q̇) q̇ = τ + d"``).
    states : tuple of StateVariable
        The state layout; the first four are q1, q2, q̇1, q̇2 (angles or positions, rates).
    inputs : tuple of str
        Names of the two inputs, e.g. ``("u1", "u2")``.
    input_unit : str
        Their unit, e.g. ``"N"`` (forces) or ``"N m"`` (torques).
    parameters : mapping of str to float
        Physical parameters and their nominal values.
    pack : callable
        ``pack(values)`` → the packed float64 vector of :attr:`derivative` and
        :attr:`drift_and_gain` for the physical ``values`` (a mapping like ``parameters``).
    derivative : compiled function
        ẋ, with :data:`DERIVATIVE_SIGNATURE`.
    drift_and_gain : callable
        ``(x, p) -> (f, G)``: f of shape (2,) and G of shape (2, 2) at x = (q1, q2, q̇1, q̇2).
    lower, upper : tuple of float
        Bounds of each state (``±inf``: none); leaving them ends a run with :attr:`limit_cause`.
    limit_cause : str
        The failure cause stored when a bound is left, e.g. ``"pendulum angle beyond pi/2 (fell)"``.
    reference : mapping
        Default reference, a sinusoid per output: ``amplitude``, ``omega``, ``phase``,
        ``offset`` (two numbers each; y_d,i = A_i sin(ω_i t + φ_i) + c_i).
    fuzzy_ranges : tuple of 4 (low, high) pairs
        Ranges of q1, q2, q̇1, q̇2 that a fuzzy approximator of f and G should cover.
    track_states : tuple of int
        Indices of states that are positions on a finite track (their excursion from the start
        is bounded by a study's ``track_limit``); empty: the plant has no track.
    nominal_model : str
        The plant whose model a model-based controller assumes by default on this plant
        (default: this plant's own name).
    family : str
        Plants of one family share coordinates and inputs, so a controller designed on one
        model of the family serves them all (the paper's and the rigid pendulum); default the
        name. A controller declares the family it serves (``Controller.plant_family``).
    model_code : int or None
        The code of a built-in compiled model (:mod:`afsmc.plant_models`); None for a plugin.
    x0 : tuple of float
        Default initial state (the first four entries; further states start at 0).
    mismatch : tuple of str
        Parameters a study's mismatch axis may scale (default: every parameter).
    citation : str
        Where the model comes from.
    parameter_docs : mapping of str to (meaning, unit)
        Words and unit of each parameter, for reports and the catalogue.
    """

    name: str
    description: str
    equation: str
    states: tuple[StateVariable, ...]
    inputs: tuple[str, str]
    input_unit: str
    parameters: Mapping[str, float]
    pack: Callable[[Mapping[str, float]], np.ndarray]
    derivative: Any
    drift_and_gain: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    limit_cause: str
    reference: Mapping[str, tuple[float, float]]
    fuzzy_ranges: tuple[tuple[float, float], ...]
    track_states: tuple[int, ...] = ()
    nominal_model: str = ""
    family: str = ""
    model_code: int | None = None
    x0: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    mismatch: tuple[str, ...] = ()
    citation: str = ""
    parameter_docs: Mapping[str, tuple[str, str]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        owner = f"plant {self.name!r}"
        if not (isinstance(self.name, str) and self.name and self.name == self.name.strip()):
            raise ValueError(f"plant.name: got {self.name!r}, expected a non-empty name")
        n = len(self.states)
        if not 4 <= n <= MAX_STATES:
            raise ValueError(f"{owner}.states: got {n} states, expected 4 to {MAX_STATES}")
        if len({s.name for s in self.states}) != n:
            raise ValueError(f"{owner}.states: names repeat: {[s.name for s in self.states]}")
        if len(self.inputs) != 2:
            raise ValueError(f"{owner}.inputs: got {self.inputs!r}, expected two names")
        for name in ("lower", "upper"):
            bounds = getattr(self, name)
            if len(bounds) != n or any(math.isnan(float(b)) for b in bounds):
                raise ValueError(f"{owner}.{name}: got {bounds!r}, expected {n} numbers or ±inf")
        if any(lo >= hi for lo, hi in zip(self.lower, self.upper, strict=True)):
            raise ValueError(f"{owner}: every lower bound must be below its upper bound")
        if not self.parameters:
            raise ValueError(f"{owner}.parameters: expected at least one parameter")
        for key, value in self.parameters.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{owner}.parameters.{key}: got {value!r}, expected a number")
        unknown = set(self.mismatch) - set(self.parameters)
        if unknown:
            raise ValueError(f"{owner}.mismatch: {sorted(unknown)} are not parameters")
        if len(self.fuzzy_ranges) != 4 or any(lo >= hi for lo, hi in self.fuzzy_ranges):
            raise ValueError(
                f"{owner}.fuzzy_ranges: got {self.fuzzy_ranges!r}, expected four (low, high) "
                "pairs with low < high"
            )
        if any(not (4 <= i < n) for i in self.track_states):
            raise ValueError(
                f"{owner}.track_states: got {self.track_states!r}, expected indices of further "
                f"states (4 … {n - 1})"
            )
        for key in ("amplitude", "omega", "phase", "offset"):
            if key not in self.reference or len(self.reference[key]) != 2:
                raise ValueError(f"{owner}.reference.{key}: expected two numbers")
        if not self.nominal_model:
            object.__setattr__(self, "nominal_model", self.name)
        if not self.family:
            object.__setattr__(self, "family", self.name)
        if not self.mismatch:
            object.__setattr__(self, "mismatch", tuple(self.parameters))
        undocumented = set(self.parameter_docs) - set(self.parameters)
        if undocumented:
            raise ValueError(f"{owner}.parameter_docs: {sorted(undocumented)} are not parameters")

    @property
    def n_states(self) -> int:
        """Length of the state vector."""
        return len(self.states)

    @property
    def state_names(self) -> tuple[str, ...]:
        """The states' names, in order."""
        return tuple(s.name for s in self.states)

    @property
    def models_itself(self) -> bool:
        """Whether the plant is the model its controllers assume (:attr:`nominal_model` is the
        plant itself: the paper's pendulum, the arm; not the rigid rod, whose controllers
        assume the paper's model)."""
        return self.nominal_model == self.name

    @property
    def further_states(self) -> tuple[StateVariable, ...]:
        """The states after (q1, q2, q̇1, q̇2), e.g. the pendulum's carriage."""
        return self.states[4:]

    def packed(self, factors: Mapping[str, float] | None = None) -> np.ndarray:
        """The packed vector of the nominal parameters, some multiplied by ``factors``.

        Parameters
        ----------
        factors : mapping of str to float, optional
            Parameter name → factor, e.g. ``{"me": 1.5}``; names must be in :attr:`mismatch`.

        Returns
        -------
        ndarray
            A new float64 vector.

        Raises
        ------
        ValueError
            If a name is not a parameter this plant lets a study scale, or a factor is not a
            finite number > 0.
        """
        values = dict(self.parameters)
        for key, factor in (factors or {}).items():
            if key not in self.mismatch:
                raise ValueError(
                    f"plant {self.name!r}: mismatch factor {key!r} is not one of its "
                    f"parameters ({', '.join(self.mismatch)})"
                )
            if isinstance(factor, bool) or not (
                isinstance(factor, (int, float)) and math.isfinite(factor) and factor > 0
            ):
                raise ValueError(
                    f"plant {self.name!r}: factor of {key} got {factor!r}, expected a number > 0"
                )
            values[key] = values[key] * factor
        return np.ascontiguousarray(self.pack(values), dtype=np.float64)

    def noise_channels(self) -> tuple[int, ...]:
        """Per state: 0 none, 1 angle, 2 rate (index in :data:`NOISE_CHANNELS`)."""
        return tuple(NOISE_CHANNELS.index(s.noise) for s in self.states)

    def initial_state(self, x0: Any) -> np.ndarray:
        """The full initial state from 4 values (further states 0) or from all of them.

        Raises
        ------
        ValueError
            If ``x0`` has neither 4 nor :attr:`n_states` finite values.
        """
        x = np.ascontiguousarray(x0, dtype=np.float64)
        if x.shape == (4,):
            x = np.concatenate([x, np.zeros(self.n_states - 4)])
        if x.shape != (self.n_states,) or not np.all(np.isfinite(x)):
            raise ValueError(
                f"x0: got {x0!r}, expected 4 or {self.n_states} finite numbers "
                f"({', '.join(self.state_names)})"
            )
        return x
